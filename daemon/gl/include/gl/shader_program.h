// Compiling and linking GLSL programs. Sources are written in GLSL ES 1.00 (the GLES 2 floor); the
// same text compiles on desktop GL through ARB_ES2_compatibility (OSMesa has it). A failure returns
// the stage and the driver's log in the error (the caller logs it; nothing is printed).
#pragma once

#include <string_view>

#include "common/result.h"
#include "gl/gl_api.h"

namespace envmap::gl {

struct AttributeBinding {
  GLuint location;
  const char* name;
};

// `name` labels errors ("program atlas-proj: fragment shader: 0:12(3): error: ...").
// Attributes are bound to fixed locations before linking, so one vertex layout serves every program.
Result<GLuint> build_program(const GlApi& gl, std::string_view name, std::string_view vertex_source,
                             std::string_view fragment_source, std::initializer_list<AttributeBinding> attributes);

}  // namespace envmap::gl
