// Enum <-> name tables: each enum that has names (render modes, atlas layouts, error codes, config
// values) lists them once, as a table of {enumerator, name} rows, and these lookups serve every table:
// the name of a value, the value of a name, and the error for a name that is not in the table, which
// lists the known ones (a command line or a config file reports it as it is).
//
// A table is a constant array with static storage, so name_of returns views that outlive the call:
//   constexpr EnumName<Mode> kModeNames[] = {{Mode::Atlas, "atlas"}, {Mode::Raytrace, "raytrace"}};
//   name_of(kModeNames, mode)              // "atlas", or "unknown" for a value outside the table
//   parse_name(kModeNames, text, "render mode")   // Result<Mode>
// One implementation, so that every module parses names alike and words the error the same way.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "common/result.h"

namespace envmap {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

// The name of `value`, or `unknown` when the table has no row for it (a value read off the wire
// or cast from a number may be any integer).
template <class E, std::size_t N>
constexpr std::string_view name_of(const EnumName<E> (&table)[N], E value, std::string_view unknown = "unknown") {
  for (const EnumName<E>& row : table)
    if (row.value == value) return row.name;
  return unknown;
}

// The value named `name`, or nothing.
template <class E, std::size_t N>
constexpr std::optional<E> value_named(const EnumName<E> (&table)[N], std::string_view name) {
  for (const EnumName<E>& row : table)
    if (row.name == name) return row.value;
  return std::nullopt;
}

// The table's names in its order, joined by ", " ("atlas, atlas-proj, raytrace").
template <class E, std::size_t N>
std::string known_names(const EnumName<E> (&table)[N]) {
  std::string known;
  for (const EnumName<E>& row : table) {
    if (!known.empty()) known += ", ";
    known += row.name;
  }
  return known;
}

// The value named `name`, or an error naming what was parsed and the known names:
// "unknown render mode 'foo' (known: atlas, atlas-proj, ...)".
template <class E, std::size_t N>
Result<E> parse_name(const EnumName<E> (&table)[N], std::string_view name, std::string_view what) {
  if (std::optional<E> value = value_named(table, name)) return *value;
  return Error{"unknown " + std::string(what) + " '" + std::string(name) + "' (known: " + known_names(table) + ")"};
}

}  // namespace envmap
