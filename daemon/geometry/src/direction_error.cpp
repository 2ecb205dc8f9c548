#include "geometry/direction_error.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "geometry/cube_face.h"
#include "geometry/vector_util.h"

namespace envmap {
namespace {

// Edge points sit 0.05 (in barycentric terms) inside an edge, a quarter and three quarters along it.
constexpr double kEdgeIn = 0.05;
constexpr double kNear = (1.0 - kEdgeIn) * 0.25;
constexpr double kFar = (1.0 - kEdgeIn) * 0.75;
constexpr std::array<glm::dvec3, 10> kSampleWeights = {
    glm::dvec3{1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0},
    glm::dvec3{2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0},
    glm::dvec3{1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0},
    glm::dvec3{1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0},
    glm::dvec3{kEdgeIn, kNear, kFar},
    glm::dvec3{kEdgeIn, kFar, kNear},
    glm::dvec3{kNear, kEdgeIn, kFar},
    glm::dvec3{kFar, kEdgeIn, kNear},
    glm::dvec3{kNear, kFar, kEdgeIn},
    glm::dvec3{kFar, kNear, kEdgeIn},
};

bool finite2(const glm::vec2& v) { return std::isfinite(v.x) && std::isfinite(v.y); }

// An output triangle's vertices in double, checked once so sampling needs no further checks.
struct Triangle {
  std::array<glm::dvec3, 3> position;
  std::array<glm::dvec3, 3> normal;
  std::array<glm::dvec2, 3> uv;
  std::array<glm::dvec3, 3> uvq;
  CubeFace face = CubeFace::PosX;

  double area() const { return 0.5 * glm::length(glm::cross(position[1] - position[0], position[2] - position[0])); }
  // The generator's back-face test (uv_generator.cpp), in double: a zero-area sliver faces nowhere.
  bool faces(const glm::dvec3& eye) const {
    return glm::dot(glm::cross(position[1] - position[0], position[2] - position[0]), eye - position[0]) > 0.0;
  }
};

Error triangle_error(size_t t, const std::string& what) { return Error{"triangle " + std::to_string(t) + ": " + what}; }

Result<Triangle> load_triangle(const UvBuffer& b, size_t t) {
  if (3 * t + 2 >= b.indices.size()) return triangle_error(t, "out of range");
  Triangle tri;
  for (size_t k = 0; k < 3; ++k) {
    const uint32_t i = b.indices[3 * t + k];
    if (i >= b.vertices.size()) return triangle_error(t, "index " + std::to_string(i) + " out of range");
    const UvVertex& v = b.vertices[i];
    if (v.face >= static_cast<uint32_t>(kCubeFaceCount))
      return triangle_error(t, "vertex " + std::to_string(i) + " has no face");
    // One face per triangle is what makes uv interpolation meaningful: the atlas is not continuous
    // across faces.
    if (k > 0 && v.face != b.vertices[b.indices[3 * t]].face)
      return triangle_error(t, "vertices lie on different faces");
    if (!finite(v.position) || !finite(v.normal) || !finite2(v.uv) || !finite(v.uvq))
      return triangle_error(t, "vertex " + std::to_string(i) + " has a non-finite value");
    tri.position[k] = v.position;
    tri.normal[k] = v.normal;
    tri.uv[k] = v.uv;
    tri.uvq[k] = v.uvq;
  }
  tri.face = static_cast<CubeFace>(b.vertices[b.indices[3 * t]].face);
  return tri;
}

// The inverse of AtlasLayout::atlas_uv: atlas (u, v) back to a face's (s, t).
class AtlasInverse {
 public:
  explicit AtlasInverse(const AtlasLayout& layout)
      : size_(layout.width(), layout.height()), face_size_(layout.face_size) {
    for (CubeFace f : kAllCubeFaces) origin_[static_cast<size_t>(face_index(f))] = glm::dvec2(layout.inner_origin(f));
  }

  glm::dvec2 st(CubeFace f, const glm::dvec2& uv) const {
    return (uv * size_ - origin_[static_cast<size_t>(face_index(f))]) / face_size_;
  }

 private:
  glm::dvec2 size_;
  double face_size_;
  std::array<glm::dvec2, 6> origin_{};
};

double angle_between(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

struct Angles {
  double affine = 0.0, projective = 0.0, affine_vs_projective = 0.0;  // radians
};

// The angles at one point; false where the true direction does not exist.
bool sample_angles(const Triangle& tri, const AtlasInverse& atlas, const glm::dvec3& w, const glm::dvec3& eye,
                   const BoxProjection* box, Angles& out) {
  const glm::dvec3 x = w.x * tri.position[0] + w.y * tri.position[1] + w.z * tri.position[2];
  glm::dvec3 n, truth;
  if (!safe_normalize(w.x * tri.normal[0] + w.y * tri.normal[1] + w.z * tri.normal[2], n)) return false;
  if (!lookup_direction(x, n, eye, box, truth)) return false;

  const glm::dvec2 uv = w.x * tri.uv[0] + w.y * tri.uv[1] + w.z * tri.uv[2];
  const glm::dvec3 uvq = w.x * tri.uvq[0] + w.y * tri.uvq[1] + w.z * tri.uvq[2];
  // q > 0 at every vertex, so it stays positive inside; the guard keeps a malformed buffer NaN-free.
  if (!(uvq.z > 0.0)) return false;
  const glm::dvec3 a = face_direction(tri.face, atlas.st(tri.face, uv));
  const glm::dvec3 p = face_direction(tri.face, atlas.st(tri.face, glm::dvec2(uvq) / uvq.z));
  out.affine = angle_between(a, truth);
  out.projective = angle_between(p, truth);
  out.affine_vs_projective = angle_between(a, p);
  return std::isfinite(out.affine) && std::isfinite(out.projective) && std::isfinite(out.affine_vs_projective);
}

// Area-weighted mean, RMS and quantiles of one kind of error. Quantiles use a histogram with
// log-spaced bins rather than a sorted copy: a 1M-triangle buffer has over 10M samples, and bins
// 2^(1/32) wide give quantiles to within one bin (2.2%) with constant memory.
class ErrorAccumulator {
 public:
  ErrorAccumulator() : bins_(kBinCount, 0.0) {}

  void add(double texels, double weight) {
    sum_w_ += weight;
    sum_we_ += weight * texels;
    sum_we2_ += weight * texels * texels;
    max_ = std::fmax(max_, texels);
    ++count_;
    bins_[bin_of(texels)] += weight;
  }

  DirectionErrorStats finish() const {
    DirectionErrorStats s;
    s.samples = count_;
    if (!(sum_w_ > 0.0)) return s;
    s.mean_texels = sum_we_ / sum_w_;
    s.rms_texels = std::sqrt(sum_we2_ / sum_w_);
    s.p95_texels = quantile(0.95);
    s.p99_texels = quantile(0.99);
    s.max_texels = max_;
    return s;
  }

 private:
  // With m = 2^kMinLog2: bin 0 holds [0, m); bin i >= 1 holds [m 2^((i-1)/32), m 2^(i/32)); the last bin also
  // takes everything above. 2^-24 .. 2^16 texels covers float rounding up to pi radians at the
  // largest face size (16384 texels).
  static constexpr int kBinsPerOctave = 32;
  static constexpr int kMinLog2 = -24;
  static constexpr int kOctaves = 40;
  static constexpr size_t kBinCount = size_t{kOctaves} * kBinsPerOctave + 1;

  static double bin_lower(size_t i) {
    return i == 0 ? 0.0 : std::ldexp(std::exp2(static_cast<double>(i - 1) / kBinsPerOctave), kMinLog2);
  }

  static size_t bin_of(double texels) {
    const double octaves = std::log2(texels) - kMinLog2;  // -inf for 0
    if (!(octaves >= 0.0)) return 0;
    const double i = std::floor(octaves * kBinsPerOctave) + 1.0;
    return i >= static_cast<double>(kBinCount - 1) ? kBinCount - 1 : static_cast<size_t>(i);
  }

  // The weighted q-quantile, interpolated inside its bin (linearly in the first, geometrically in
  // the log-spaced ones), and never above the largest sample.
  double quantile(double q) const {
    const double target = q * sum_w_;
    double below = 0.0;
    for (size_t i = 0; i < kBinCount; ++i) {
      if (below + bins_[i] < target || bins_[i] <= 0.0) {
        below += bins_[i];
        continue;
      }
      const double f = (target - below) / bins_[i];
      const double lo = bin_lower(i);
      const double hi = i + 1 < kBinCount ? bin_lower(i + 1) : max_;
      const double v = i == 0 ? f * hi : lo * std::pow(hi / lo, f);
      return std::fmin(v, max_);
    }
    return max_;
  }

  std::vector<double> bins_;
  double sum_w_ = 0.0, sum_we_ = 0.0, sum_we2_ = 0.0, max_ = 0.0;
  size_t count_ = 0;
};

const BoxProjection* box_pointer(const std::optional<BoxProjection>& box) { return box ? &*box : nullptr; }

// O'Neill's PCG32 (XSH RR): small, fast, and the same numbers everywhere, unlike the distributions of
// <random>, whose algorithms the standard leaves to the library.
class Pcg32 {
 public:
  Pcg32(uint64_t seed, uint64_t stream) : increment_((stream << 1u) | 1u) {
    next();
    state_ += seed;
    next();
  }
  uint32_t next() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ull + increment_;
    const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  double uniform() { return (static_cast<double>(next()) + 0.5) * 0x1p-32; }  // in (0, 1)

 private:
  uint64_t state_ = 0;
  uint64_t increment_;
};

// A point uniform over the triangle's area: with r = sqrt(u1), (1 - r, r (1 - u2), r u2).
glm::dvec3 uniform_barycentric(Pcg32& rng) {
  const double r = std::sqrt(rng.uniform()), u2 = rng.uniform();
  return {1.0 - r, r * (1.0 - u2), r * u2};
}

}  // namespace

double texel_angle(int face_size) { return (std::numbers::pi / 2.0) / static_cast<double>(face_size); }

std::span<const glm::dvec3> direction_error_sample_weights() { return kSampleWeights; }

std::vector<glm::dvec3> direction_error_random_weights(const DirectionErrorOptions& options, size_t triangle) {
  std::vector<glm::dvec3> weights;
  if (options.random_samples < 1 || options.random_samples > kMaxRandomDirectionSamples) return weights;
  weights.reserve(static_cast<size_t>(options.random_samples));
  Pcg32 rng(options.seed, triangle);
  for (int i = 0; i < options.random_samples; ++i) weights.push_back(uniform_barycentric(rng));
  return weights;
}

Result<PointDirectionError> point_direction_error(const UvBuffer& buffer, size_t triangle, const glm::dvec3& weights,
                                                  glm::vec3 eye, const std::optional<BoxProjection>& box) {
  if (Status s = buffer.layout.validate(); !s) return s.error();
  Result<Triangle> tri = load_triangle(buffer, triangle);
  if (!tri) return tri.error();
  Angles a;
  if (!sample_angles(tri.value(), AtlasInverse(buffer.layout), weights, glm::dvec3(eye), box_pointer(box), a))
    return triangle_error(triangle, "no true direction at the sample point");
  const double texel = texel_angle(buffer.layout.face_size);
  return PointDirectionError{a.affine / texel, a.projective / texel, a.affine_vs_projective / texel};
}

Result<DirectionError> measure_direction_error(const UvBuffer& buffer, glm::vec3 eye,
                                               const std::optional<BoxProjection>& box,
                                               const DirectionErrorOptions& options) {
  const bool random = options.pattern == DirectionErrorPattern::Random;
  if (random && (options.random_samples < 1 || options.random_samples > kMaxRandomDirectionSamples))
    return Error{"direction error: random_samples must be in [1, " + std::to_string(kMaxRandomDirectionSamples) +
                 "], got " + std::to_string(options.random_samples)};
  if (buffer.indices.empty()) return Error{"direction error: the buffer has no triangles"};
  if (buffer.indices.size() % 3 != 0) return Error{"direction error: index count is not a multiple of 3"};
  if (Status s = buffer.layout.validate(); !s) return s.error();
  if (!finite(eye)) return Error{"direction error: eye position is not finite"};

  const AtlasInverse atlas(buffer.layout);
  const glm::dvec3 e(eye);
  const BoxProjection* b = box_pointer(box);
  const double texel = texel_angle(buffer.layout.face_size);
  const size_t samples_per_triangle = random ? static_cast<size_t>(options.random_samples) : kSampleWeights.size();
  const double per_sample = 1.0 / static_cast<double>(samples_per_triangle);
  ErrorAccumulator affine, projective, affine_vs_projective;
  DirectionError out;
  double total_area = 0.0;
  for (size_t t = 0; t < buffer.indices.size() / 3; ++t) {
    Result<Triangle> tri = load_triangle(buffer, t);
    if (!tri) return tri.error();
    if (options.visible_only && !tri->faces(e)) {
      ++out.hidden_triangles;
      continue;
    }
    // Zero-area slivers (clip pieces along a face edge) add samples but no weight.
    const double area = tri->area();
    total_area += area;
    const double weight = area * per_sample;
    auto add = [&](const glm::dvec3& w) {
      Angles a;
      if (!sample_angles(tri.value(), atlas, w, e, b, a)) {
        ++out.skipped_samples;
        return;
      }
      affine.add(a.affine / texel, weight);
      projective.add(a.projective / texel, weight);
      affine_vs_projective.add(a.affine_vs_projective / texel, weight);
    };
    if (random) {
      Pcg32 rng(options.seed, t);
      for (size_t i = 0; i < samples_per_triangle; ++i) add(uniform_barycentric(rng));
    } else {
      for (const glm::dvec3& w : kSampleWeights) add(w);
    }
  }
  if (!(total_area > 0.0))
    return Error{options.visible_only ? "direction error: no triangle of non-zero area faces the eye"
                                      : "direction error: every triangle has zero area"};
  out.affine = affine.finish();
  out.projective = projective.finish();
  out.affine_vs_projective = affine_vs_projective.finish();
  if (out.affine.samples == 0) return Error{"direction error: no sample has a true direction"};
  return out;
}

}  // namespace envmap
