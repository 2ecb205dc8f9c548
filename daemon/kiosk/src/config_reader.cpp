#include "config_reader.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

namespace envmap::kiosk::detail {

void Diagnostics::error(const std::string& key, std::string_view what) {
  std::string line = source_;
  uint32_t at_line = 0, at_column = 0;
  if (has_locations_) {
    // The key itself, else the closest enclosing key that was given ("gpio.inputs[0]", "gpio").
    std::string k = key;
    for (;;) {
      auto it = regions_.find(k);
      if (it != regions_.end()) {
        at_line = it->second.begin.line;
        at_column = it->second.begin.column;
        line += ":" + std::to_string(at_line) + ":" + std::to_string(at_column);
        break;
      }
      const size_t cut = k.find_last_of(".[");
      if (cut == std::string::npos) break;
      k.resize(cut);
    }
  }
  line += ": ";
  line += key;
  line += ": ";
  line += what;
  errors_.push_back(Entry{at_line, at_column, std::move(line)});
}

std::string Diagnostics::joined() const {
  std::vector<Entry> sorted = errors_;
  std::stable_sort(sorted.begin(), sorted.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.line, a.column) < std::tie(b.line, b.column);
  });
  std::string out;
  for (const Entry& e : sorted) {
    if (!out.empty()) out += '\n';
    out += e.text;
  }
  return out;
}

std::string_view type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::string quoted(const toml::node& node) {
  std::ostringstream s;
  if (const auto* str = node.as_string()) {
    s << '"' << str->get() << '"';
  } else if (const auto* i = node.as_integer()) {
    s << i->get();
  } else if (const auto* f = node.as_floating_point()) {
    s << f->get();
  } else if (const auto* b = node.as_boolean()) {
    s << (b->get() ? "true" : "false");
  } else {
    s << type_name(node);
  }
  return s.str();
}

std::string join_key(std::string_view parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return std::string(parent) + "." + std::string(key);
}

static std::string got(const toml::node& n) { return ", got " + quoted(n); }

bool read_bool(const toml::node& n, const std::string& key, Diagnostics& d, bool& out) {
  if (const auto* b = n.as_boolean()) {
    out = b->get();
    return true;
  }
  d.error(key, "expected true or false" + got(n));
  return false;
}

bool read_int(const toml::node& n, const std::string& key, int64_t lo, int64_t hi, Diagnostics& d, int64_t& out) {
  const auto* i = n.as_integer();
  if (!i || i->get() < lo || i->get() > hi) {
    d.error(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" + got(n));
    return false;
  }
  out = i->get();
  return true;
}

bool read_double(const toml::node& n, const std::string& key, double lo, double hi, Diagnostics& d, double& out) {
  // An integer is a number too: "refresh_hz = 2" should not need "2.0".
  double v = 0.0;
  bool number = false;
  if (const auto* f = n.as_floating_point()) {
    v = f->get();
    number = std::isfinite(v);
  } else if (const auto* i = n.as_integer()) {
    v = static_cast<double>(i->get());
    number = true;
  }
  if (!number || v < lo || v > hi) {
    std::ostringstream s;
    s << "expected a number in [" << lo << ", " << hi << "]" << got(n);
    d.error(key, s.str());
    return false;
  }
  out = v;
  return true;
}

bool read_string(const toml::node& n, const std::string& key, Diagnostics& d, std::string& out) {
  if (const auto* s = n.as_string()) {
    out = s->get();
    return true;
  }
  d.error(key, "expected a string" + got(n));
  return false;
}

bool read_vec3(const toml::node& n, const std::string& key, Diagnostics& d, glm::vec3& out) {
  const auto* a = n.as_array();
  glm::vec3 v{};
  bool ok = a && a->size() == 3;
  for (size_t i = 0; ok && i < 3; ++i) {
    const toml::node& e = (*a)[i];
    if (const auto* f = e.as_floating_point(); f && std::isfinite(f->get())) {
      v[static_cast<int>(i)] = static_cast<float>(f->get());
    } else if (const auto* k = e.as_integer()) {
      v[static_cast<int>(i)] = static_cast<float>(k->get());
    } else {
      ok = false;
    }
  }
  if (!ok) {
    d.error(key, std::string("expected an array of three numbers [x, y, z], got ") +
                     (a ? "an array of " + std::to_string(a->size()) + " elements or non-numbers"
                        : std::string(type_name(n))));
    return false;
  }
  out = v;
  return true;
}

static std::string one_of(const std::vector<std::string_view>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i) s += i + 1 == names.size() ? " or " : ", ";
    s += '"';
    s += names[i];
    s += '"';
  }
  return s;
}

bool read_enum(const toml::node& n, const std::string& key, const std::vector<std::string_view>& names, Diagnostics& d,
               size_t& out) {
  if (const auto* s = n.as_string()) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (s->get() == names[i]) {
        out = i;
        return true;
      }
    }
  }
  d.error(key, "expected one of " + one_of(names) + got(n));
  return false;
}

bool read_faces(const toml::node& n, const std::string& key, Diagnostics& d, std::vector<CubeFace>& out) {
  static const std::vector<std::string_view> names = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  const auto* a = n.as_array();
  if (!a || a->empty()) {
    d.error(key, "expected a non-empty array of face names such as [\"+Y\"]" + got(n));
    return false;
  }
  std::vector<CubeFace> faces;
  bool ok = true;
  for (size_t i = 0; i < a->size(); ++i) {
    size_t index = 0;
    const std::string element = key + "[" + std::to_string(i) + "]";
    d.note_region(element, (*a)[i].source());
    if (!read_enum((*a)[i], element, names, d, index)) {
      ok = false;
      continue;
    }
    const CubeFace f = static_cast<CubeFace>(index);
    for (CubeFace seen : faces) {
      if (seen == f) {
        d.error(element, "face " + std::string(names[index]) + " is listed twice");
        ok = false;
      }
    }
    faces.push_back(f);
  }
  if (ok) out = std::move(faces);
  return ok;
}

void walk(const toml::table& table, const std::string& path, const std::vector<Field>& fields, Diagnostics& d) {
  for (auto&& [k, node] : table) {
    const std::string key = join_key(path, k.str());
    d.note_region(key, k.source().begin.line ? k.source() : node.source());
    const Field* field = nullptr;
    for (const Field& f : fields) {
      if (f.name == k.str()) field = &f;
    }
    if (!field) {
      // Alphabetical, so that a reader finds the key they meant whatever order the table gives.
      std::vector<std::string_view> names;
      for (const Field& f : fields) names.push_back(f.name);
      std::sort(names.begin(), names.end());
      std::string known;
      for (std::string_view name : names) known += (known.empty() ? "" : ", ") + std::string(name);
      d.error(key, "unknown key (" + (path.empty() ? std::string("top level") : path) + " takes " + known + ")");
      continue;
    }
    field->handle(node, key);
  }
}

void walk_table(const toml::node& node, const std::string& key, const std::vector<Field>& fields, Diagnostics& d) {
  const auto* t = node.as_table();
  if (!t) {
    d.error(key, "expected a table ([" + key + "])" + got(node));
    return;
  }
  walk(*t, key, fields, d);
}

void walk_array_of_tables(const toml::node& node, const std::string& key, Diagnostics& d,
                          const std::function<void(const toml::table&, const std::string&)>& each) {
  const auto* a = node.as_array();
  if (!a) {
    d.error(key, "expected an array of tables ([[" + key + "]])" + got(node));
    return;
  }
  for (size_t i = 0; i < a->size(); ++i) {
    const std::string entry = key + "[" + std::to_string(i) + "]";
    const toml::node& e = (*a)[i];
    d.note_region(entry, e.source());
    if (const auto* t = e.as_table()) {
      each(*t, entry);
    } else {
      d.error(entry, "expected a table" + got(e));
    }
  }
}

void require(const toml::table& table, const std::string& path, std::initializer_list<std::string_view> keys,
             Diagnostics& d) {
  for (std::string_view k : keys) {
    if (!table.contains(k)) d.error(join_key(path, k), "missing (this key is required here)");
  }
}

}  // namespace envmap::kiosk::detail
