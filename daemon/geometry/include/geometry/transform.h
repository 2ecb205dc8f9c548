// An object transform: the model matrix and the normal matrix derived from it once.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include "common/result.h"

namespace envmap {

class ObjectTransform {
 public:
  ObjectTransform() = default;  // identity

  // Fails when the matrix has non-finite entries or a (near-)singular 3x3 part: a normal matrix
  // (inverse transpose) would not exist.
  static Result<ObjectTransform> from_model(const glm::mat4& model);

  const glm::mat4& model() const { return model_; }
  const glm::mat3& normal_matrix() const { return normal_; }
  bool is_identity() const { return identity_; }

 private:
  glm::mat4 model_{1.0f};
  glm::mat3 normal_{1.0f};
  bool identity_ = true;
};

}  // namespace envmap
