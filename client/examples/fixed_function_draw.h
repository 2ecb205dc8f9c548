// Draws a UV buffer the way a thin client with no cube maps and no shaders would: legacy
// fixed-function GL on OSMesa, one 2D texture (the atlas), and per-vertex glTexCoord4f(u q, v q, 0, q)
// so that the rasteriser's perspective-correct divide by q gives the exact central projection.
#pragma once

#include <memory>
#include <string>

#include "geometry/image.h"
#include "geometry/scene.h"
#include "protocol/messages.h"

namespace thin_client {

class FixedFunctionCanvas {
 public:
  // Nothing, with `why`, when OSMesa cannot give a context here.
  static std::unique_ptr<FixedFunctionCanvas> create(int width, int height, std::string& why);
  ~FixedFunctionCanvas();

  // Clears to transparent black, then draws the mirror's triangles textured from `atlas` (row 0 is
  // v = 0) and seen from `pose`. Returns the picture, row 0 at the top; alpha is 255 exactly where
  // the mirror was drawn.
  envmap::Image draw(const envmap::protocol::UvBufferReply& uvs, const envmap::Image& atlas, const envmap::Pose& pose);

 private:
  FixedFunctionCanvas() = default;
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace thin_client
