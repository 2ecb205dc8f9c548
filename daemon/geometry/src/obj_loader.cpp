#include "geometry/obj_loader.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <system_error>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace envmap {
namespace {

// The limits of validate_mesh: 2^31 vertices and 2^31 indices, so corner keys fit in 32 + 32 bits.
constexpr size_t kMaxMeshElements = size_t{1} << 31;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Whitespace-separated tokens of one line, as views into it: no allocation.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : rest_(line) {}

  bool next(std::string_view& token) {
    size_t begin = 0;
    while (begin < rest_.size() && is_space(rest_[begin])) ++begin;
    if (begin == rest_.size()) return false;
    size_t end = begin;
    while (end < rest_.size() && !is_space(rest_[end])) ++end;
    token = rest_.substr(begin, end - begin);
    rest_.remove_prefix(end);
    return true;
  }

 private:
  std::string_view rest_;
};

// A token quoted for a message: clipped, and with control bytes replaced, so hostile input keeps the
// message one short printable line.
std::string quoted(std::string_view token) {
  constexpr size_t kMaxShown = 32;
  std::string out = "'";
  for (size_t i = 0; i < token.size() && i < kMaxShown; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (token.size() > kMaxShown) out += "...";
  return out + "'";
}

enum class NumberFault { None, NotANumber, NotFinite, OutOfRange };

NumberFault parse_float(std::string_view token, float& out) {
  // from_chars takes no leading '+', which some exporters write.
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  const char* first = token.data();
  const char* last = first + token.size();
  float value = 0.0f;
  auto [end, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range) {
    // Out of float range: too large is an error, too small is read as the nearest float (0 or a
    // subnormal), as strtof does; double tells the two apart for any exponent a file will hold.
    double wide = 0.0;
    const auto wide_result = std::from_chars(first, last, wide);
    if (wide_result.ec != std::errc() || wide_result.ptr != last) return NumberFault::OutOfRange;
    if (!(std::abs(wide) < 1.0)) return NumberFault::OutOfRange;
    value = static_cast<float>(wide);
    end = wide_result.ptr;
    ec = std::errc();
  }
  if (ec != std::errc() || end != last) return NumberFault::NotANumber;
  if (!std::isfinite(value)) return NumberFault::NotFinite;
  out = value;
  return NumberFault::None;
}

// Corner keys: the position index in the high half, normal index + 1 in the low half (0: none).
constexpr uint64_t kNoNormal = 0;
uint64_t corner_key(uint32_t position, uint64_t normal_plus_one) {
  return (uint64_t{position} << 32) | normal_plus_one;
}
uint32_t key_position(uint64_t key) { return static_cast<uint32_t>(key >> 32); }
uint64_t key_normal_plus_one(uint64_t key) { return key & 0xffffffffu; }

class ObjParser {
 public:
  explicit ObjParser(std::string_view name) : name_(name) {}

  // Parses every line; false (with error() set) at the first bad one.
  bool parse(std::string_view text) {
    while (!text.empty()) {
      ++line_number_;
      const size_t newline = text.find('\n');
      std::string_view line = text.substr(0, newline);
      text.remove_prefix(newline == std::string_view::npos ? text.size() : newline + 1);
      if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      if (!parse_line(line)) return false;
    }
    return true;
  }

  // Turns the corners into a Mesh: one vertex per distinct (v, vn), computed normals where none.
  bool build(Mesh& mesh) {
    if (corner_keys_.empty()) return fail_file("no faces");

    // De-duplicate by sorting (corner key, corner) pairs: deterministic, no hashing, and vertices
    // come out in the order of the file's positions.
    struct KeyedCorner {
      uint64_t key;
      uint32_t corner;
    };
    std::vector<KeyedCorner> sorted(corner_keys_.size());
    for (size_t c = 0; c < corner_keys_.size(); ++c) sorted[c] = {corner_keys_[c], static_cast<uint32_t>(c)};
    std::sort(sorted.begin(), sorted.end(), [](const KeyedCorner& a, const KeyedCorner& b) { return a.key < b.key; });
    corner_keys_ = {};  // the sorted copy holds it all now: free it before the mesh arrays grow

    mesh = Mesh{};
    mesh.indices.resize(sorted.size());
    std::vector<uint64_t> vertex_keys;
    for (const KeyedCorner& kc : sorted) {
      if (vertex_keys.empty() || vertex_keys.back() != kc.key) vertex_keys.push_back(kc.key);
      mesh.indices[kc.corner] = static_cast<uint32_t>(vertex_keys.size() - 1);
    }
    sorted = {};

    mesh.positions.reserve(vertex_keys.size());
    mesh.normals.reserve(vertex_keys.size());
    bool any_missing_normal = false;
    for (uint64_t key : vertex_keys) {
      mesh.positions.push_back(positions_[key_position(key)]);
      const uint64_t normal = key_normal_plus_one(key);
      mesh.normals.push_back(normal == kNoNormal ? glm::vec3(0.0f) : normals_[normal - 1]);
      any_missing_normal = any_missing_normal || normal == kNoNormal;
    }
    if (any_missing_normal && !compute_missing_normals(mesh, vertex_keys)) return false;

    if (Status s = validate_mesh(mesh); !s) return fail_file(s.error().message);  // a safety net only
    return true;
  }

  const Error& error() const { return error_; }

 private:
  bool parse_line(std::string_view line) {
    Tokens tokens(line);
    std::string_view keyword;
    if (!tokens.next(keyword)) return true;  // blank
    if (keyword == "v") return parse_position(tokens);
    if (keyword == "vn") return parse_normal(tokens);
    if (keyword == "f") return parse_face(tokens);
    return true;  // vt, o, g, s, usemtl, mtllib and everything else: not ours
  }

  // Reads up to `max` numbers into `values`; `count` is how many the line held, even beyond max, so
  // the caller can report the count it got.
  bool parse_numbers(Tokens& tokens, std::string_view keyword, float* values, size_t max, size_t& count) {
    count = 0;
    std::string_view token;
    while (tokens.next(token)) {
      float value = 0.0f;
      switch (parse_float(token, value)) {
        case NumberFault::None: break;
        case NumberFault::NotANumber:
          return fail(quoted(token) + " after '" + std::string(keyword) + "' is not a number");
        case NumberFault::NotFinite:
          return fail("non-finite number " + quoted(token) + " after '" + std::string(keyword) + "'");
        case NumberFault::OutOfRange: return fail("number " + quoted(token) + " is out of float range");
      }
      if (count < max) values[count] = value;
      ++count;
    }
    return true;
  }

  bool parse_position(Tokens& tokens) {
    float v[6] = {};
    size_t count = 0;
    if (!parse_numbers(tokens, "v", v, 6, count)) return false;
    // x y z, optionally w (ignored: no exporter writes rational vertices for meshes) or r g b colours.
    if (count != 3 && count != 4 && count != 6)
      return fail("expected 3 numbers after 'v' (got " + std::to_string(count) + ")");
    if (positions_.size() >= kMaxMeshElements) return fail("more than 2^31 vertices");
    positions_.emplace_back(v[0], v[1], v[2]);
    return true;
  }

  bool parse_normal(Tokens& tokens) {
    float v[3] = {};
    size_t count = 0;
    if (!parse_numbers(tokens, "vn", v, 3, count)) return false;
    if (count != 3) return fail("expected 3 numbers after 'vn' (got " + std::to_string(count) + ")");
    const glm::vec3 n(v[0], v[1], v[2]);
    // validate_mesh's rule: a normal must survive normalisation in float.
    const float length_squared = glm::dot(n, n);
    if (n == glm::vec3(0.0f)) return fail("'vn' is the zero vector");
    if (!(length_squared >= std::numeric_limits<float>::min()) || !std::isfinite(length_squared))
      return fail("'vn' cannot be normalised in float");
    if (normals_.size() >= kMaxMeshElements) return fail("more than 2^31 normals");
    normals_.push_back(n);
    return true;
  }

  bool parse_face(Tokens& tokens) {
    const size_t first_corner = corner_keys_.size();
    uint64_t pivot = 0, previous = 0;
    size_t corners = 0;
    std::string_view token;
    while (tokens.next(token)) {
      uint64_t key = 0;
      if (!parse_corner(token, key)) return false;
      if (corners >= 2) {
        // Fan from the first corner: (0, 1, 2), (0, 2, 3), ...
        if (corner_keys_.size() + 3 > kMaxMeshElements) return fail("more than 2^31 indices");
        corner_keys_.insert(corner_keys_.end(), {pivot, previous, key});
        triangle_lines_.push_back(line_number_);
      }
      if (corners == 0) pivot = key;
      previous = key;
      ++corners;
    }
    if (corners < 3) {
      corner_keys_.resize(first_corner);
      return fail("face has " + std::to_string(corners) + " corner" + (corners == 1 ? "" : "s") + ", needs at least 3");
    }
    return true;
  }

  // One corner: v, v/vt, v//vn or v/vt/vn.
  bool parse_corner(std::string_view token, uint64_t& key) {
    std::string_view part[3];
    size_t parts = 0;
    for (size_t begin = 0;;) {
      const size_t slash = token.find('/', begin);
      if (parts == 3) return fail("face corner " + quoted(token) + " has more than three parts");
      part[parts++] = token.substr(begin, slash == std::string_view::npos ? std::string_view::npos : slash - begin);
      if (slash == std::string_view::npos) break;
      begin = slash + 1;
    }
    if (part[0].empty()) return fail("face corner " + quoted(token) + " has no vertex index");
    if (parts == 2 && part[1].empty()) return fail("face corner " + quoted(token) + " has an empty texture index");
    if (parts == 3 && part[2].empty()) return fail("face corner " + quoted(token) + " has an empty normal index");

    uint32_t position = 0;
    if (!resolve_index(part[0], positions_.size(), "face index", "vertices", position)) return false;
    if (parts >= 2 && !part[1].empty()) {
      // Texture coordinates are not read, but a malformed index still marks a broken file.
      int64_t ignored = 0;
      if (!parse_index_syntax(part[1], "texture index", ignored)) return false;
    }
    uint64_t normal_plus_one = kNoNormal;
    if (parts == 3) {
      uint32_t normal = 0;
      if (!resolve_index(part[2], normals_.size(), "normal index", "normals", normal)) return false;
      normal_plus_one = uint64_t{normal} + 1;
    }
    key = corner_key(position, normal_plus_one);
    return true;
  }

  bool parse_index_syntax(std::string_view text, const char* what, int64_t& value) {
    const char* last = text.data() + text.size();
    const auto [end, ec] = std::from_chars(text.data(), last, value);
    if (ec == std::errc::result_out_of_range) return fail(std::string(what) + " " + quoted(text) + " is out of range");
    if (ec != std::errc() || end != last) return fail(std::string(what) + " " + quoted(text) + " is not an integer");
    if (value == 0) return fail(std::string(what) + " 0 is invalid (OBJ indices start at 1)");
    return true;
  }

  // 1-based, or negative counting back from the last element defined so far; to a 0-based index.
  bool resolve_index(std::string_view text, size_t defined, const char* what, const char* elements, uint32_t& out) {
    int64_t value = 0;
    if (!parse_index_syntax(text, what, value)) return false;
    // `defined` <= 2^31, so these int64 sums cannot overflow.
    const int64_t count = static_cast<int64_t>(defined);
    const int64_t zero_based = value > 0 ? value - 1 : count + value;
    if (zero_based < 0 || zero_based >= count)
      return fail(std::string(what) + " " + std::to_string(value) + " out of range (" + std::to_string(defined) + " " +
                  elements + " so far)");
    out = static_cast<uint32_t>(zero_based);
    return true;
  }

  // Area-weighted smooth normals for the vertices whose corners carry none: each triangle adds its
  // unnormalised cross product (twice its area) to those of its corners. Sums in double, so large
  // coordinates cannot overflow and many small faces do not lose precision.
  bool compute_missing_normals(Mesh& mesh, const std::vector<uint64_t>& vertex_keys) {
    std::vector<glm::dvec3> sums(mesh.positions.size(), glm::dvec3(0.0));
    const size_t triangle_count = mesh.indices.size() / 3;
    for (size_t t = 0; t < triangle_count; ++t) {
      const uint32_t* tri = &mesh.indices[3 * t];
      const glm::dvec3 a(mesh.positions[tri[0]]), b(mesh.positions[tri[1]]), c(mesh.positions[tri[2]]);
      const glm::dvec3 weighted_normal = glm::cross(b - a, c - a);
      for (int k = 0; k < 3; ++k)
        if (key_normal_plus_one(vertex_keys[tri[k]]) == kNoNormal) sums[tri[k]] += weighted_normal;
    }
    for (size_t v = 0; v < sums.size(); ++v) {
      if (key_normal_plus_one(vertex_keys[v]) != kNoNormal) continue;
      const double length = glm::length(sums[v]);
      if (!(length > 0.0) || !std::isfinite(length)) {
        line_number_ = first_line_using(mesh, static_cast<uint32_t>(v));
        return fail("vertex " + std::to_string(key_position(vertex_keys[v]) + 1) +
                    " has no normal and the faces without normals around it have zero area");
      }
      mesh.normals[v] = glm::vec3(sums[v] / length);
    }
    return true;
  }

  // The line of the first face using vertex v: only on the error path.
  size_t first_line_using(const Mesh& mesh, uint32_t v) const {
    const auto it = std::find(mesh.indices.begin(), mesh.indices.end(), v);
    return triangle_lines_[static_cast<size_t>(it - mesh.indices.begin()) / 3];
  }

  bool fail(const std::string& message) {
    error_.message = std::string(name_) + ":" + std::to_string(line_number_) + ": " + message;
    return false;
  }
  bool fail_file(const std::string& message) {
    error_.message = std::string(name_) + ": " + message;
    return false;
  }

  std::string_view name_;
  size_t line_number_ = 0;
  std::vector<glm::vec3> positions_;
  std::vector<glm::vec3> normals_;
  std::vector<uint64_t> corner_keys_;   // three per triangle
  std::vector<size_t> triangle_lines_;  // the face line of each triangle, for messages
  Error error_;
};

}  // namespace

Result<Mesh> load_obj_from_string(std::string_view text, std::string_view name) {
  ObjParser parser(name);
  Mesh mesh;
  if (!parser.parse(text) || !parser.build(mesh)) return parser.error();
  return mesh;
}

Result<Mesh> load_obj(const std::string& path) {
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  const std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) return Error{path + ": cannot open: " + std::strerror(errno)};

  // Read in blocks rather than trusting a size from seeking: pipes and /proc files have none.
  std::string text;
  char block[1 << 16];
  for (;;) {
    const size_t got = std::fread(block, 1, sizeof block, file.get());
    text.append(block, got);
    if (got < sizeof block) break;
  }
  if (std::ferror(file.get())) return Error{path + ": cannot read: " + std::strerror(errno)};
  return load_obj_from_string(text, path);
}

}  // namespace envmap
