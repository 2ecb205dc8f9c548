#include "gl/quality_preset.h"

#include "common/enum_names.h"

namespace envmap::gl {
namespace {

constexpr EnumName<QualityPreset> kPresetNames[] = {
    {QualityPreset::Fast, "fast"}, {QualityPreset::Balanced, "balanced"}, {QualityPreset::Reference, "reference"}};

}  // namespace

std::string_view quality_preset_name(QualityPreset preset) { return name_of(kPresetNames, preset); }

std::optional<QualityPreset> parse_quality_preset(std::string_view name) { return value_named(kPresetNames, name); }

QualityKnobs quality_knobs(QualityPreset preset) {
  switch (preset) {
    case QualityPreset::Fast: return {};
    case QualityPreset::Balanced:
      return {.samples_per_axis = 2,
              .max_direction_error = 0.1f,
              .box_projection_in_rooms = true,
              .trilinear_where_mipmapped = true};
    case QualityPreset::Reference:
      return {.samples_per_axis = 4,
              .max_direction_error = 0.05f,
              .box_projection_in_rooms = true,
              .trilinear_where_mipmapped = true};
  }
  return {};
}

}  // namespace envmap::gl
