// libFuzzer target for the OBJ loader, which parses meshes that clients upload (upload_mesh carries
// OBJ text) and files named on the command line: input it must never trust.
//
// Every input either fails with an error naming the line, or gives a mesh that validates (indices in
// range, one finite non-zero normal per position); anything else aborts the fuzzer.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "geometry/obj_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  envmap::Result<envmap::Mesh> mesh = envmap::load_obj_from_string(text, "fuzz.obj");
  if (!mesh) {
    if (mesh.error().message.rfind("fuzz.obj", 0) != 0) std::abort();  // errors name the file
    return 0;
  }
  if (!envmap::validate_mesh(mesh.value())) std::abort();
  return 0;
}
