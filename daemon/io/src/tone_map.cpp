// The tone-mapping operator of io/tone_map.h: exposure, the fitted ACES curve, sRGB encoding.
#include "io/tone_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

namespace envmap::io {
namespace {

// The sRGB decoding function (IEC 61966-2-1): code value in [0, 1] to linear.
double srgb_eotf(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

// The linear value at which the rounded code steps from k to k + 1: the encoding of a value l is the
// number of boundaries at or below l. The encoding is monotonic, so this is exact up to the double
// rounding of the boundaries themselves.
struct CodeBoundaries {
  std::array<float, 255> at{};
  CodeBoundaries() {
    for (size_t k = 0; k < at.size(); ++k)
      at[k] = static_cast<float>(srgb_eotf((static_cast<double>(k) + 0.5) / 255.0));
  }
};

const CodeBoundaries& boundaries() {
  static const CodeBoundaries table;  // thread-safe initialisation
  return table;
}

}  // namespace

Status check_exposure(float stops, std::string_view what) {
  if (stops >= kMinExposureStops && stops <= kMaxExposureStops) return Ok{};
  char text[96];
  std::snprintf(text, sizeof text, "exposure %g stops is outside [%g, %g]", static_cast<double>(stops),
                static_cast<double>(kMinExposureStops), static_cast<double>(kMaxExposureStops));
  return Error{std::string(what) + ": " + text};
}

float aces_fitted(float x) {
  if (!(x > 0.0f)) return 0.0f;  // negative, zero and NaN
  // f reaches 1 at x = 7.24; clamping first keeps x * x finite for any float.
  if (x >= 8.0f) return 1.0f;
  const float f = x * (2.51f * x + 0.03f) / (x * (2.43f * x + 0.59f) + 0.14f);
  return std::clamp(f, 0.0f, 1.0f);
}

uint8_t encode_srgb8(float linear) {
  if (!(linear > 0.0f)) return 0;  // also NaN
  const std::array<float, 255>& at = boundaries().at;
  return static_cast<uint8_t>(std::upper_bound(at.begin(), at.end(), linear) - at.begin());
}

uint8_t tone_map_channel(float value, float multiplier) { return encode_srgb8(aces_fitted(value * multiplier)); }

void tone_map_row(const float* rgba, int width, const ToneMapping& tone, uint8_t* out) {
  const float multiplier = std::exp2(tone.exposure_stops);
  for (int i = 0; i < width; ++i, rgba += 4, out += 4) {
    for (int c = 0; c < 3; ++c) out[c] = tone_map_channel(rgba[c], multiplier);
    const float a = rgba[3];
    out[3] = !(a > 0.0f) ? 0 : a >= 1.0f ? 255 : static_cast<uint8_t>(std::lround(a * 255.0f));
  }
}

}  // namespace envmap::io
