#include "fixed_function_draw.h"

#include <GL/gl.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <glm/gtc/type_ptr.hpp>
#include <vector>

namespace thin_client {

struct FixedFunctionCanvas::State {
  OSMesaContext context = nullptr;
  std::vector<uint8_t> buffer;
  int width = 0;
  int height = 0;
};

std::unique_ptr<FixedFunctionCanvas> FixedFunctionCanvas::create(int width, int height, std::string& why) {
  std::unique_ptr<FixedFunctionCanvas> canvas(new FixedFunctionCanvas);
  canvas->state_ = std::make_unique<State>();
  State& s = *canvas->state_;
  // RGBA with a 24-bit depth buffer; the default (compatibility) profile keeps glBegin and friends.
  s.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (s.context == nullptr) {
    why = "OSMesaCreateContextExt failed";
    return nullptr;
  }
  s.width = width;
  s.height = height;
  s.buffer.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 4);
  if (!OSMesaMakeCurrent(s.context, s.buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    why = "OSMesaMakeCurrent failed";
    return nullptr;
  }
  return canvas;
}

FixedFunctionCanvas::~FixedFunctionCanvas() {
  if (state_ && state_->context != nullptr) OSMesaDestroyContext(state_->context);
}

envmap::Image FixedFunctionCanvas::draw(const envmap::protocol::UvBufferReply& uvs, const envmap::Image& atlas,
                                        const envmap::Pose& pose) {
  const State& s = *state_;
  glViewport(0, 0, s.width, s.height);
  glClearColor(0, 0, 0, 0);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);

  // The camera the daemon uses (geometry's Camera): the same matrices give the same pixels.
  const envmap::Camera camera = envmap::Camera::from_pose(pose).value();
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixf(glm::value_ptr(camera.projection_matrix(0.01f, 100.0f)));
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixf(glm::value_ptr(camera.view_matrix()));

  // The atlas: one plain 2D texture, bilinear, no mipmaps (one sample per pixel, as the daemon).
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, atlas.width, atlas.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, atlas.rgba.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
  glEnable(GL_TEXTURE_2D);
  // Perspective-correct interpolation of (s, t, q) is what makes the per-pixel divide exact.
  glHint(GL_PERSPECTIVE_CORRECTION_HINT, GL_NICEST);

  glBegin(GL_TRIANGLES);
  for (uint32_t index : uvs.indices) {  // every index < vertices.size(): the decoder checked
    const envmap::protocol::UvVertex& v = uvs.vertices[index];
    glTexCoord4f(v.uvq.x, v.uvq.y, 0.0f, v.uvq.z);
    glVertex3f(v.position.x, v.position.y, v.position.z);
  }
  glEnd();
  glFinish();
  glDeleteTextures(1, &texture);

  // OSMesa's buffer has row 0 at the bottom, as GL does.
  envmap::Image out(s.width, s.height);
  const size_t row = static_cast<size_t>(s.width) * 4;
  for (int y = 0; y < s.height; ++y) {
    std::copy_n(s.buffer.data() + static_cast<size_t>(s.height - 1 - y) * row, row,
                out.rgba.data() + static_cast<size_t>(y) * row);
  }
  return out;
}

}  // namespace thin_client
