// Quality presets: one setting that picks a frame's anti-aliasing and accuracy knobs together, so a
// kiosk gets a frame close to the ray-traced reference without knowing the knobs. Each preset is a
// documented set of FrameOptions values (docs/accuracy.md gives the measurements behind them); a
// knob set on its own (a flag, a request's field) overrides the preset's value for it.
//
//   fast       one sample per pixel, no refinement, no box projection, bilinear: the cheapest frame.
//   balanced   2 x 2 samples per pixel, refinement to 0.1 texel, box projection where the
//              environment was captured in a box room, trilinear where mip chains exist. The default.
//   reference  4 x 4 samples per pixel, refinement to 0.05 texel, otherwise as balanced.
#pragma once

#include <optional>
#include <string_view>

namespace envmap::gl {

enum class QualityPreset { Fast, Balanced, Reference };
inline constexpr QualityPreset kQualityPresets[] = {QualityPreset::Fast, QualityPreset::Balanced,
                                                    QualityPreset::Reference};
inline constexpr QualityPreset kDefaultQualityPreset = QualityPreset::Balanced;

std::string_view quality_preset_name(QualityPreset preset);  // "fast", "balanced", "reference"
std::optional<QualityPreset> parse_quality_preset(std::string_view name);

// What a preset sets. Box projection and trilinear sampling depend on what the renderer has (a room
// box the environment was captured in, mip chains), so they are rules rather than values here.
struct QualityKnobs {
  int samples_per_axis = 1;                // FrameOptions::samples_per_axis
  float max_direction_error = 0.0f;        // UvOptions::max_direction_error (atlas modes), texels
  bool box_projection_in_rooms = false;    // box projection when the environment is a captured room
  bool trilinear_where_mipmapped = false;  // FrameOptions::mipmapped when the renderer has mip chains
};
QualityKnobs quality_knobs(QualityPreset preset);

}  // namespace envmap::gl
