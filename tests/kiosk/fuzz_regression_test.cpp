// Every input kept in tests/fuzz-regressions/ (inputs that once crashed, asserted or misbehaved in a
// parser the daemon exposes) gives a clean error that names its source, in every build: the unit
// suite holds the fixes that the libFuzzer targets (envmap_config_fuzzer, envmap_obj_fuzzer) found.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/obj_loader.h"
#include "kiosk/config_file.h"

namespace {

namespace fs = std::filesystem;

struct Input {
  std::string name;
  std::string bytes;
};

std::vector<Input> inputs(const std::string& kind) {
  std::vector<Input> found;
  for (const fs::directory_entry& e :
       fs::directory_iterator(fs::path(ENVMAP_SOURCE_DIR) / "tests" / "fuzz-regressions" / kind)) {
    std::ifstream in(e.path(), std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    found.push_back({e.path().filename().string(), text.str()});
  }
  return found;
}

TEST(FuzzRegressions, ConfigInputsGiveErrorsNamingTheFile) {
  const std::vector<Input> all = inputs("config");
  ASSERT_GE(all.size(), 2u);  // at least toml++'s issue 190 pair
  for (const Input& input : all) {
    envmap::Result<envmap::kiosk::Config> config = envmap::kiosk::parse_config(input.bytes, input.name);
    ASSERT_FALSE(config) << input.name << " parsed";
    EXPECT_EQ(config.error().message.rfind(input.name + ":", 0), 0u) << config.error().message;
  }
}

TEST(FuzzRegressions, ObjInputsGiveErrorsNamingTheFile) {
  const std::vector<Input> all = inputs("obj");
  ASSERT_GE(all.size(), 4u);
  for (const Input& input : all) {
    envmap::Result<envmap::Mesh> mesh = envmap::load_obj_from_string(input.bytes, input.name);
    ASSERT_FALSE(mesh) << input.name << " loaded";
    EXPECT_EQ(mesh.error().message.rfind(input.name + ":", 0), 0u) << mesh.error().message;
  }
}

}  // namespace
