// Tone mapping: how a high-dynamic-range environment (Radiance .hdr, OpenEXR, io/hdr_image.h) becomes
// the 8-bit sRGB faces that everything downstream takes unchanged: the atlas, the GL modes, the ray
// tracer (which traces the same faces, so the accuracy figures stay comparable), the thin clients.
//
// Per linear channel value c (R, G and B alike; alpha is not tone-mapped, only clamped to [0, 1]):
//   1. exposure, in stops:  x = c * 2^exposure_stops   (0 leaves the file's values as they are);
//   2. the operator: Krzysztof Narkowicz's fit of the ACES filmic curve (2015),
//        f(x) = x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14),  clamped to [0, 1];
//   3. the sRGB transfer function (IEC 61966-2-1) and rounding to the nearest of 0..255.
// Why this operator: an environment seen in a mirror has a sun or lamps hundreds of times brighter
// than the sky; the fitted curve has a toe (shadows keep contrast) and a shoulder that reaches white
// at a finite value (x >= 7.24), so a sun reads as a white disc, the way a photograph shows it, where
// Reinhard's x / (1 + x) leaves it grey and flattens the mid-tones. It has no parameter beyond the
// exposure, costs a handful of flops, and is what many engines and viewers call "ACES (fitted)", so a
// user can reproduce a frame elsewhere. NaN and negative values count as 0, +infinity as white.
// 8-bit files (PNG, JPEG) are display-referred already and are not tone-mapped.
#pragma once

#include <cstdint>
#include <string_view>

#include "common/result.h"

namespace envmap::io {

// The accepted exposure range, in stops, shared by envmapd --env-exposure, the configuration key
// scene.environment_exposure, envmap-render --env-exposure and the upload field (SPEC.md §5.5):
// 2^±16 covers every scene from starlight to the sun's disc with a file stored in absolute units.
inline constexpr float kMinExposureStops = -16.0f;
inline constexpr float kMaxExposureStops = 16.0f;

// Refuses a value outside the range (or NaN): "<what>: exposure 20 stops is outside [-16, 16]".
Status check_exposure(float stops, std::string_view what);

struct ToneMapping {
  float exposure_stops = 0.0f;  // in [kMinExposureStops, kMaxExposureStops]
};

// Step 2 alone, for tests and documentation: the fitted ACES curve, clamped to [0, 1]; NaN gives 0.
float aces_fitted(float x);

// Step 3 alone: a linear value in [0, 1] (clamped; NaN gives 0) to its sRGB code, exactly the
// rounded value of 255 * srgb_oetf(linear), found by search in the 255 code boundaries (no pow).
uint8_t encode_srgb8(float linear);

// Steps 1 to 3 for one channel, with the multiplier 2^exposure already computed.
uint8_t tone_map_channel(float value, float multiplier);

// Steps 1 to 3 for `width` texels of RGBA float (4 floats each) into RGBA8 (4 bytes each).
void tone_map_row(const float* rgba, int width, const ToneMapping& tone, uint8_t* out);

}  // namespace envmap::io
