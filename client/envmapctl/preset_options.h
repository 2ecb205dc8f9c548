// The version 4 quality options render and uvs share (SPEC.md §5.6, §5.8): --quality and --projection,
// by their wire names, "default" leaving each to the daemon.
#pragma once

#include <map>
#include <string>

#include "cli.h"
#include "protocol/messages.h"

namespace envmapctl {

inline const std::map<std::string, envmap::protocol::QualityPreset> kQualityPresets = {
    {"default", envmap::protocol::QualityPreset::Default},
    {"fast", envmap::protocol::QualityPreset::Fast},
    {"balanced", envmap::protocol::QualityPreset::Balanced},
    {"reference", envmap::protocol::QualityPreset::Reference}};

inline const std::map<std::string, envmap::protocol::Projection> kProjections = {
    {"default", envmap::protocol::Projection::Default},
    {"infinite", envmap::protocol::Projection::Infinite},
    {"box", envmap::protocol::Projection::Box}};

// --quality and --projection on `cmd` (protocol version 4: a daemon that speaks an older one gets a
// usage error for either, and nothing is sent).
inline void add_preset_options(CLI::App& cmd, std::string& quality, std::string& projection) {
  std::vector<std::string> presets, projections;
  for (const auto& [name, value] : kQualityPresets) presets.push_back(name);
  for (const auto& [name, value] : kProjections) projections.push_back(name);
  cmd.add_option("--quality", quality,
                 "quality preset: fast, balanced, reference, or default (the daemon's --quality); protocol version 4")
      ->check(CLI::IsMember(presets))
      ->capture_default_str();
  cmd.add_option("--projection", projection,
                 "environment lookup: box (parallax against the room's box), infinite, or default (the preset's: box "
                 "in the room the environment was captured in); protocol version 4")
      ->check(CLI::IsMember(projections))
      ->capture_default_str();
}

}  // namespace envmapctl
