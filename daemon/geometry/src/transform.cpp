#include "geometry/transform.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

namespace envmap {
namespace {

// |det| of the 3x3 part relative to the product of its column lengths. By Hadamard's inequality the
// ratio lies in [0, 1]: 1 for any scaled rotation, whatever the scale; 0 when the columns are
// linearly dependent. It is scale-free, so a tiny but well-shaped object (scale 1e-4) passes while a
// matrix that flattens a direction fails. Below this the inverse loses most of float's 24 bits.
constexpr double kMinRelativeDeterminant = 1e-6;

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

bool fits_float(const glm::dmat3& m) {
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (!(std::abs(m[c][r]) <= kFloatMax)) return false;
  return true;
}

}  // namespace

Result<ObjectTransform> ObjectTransform::from_model(const glm::mat4& model) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(model[c][r]))
        return Error{"model matrix: entry (column " + std::to_string(c) + ", row " + std::to_string(r) +
                     ") is not finite"};

  // In double: a determinant of float entries (a product of three) can neither overflow nor
  // underflow there, and the inverse comes out correct to float precision.
  const glm::dmat3 linear(glm::mat3{model});
  const double column_scale = glm::length(linear[0]) * glm::length(linear[1]) * glm::length(linear[2]);
  const double det = glm::determinant(linear);
  if (!(column_scale > 0.0) || !(std::abs(det) >= kMinRelativeDeterminant * column_scale))
    return Error{"model matrix: the 3x3 part is singular or nearly so (|det| / product of column lengths = " +
                 format_double(column_scale > 0.0 ? std::abs(det) / column_scale : 0.0) +
                 "), so no normal matrix exists"};

  // A scale below ~1e-38 passes the shape test but its inverse does not fit in float; checked in
  // double, since converting an out-of-range double to float is undefined.
  const glm::dmat3 normal = glm::transpose(glm::inverse(linear));
  if (!fits_float(normal))
    return Error{"model matrix: the 3x3 part is too small in scale: its inverse overflows float"};

  ObjectTransform t;
  t.model_ = model;
  t.normal_ = glm::mat3(normal);
  // Exact comparison on purpose: the identity fast path must change no bit of any result.
  t.identity_ = model == glm::mat4(1.0f);
  return t;
}

}  // namespace envmap
