// envmap-render's command (RenderCommand) as the GL suites run it: the tool's defaults are the full
// measurement (faces of 256 texels, a 640 x 480 frame), far too slow for a test, so each test asks for
// a small square frame over small faces, and writes its PNGs to the test output directory.
#pragma once

#include <filesystem>
#include <string>

#include "render_command.h"

namespace envmap::tools::testing {

// `mode` rendered to a `frame` x `frame` image over faces of `face_size` texels; the rest the tool's
// defaults.
inline RenderCommand small_render_command(const std::string& mode, int face_size, int frame) {
  RenderCommand command;
  command.mode = mode;
  command.face_size = face_size;
  command.pose.width = command.pose.height = frame;
  return command;
}

// The path of file `name` in the test output directory, which is created if need be.
inline std::string test_output_file(const std::string& name) {
  std::filesystem::create_directories(ENVMAP_TEST_OUTPUT_DIR);
  return std::string(ENVMAP_TEST_OUTPUT_DIR) + "/" + name;
}

}  // namespace envmap::tools::testing
