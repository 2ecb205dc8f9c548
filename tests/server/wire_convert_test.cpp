// The wire's render modes (protocol/types.h, frozen by SPEC.md) and the renderer's (gl/render_mode.h,
// free to gain modes the wire does not offer) are separate enums on purpose, converted by the server
// (wire_convert.h). What holds them together is checked here: every wire mode converts to the
// renderer's mode of the same name, and no two wire modes to the same one.
#include <gtest/gtest.h>

#include <set>

#include "gl/render_mode.h"
#include "protocol/messages.h"
#include "server/wire_convert.h"

namespace envmap::server {
namespace {

TEST(WireConvert, EveryWireRenderModeIsTheRenderersModeOfTheSameName) {
  std::set<gl::RenderMode> seen;
  for (uint32_t value = 0; value < protocol::kRenderModeCount; ++value) {
    const auto wire = static_cast<protocol::RenderMode>(value);
    const gl::RenderMode renderer = to_gl(wire);
    EXPECT_EQ(gl::mode_name(renderer), protocol::render_mode_name(wire)) << value;
    EXPECT_TRUE(seen.insert(renderer).second) << protocol::render_mode_name(wire) << " converts to a mode taken";
  }
  EXPECT_EQ(seen.size(), gl::kAllRenderModes.size()) << "the renderer has a mode the wire does not offer: "
                                                        "fine, but say so here";
}

}  // namespace
}  // namespace envmap::server
