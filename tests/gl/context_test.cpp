#include <gtest/gtest.h>

#include "gl/context.h"
#include "gl/gl_api.h"
#include "gl/offscreen_target.h"
#include "gl/shader_program.h"
#include "gl_test_support.h"

namespace envmap::gl {
namespace {

class ContextTest : public ::testing::TestWithParam<const char*> {};

TEST(ExtensionToken, MatchesWholeTokensOnly) {
  EXPECT_TRUE(has_extension_token("GL_A GL_OES_depth24 GL_B", "GL_OES_depth24"));
  EXPECT_TRUE(has_extension_token("GL_OES_depth24", "GL_OES_depth24"));
  EXPECT_FALSE(has_extension_token("GL_OES_depth24_extra GL_B", "GL_OES_depth24"));
  EXPECT_FALSE(has_extension_token("XGL_OES_depth24", "GL_OES_depth24"));
  EXPECT_FALSE(has_extension_token("", "GL_OES_depth24"));
  EXPECT_FALSE(has_extension_token("GL_A  GL_B ", ""));
}

TEST(ContextSelect, UnknownBackendIsNamed) {
  ContextOptions options;
  options.backend = "vulkan";
  Result<std::unique_ptr<Context>> ctx = create_context(options);
  ASSERT_FALSE(ctx);
  EXPECT_NE(ctx.error().message.find("vulkan"), std::string::npos);
  EXPECT_NE(ctx.error().message.find("egl-surfaceless"), std::string::npos);
}

TEST(ContextSelect, OsmesaAbsenceIsExplained) {
  if (osmesa_built()) GTEST_SKIP() << "built with OSMesa";
  ContextOptions options;
  options.backend = "osmesa";
  Result<std::unique_ptr<Context>> ctx = create_context(options);
  ASSERT_FALSE(ctx);
  EXPECT_NE(ctx.error().message.find("built without OSMesa"), std::string::npos);
}

TEST(ContextSelect, AutoFindsABackendOrNamesAllFailures) {
  Result<std::unique_ptr<Context>> ctx = create_context();
  if (!ctx) {
    for (std::string_view name : backend_names()) EXPECT_NE(ctx.error().message.find(name), std::string::npos) << name;
    GTEST_SKIP() << ctx.error().message;
  }
  EXPECT_FALSE(ctx.value()->describe().empty());
}

TEST(ContextSelect, GlesTwoFloorCanBePinned) {
  ContextOptions options;
  options.backend = "egl-surfaceless";
  options.allow_gles3 = false;
  Result<std::unique_ptr<Context>> ctx = create_context(options);
  if (!ctx) GTEST_SKIP() << ctx.error().message;
  EXPECT_EQ(ctx.value()->gl().caps.major, 2) << ctx.value()->describe();
}

// Clears, draws the top half in another colour, reads back: row 0 of the Image must be the top.
TEST_P(ContextTest, ClearDrawAndReadBackTopRowFirst) {
  ENVMAP_CONTEXT_OR_SKIP(ctx, GetParam());
  const GlApi& gl = ctx->gl();
  OffscreenTarget target;
  ASSERT_TRUE(target.create(gl, 64, 32).ok());
  target.bind(gl);
  gl.ClearColor(0.0f, 0.0f, 1.0f, 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  Result<GLuint> program =
      build_program(gl, "half", "attribute vec2 a_pos; void main() { gl_Position = vec4(a_pos, 0.0, 1.0); }",
                    "void main() { gl_FragColor = vec4(1.0, 0.0, 0.0, 1.0); }", {{0, "a_pos"}});
  ASSERT_TRUE(program.ok()) << program.error().message;
  // The upper half of clip space: y from 0 to 1 (GL's +y is up).
  const float quad[] = {-1, 0, 1, 0, -1, 1, 1, 1};
  GLuint vbo = 0;
  gl.GenBuffers(1, &vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  gl.UseProgram(program.value());
  gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  gl.EnableVertexAttribArray(0);
  gl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  ASSERT_TRUE(check_gl(gl, "draw").ok());

  Image top_first, bottom_first;
  ASSERT_TRUE(target.read(gl, top_first, OffscreenTarget::RowOrder::TopFirst).ok());
  ASSERT_TRUE(target.read(gl, bottom_first, OffscreenTarget::RowOrder::BottomFirst).ok());
  ASSERT_EQ(top_first.width, 64);
  ASSERT_EQ(top_first.height, 32);
  EXPECT_EQ(top_first.pixel(5, 0)[0], 255);  // top: red
  EXPECT_EQ(top_first.pixel(5, 0)[2], 0);
  EXPECT_EQ(top_first.pixel(5, 31)[0], 0);  // bottom: the blue clear
  EXPECT_EQ(top_first.pixel(5, 31)[2], 255);
  EXPECT_EQ(bottom_first.pixel(5, 0)[2], 255);
  EXPECT_EQ(top_first.pixel(63, 15)[0], 255);  // the row just above the middle is drawn

  gl.DeleteBuffers(1, &vbo);
  gl.DeleteProgram(program.value());
  target.release(gl);
  EXPECT_TRUE(check_gl(gl, "cleanup").ok());
}

TEST_P(ContextTest, ShaderErrorsCarryTheLog) {
  ENVMAP_CONTEXT_OR_SKIP(ctx, GetParam());
  Result<GLuint> program = build_program(ctx->gl(), "broken", "void main() { gl_Position = vec4(0.0); }",
                                         "void main() { gl_FragColor = undeclared_thing; }", {});
  ASSERT_FALSE(program);
  EXPECT_NE(program.error().message.find("program broken: fragment shader"), std::string::npos)
      << program.error().message;
  EXPECT_NE(program.error().message.find("undeclared_thing"), std::string::npos) << program.error().message;
}

TEST_P(ContextTest, TwoContextsOfOneBackendCoexist) {
  ENVMAP_CONTEXT_OR_SKIP(a, GetParam());
  ENVMAP_CONTEXT_OR_SKIP(b, GetParam());
  // Destroying one must not terminate the display under the other.
  b.reset();
  ASSERT_TRUE(a->make_current().ok());
  OffscreenTarget target;
  ASSERT_TRUE(target.create(a->gl(), 8, 8).ok());
  target.release(a->gl());
}

INSTANTIATE_TEST_SUITE_P(Backends, ContextTest, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
