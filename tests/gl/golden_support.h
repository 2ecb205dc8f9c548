// Golden comparisons of GL frames against the ray-traced reference: the project's image error
// (image_metrics.h), and on failure the rendered image, the reference and a diff image written next to
// the test log (ENVMAP_TEST_OUTPUT_DIR/<suite>.<test>.<label>.{rendered,reference,diff}.png).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "geometry/image.h"
#include "geometry/image_metrics.h"

namespace envmap::gl::testing {

inline std::string golden_output_stem(const std::string& label) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name() + "." + label;
  for (char& c : name)
    if (c == '/' || c == ' ') c = '_';
  std::filesystem::create_directories(ENVMAP_TEST_OUTPUT_DIR);
  return std::string(ENVMAP_TEST_OUTPUT_DIR) + "/" + name;
}

// Writes the three PNGs of a failed comparison and returns where they went.
inline std::string write_golden_failure(const std::string& label, const Image& rendered, const Image& reference,
                                        const Mask& mask) {
  const std::string stem = golden_output_stem(label);
  (void)write_png(stem + ".rendered.png", rendered);
  (void)write_png(stem + ".reference.png", reference);
  if (Result<Image> diff = diff_image(rendered, reference, erode_mask(mask)); diff)
    (void)write_png(stem + ".diff.png", diff.value());
  return stem;
}

// PSNR of `rendered` against the reference over the eroded mirror mask; a value under `min_psnr_db`
// fails the test and leaves the images behind.
inline double expect_psnr_at_least(const std::string& label, const Image& rendered, const Image& reference,
                                   const Mask& mask, double min_psnr_db) {
  Result<ImageError> err = compare_to_reference(rendered, reference, mask);
  EXPECT_TRUE(err.ok()) << label << ": " << (err ? "" : err.error().message);
  if (!err) return 0.0;
  if (err->psnr_db < min_psnr_db) {
    const std::string stem = write_golden_failure(label, rendered, reference, mask);
    ADD_FAILURE() << label << ": PSNR " << err->psnr_db << " dB < " << min_psnr_db << " dB (max abs "
                  << err->max_abs_error << " at " << err->worst_pixel.x << "," << err->worst_pixel.y << "); images at "
                  << stem << ".*.png";
  }
  return err->psnr_db;
}

}  // namespace envmap::gl::testing
