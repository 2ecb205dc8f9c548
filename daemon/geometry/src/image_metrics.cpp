#include "geometry/image_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

namespace envmap {

namespace {

std::string size_of(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

Status check_sizes(const Image& image, const Image& reference, const Mask* region) {
  if (image.width != reference.width || image.height != reference.height)
    return Error{"image is " + size_of(image.width, image.height) + " but the reference is " +
                 size_of(reference.width, reference.height)};
  if (region != nullptr && (region->width != reference.width || region->height != reference.height))
    return Error{"mask is " + size_of(region->width, region->height) + " but the images are " +
                 size_of(reference.width, reference.height)};
  return ok_status();
}

}  // namespace

Mask erode_mask(const Mask& mask) {
  assert(mask.bits.size() == static_cast<size_t>(mask.width) * static_cast<size_t>(mask.height));
  Mask out(mask.width, mask.height);
  for (int y = 1; y + 1 < mask.height; ++y) {
    for (int x = 1; x + 1 < mask.width; ++x) {
      bool all = true;
      for (int dy = -1; dy <= 1 && all; ++dy)
        for (int dx = -1; dx <= 1 && all; ++dx) all = mask.at(x + dx, y + dy) != 0;
      out.at(x, y) = all ? 1 : 0;
    }
  }
  return out;
}

double psnr_from_mse(double mse) {
  assert(mse >= 0.0);
  if (mse == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

Result<ImageError> compare_images(const Image& image, const Image& reference, const Mask& region) {
  if (Status s = check_sizes(image, reference, &region); !s) return s.error();
  ImageError e;
  // Squared 8-bit differences summed in integers: exact, and no order-dependent rounding.
  uint64_t sum_sq = 0;
  for (int y = 0; y < reference.height; ++y) {
    for (int x = 0; x < reference.width; ++x) {
      if (region.at(x, y) == 0) continue;
      ++e.pixel_count;
      const uint8_t* a = image.pixel(x, y);
      const uint8_t* b = reference.pixel(x, y);
      int pixel_max = 0;
      for (size_t c = 0; c < 3; ++c) {
        const int d = std::abs(static_cast<int>(a[c]) - static_cast<int>(b[c]));
        sum_sq += static_cast<uint64_t>(d * d);
        e.max_abs_per_channel[c] = std::max(e.max_abs_per_channel[c], d);
        pixel_max = std::max(pixel_max, d);
      }
      if (pixel_max > e.max_abs_error) {
        e.max_abs_error = pixel_max;
        e.worst_pixel = {x, y};
      }
    }
  }
  if (e.pixel_count == 0) return Error{"mask selects no pixels: nothing to compare"};
  e.mse = static_cast<double>(sum_sq) / (3.0 * static_cast<double>(e.pixel_count));
  e.psnr_db = psnr_from_mse(e.mse);
  if (e.max_abs_error == 0) e.worst_pixel = {-1, -1};
  return e;
}

Result<ImageError> compare_to_reference(const Image& image, const Image& reference, const Mask& object_mask) {
  if (Status s = check_sizes(image, reference, &object_mask); !s) return s.error();
  return compare_images(image, reference, erode_mask(object_mask));
}

Result<Image> diff_image(const Image& image, const Image& reference, const Mask& region, int gain) {
  const bool whole = region.empty();
  if (Status s = check_sizes(image, reference, whole ? nullptr : &region); !s) return s.error();
  if (gain < 1) return Error{"diff gain " + std::to_string(gain) + " must be at least 1"};
  Image out(reference.width, reference.height);
  for (int y = 0; y < reference.height; ++y) {
    for (int x = 0; x < reference.width; ++x) {
      const uint8_t* a = image.pixel(x, y);
      const uint8_t* b = reference.pixel(x, y);
      uint8_t* o = out.pixel(x, y);
      if (whole || region.at(x, y) != 0) {
        for (size_t c = 0; c < 3; ++c)
          o[c] = static_cast<uint8_t>(std::min(255, gain * std::abs(static_cast<int>(a[c]) - static_cast<int>(b[c]))));
      } else {
        const int grey = (b[0] * 77 + b[1] * 150 + b[2] * 29) >> 8;  // Rec. 601 luma in integers
        o[0] = o[1] = o[2] = static_cast<uint8_t>(grey / 4);
      }
      o[3] = 255;
    }
  }
  return out;
}

}  // namespace envmap
