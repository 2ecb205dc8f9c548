// Image error of a rendering against the ray-traced reference (docs/DESIGN.md §2 "Errors to measure"):
// PSNR and max abs error over the mirror object's pixels, with the object mask eroded by one pixel so
// that silhouette pixels (where a one-sample reference and a rasteriser legitimately disagree about
// coverage) are left out. Only R, G and B count; alpha is ignored.
#pragma once

#include <array>
#include <cstddef>

#include <glm/vec2.hpp>

#include "common/result.h"
#include "geometry/image.h"

namespace envmap {

// Erosion by one pixel with the 8-neighbourhood (3x3 square): a pixel stays set only if it and all
// eight neighbours are set. Pixels outside the image count as unset, so nothing on the border survives.
Mask erode_mask(const Mask& mask);

// PSNR of two identical images (MSE 0): positive infinity. It is the true value, and it compares
// above every finite PSNR, so "PSNR >= threshold" tests need no special case. Writers of formats that
// cannot carry infinity (JSON) must map it explicitly.
double psnr_from_mse(double mse);  // 10 log10(255^2 / mse), peak 255

struct ImageError {
  double psnr_db = 0.0;                      // over the region's R, G, B samples; +inf when identical
  double mse = 0.0;                          // mean of squared differences over R, G, B samples
  int max_abs_error = 0;                     // largest |a - b| of any R, G or B sample, 0..255
  std::array<int, 3> max_abs_per_channel{};  // the same per channel: R, G, B
  glm::ivec2 worst_pixel{-1, -1};            // first pixel (row-major) where max_abs_error occurs
  size_t pixel_count = 0;                    // pixels of the region that were compared
};

// Error of `image` against `reference` over the pixels set in `region`, used as it is. Fails when the
// sizes of the two images and the region differ, or the region is empty (a metric over no pixels would
// let a test pass vacuously).
Result<ImageError> compare_images(const Image& image, const Image& reference, const Mask& region);

// The project's image error: compare_images over erode_mask(object_mask).
Result<ImageError> compare_to_reference(const Image& image, const Image& reference, const Mask& object_mask);

// A picture of where two images differ, for failing golden tests: inside the region each channel is
// |a - b| * gain (clamped to 255); outside it, the reference's grey level at a quarter brightness for
// context. An empty region means the whole image. Alpha is 255. Fails on size mismatches or gain < 1.
Result<Image> diff_image(const Image& image, const Image& reference, const Mask& region, int gain = 8);

}  // namespace envmap
