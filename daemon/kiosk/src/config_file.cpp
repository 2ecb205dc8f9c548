// parse_config / load_config / apply_overrides: TOML text through the key table (config_schema.h).
#include "kiosk/config_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config_schema.h"

namespace envmap::kiosk {

using detail::Diagnostics;

namespace {

// toml++ is built with exceptions in Debian's shared library, so parse errors arrive as one.
Result<toml::table> parse_toml(std::string_view text, std::string_view source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    const auto& at = e.source().begin;
    return Error{std::string(source_name) + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                 ": TOML syntax error: " + std::string(e.description())};
  }
}

}  // namespace

Result<Config> parse_config(std::string_view text, std::string_view source_name) {
  Result<toml::table> doc = parse_toml(text, source_name);
  if (!doc) return doc.error();
  Config config;
  Diagnostics d(std::string(source_name), true);
  detail::walk(doc.value(), "", detail::top_level_fields(config, d), d);
  detail::validate(config, d);
  if (d.failed()) return Error{d.joined()};
  return config;
}

Result<Config> load_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot read the configuration: " + std::strerror(errno)};
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path);
}

Result<Config> load_config_if_present(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec) && !ec) return Config{};
  return load_config(path);
}

Status add_override(ConfigOverrides& overrides, std::string_view assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    return Error{"override \"" + std::string(assignment) + "\": expected KEY=VALUE, e.g. atlas.face_size=256"};
  overrides[std::string(assignment.substr(0, eq))] = std::string(assignment.substr(eq + 1));
  return ok_status();
}

Status apply_overrides(Config& config, const ConfigOverrides& overrides) {
  if (overrides.empty()) return ok_status();
  // Build the TOML table the flags describe ({"atlas": {"face_size": 256}}) and walk it with the
  // file's key table: same names, same types, same ranges, same unknown-key errors.
  toml::table root;
  std::vector<std::string> errors;
  for (const auto& [key, value] : overrides) {
    toml::table* table = &root;
    std::string_view rest = key;
    bool ok = !key.empty();
    for (size_t dot; ok && (dot = rest.find('.')) != std::string_view::npos; rest.remove_prefix(dot + 1)) {
      const std::string_view part = rest.substr(0, dot);
      if (part.empty()) {
        ok = false;
        break;
      }
      auto [it, inserted] = table->insert(part, toml::table{});
      table = it->second.as_table();
      if (!table) ok = false;  // "a=1" and "a.b=2" together
    }
    if (!ok || rest.empty()) {
      errors.push_back("command line: " + key +
                       ": not a key of the configuration file (expected e.g. atlas.face_size)");
      continue;
    }
    // A TOML value if it parses as one, else the text as a string (gl.backend=osmesa).
    toml::table holder;
    try {
      holder = toml::parse("v = " + value);
    } catch (const toml::parse_error&) {
      holder = toml::table{};
    }
    if (holder.contains("v") && holder.size() == 1) {
      holder.get("v")->visit([&](auto& node) { table->insert_or_assign(rest, std::move(node)); });
    } else {
      table->insert_or_assign(rest, value);
    }
  }
  Diagnostics d("command line", false);
  detail::walk(root, "", detail::top_level_fields(config, d), d);
  detail::validate(config, d);
  if (d.failed()) errors.push_back(d.joined());
  if (!errors.empty()) {
    std::string joined;
    for (const auto& e : errors) joined += (joined.empty() ? "" : "\n") + e;
    return Error{joined};
  }
  return ok_status();
}

}  // namespace envmap::kiosk
