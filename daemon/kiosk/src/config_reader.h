// Internal: typed reads of toml++ nodes with located errors, and a table walker that rejects unknown
// keys. Shared by the file parser and the command-line overrides, so both check a key the same way.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>
#include <glm/vec3.hpp>

#include "geometry/cube_face.h"

namespace envmap::kiosk::detail {

// Collects errors; knows where each key was given so a later check (validation, a missing key) can
// still quote a line: a key without a region of its own uses its nearest parent's.
class Diagnostics {
 public:
  explicit Diagnostics(std::string source, bool has_locations)
      : source_(std::move(source)), has_locations_(has_locations) {}

  void note_region(const std::string& key, const toml::source_region& region) { regions_[key] = region; }
  void error(const std::string& key, std::string_view what);
  bool failed() const { return !errors_.empty(); }
  std::string joined() const;  // one error per line, in the order of the file (line, then column)

 private:
  std::string source_;
  bool has_locations_;
  std::map<std::string, toml::source_region> regions_;
  // Errors come in the order the schema reads keys, not the file's order: each keeps its position
  // (0 for an error without one, such as an override, which sorts first) for joined().
  struct Entry {
    uint32_t line = 0, column = 0;
    std::string text;
  };
  std::vector<Entry> errors_;
};

std::string_view type_name(const toml::node& node);
std::string quoted(const toml::node& node);  // a short rendering of a scalar for "got ..."
std::string join_key(std::string_view parent, std::string_view key);

// Each reader checks the type and range; on failure it reports "key: expected ..., got ..." and
// leaves `out` untouched (the default stays, and the error fails the whole parse anyway).
bool read_bool(const toml::node& n, const std::string& key, Diagnostics& d, bool& out);
bool read_int(const toml::node& n, const std::string& key, int64_t lo, int64_t hi, Diagnostics& d, int64_t& out);
bool read_double(const toml::node& n, const std::string& key, double lo, double hi, Diagnostics& d, double& out);
bool read_string(const toml::node& n, const std::string& key, Diagnostics& d, std::string& out);
bool read_vec3(const toml::node& n, const std::string& key, Diagnostics& d, glm::vec3& out);
// One of `names`; out is the index into names.
bool read_enum(const toml::node& n, const std::string& key, const std::vector<std::string_view>& names, Diagnostics& d,
               size_t& out);
bool read_faces(const toml::node& n, const std::string& key, Diagnostics& d, std::vector<CubeFace>& out);

template <class T>
bool read_uint(const toml::node& n, const std::string& key, int64_t lo, int64_t hi, Diagnostics& d, T& out) {
  int64_t v = 0;
  if (!read_int(n, key, lo, hi, d, v)) return false;
  out = static_cast<T>(v);
  return true;
}

// A table's known keys, each with what to do with its node. walk() reports unknown keys (naming the
// known ones) and records every key's region.
using FieldHandler = std::function<void(const toml::node& node, const std::string& key)>;
struct Field {
  std::string_view name;
  FieldHandler handle;
};
void walk(const toml::table& table, const std::string& path, const std::vector<Field>& fields, Diagnostics& d);
// The node must be a table (else an error); then walk() it.
void walk_table(const toml::node& node, const std::string& key, const std::vector<Field>& fields, Diagnostics& d);
// The node must be an array of tables; `each(table, key_of_entry)` runs for every entry ("gpio.inputs[1]").
void walk_array_of_tables(const toml::node& node, const std::string& key, Diagnostics& d,
                          const std::function<void(const toml::table&, const std::string&)>& each);
// After walk(): an error for each required key the table did not give.
void require(const toml::table& table, const std::string& path, std::initializer_list<std::string_view> keys,
             Diagnostics& d);

}  // namespace envmap::kiosk::detail
