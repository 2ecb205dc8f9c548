#include "gl/shader_program.h"

#include <string>
#include <vector>

namespace envmap::gl {
namespace {

// Prepended to every stage: the version line and, for fragments, the float precision GLSL ES needs
// (highp where the implementation has it in fragments; desktop GLSL ignores the qualifiers).
constexpr std::string_view kVertexPrologue = "#version 100\nprecision highp float;\n";
constexpr std::string_view kFragmentPrologue =
    "#version 100\n#ifdef GL_FRAGMENT_PRECISION_HIGH\nprecision highp float;\n#else\nprecision mediump "
    "float;\n#endif\n";

// A shader's or a program's info log (the two have the same pair of queries), without the
// trailing NUL and newlines some drivers add.
template <class GetIv, class GetLog>
std::string info_log(GLuint object, GetIv get_iv, GetLog get_log) {
  GLint length = 0;
  get_iv(object, GL_INFO_LOG_LENGTH, &length);
  std::string text(static_cast<size_t>(length > 0 ? length : 0), '\0');
  if (length > 0) get_log(object, length, nullptr, text.data());
  while (!text.empty() && (text.back() == '\0' || text.back() == '\n')) text.pop_back();
  return text;
}

std::string shader_log(const GlApi& gl, GLuint shader) { return info_log(shader, gl.GetShaderiv, gl.GetShaderInfoLog); }

std::string program_log(const GlApi& gl, GLuint program) {
  return info_log(program, gl.GetProgramiv, gl.GetProgramInfoLog);
}

Result<GLuint> compile(const GlApi& gl, GLenum stage, std::string_view prologue, std::string_view source) {
  const GLuint shader = gl.CreateShader(stage);
  if (shader == 0) return Error{"glCreateShader failed: " + gl_error_name(gl.GetError())};
  const GLchar* parts[2] = {prologue.data(), source.data()};
  const GLint lengths[2] = {static_cast<GLint>(prologue.size()), static_cast<GLint>(source.size())};
  gl.ShaderSource(shader, 2, parts, lengths);
  gl.CompileShader(shader);
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    std::string log_text = shader_log(gl, shader);
    gl.DeleteShader(shader);
    return Error{std::string(stage == GL_VERTEX_SHADER ? "vertex" : "fragment") + " shader: " + log_text};
  }
  return shader;
}

}  // namespace

Result<GLuint> build_program(const GlApi& gl, std::string_view name, std::string_view vertex_source,
                             std::string_view fragment_source, std::initializer_list<AttributeBinding> attributes) {
  const std::string label = "program " + std::string(name) + ": ";
  Result<GLuint> vs = compile(gl, GL_VERTEX_SHADER, kVertexPrologue, vertex_source);
  if (!vs) return Error{label + vs.error().message};
  Result<GLuint> fs = compile(gl, GL_FRAGMENT_SHADER, kFragmentPrologue, fragment_source);
  if (!fs) {
    gl.DeleteShader(vs.value());
    return Error{label + fs.error().message};
  }
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs.value());
  gl.AttachShader(program, fs.value());
  for (const AttributeBinding& a : attributes) gl.BindAttribLocation(program, a.location, a.name);
  gl.LinkProgram(program);
  // The program keeps the compiled stages; the shader objects are no longer needed.
  gl.DeleteShader(vs.value());
  gl.DeleteShader(fs.value());
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    std::string log_text = program_log(gl, program);
    gl.DeleteProgram(program);
    return Error{label + "link: " + log_text};
  }
  if (Status s = check_gl(gl, label + "build"); !s) {
    gl.DeleteProgram(program);
    return s.error();
  }
  return program;
}

}  // namespace envmap::gl
