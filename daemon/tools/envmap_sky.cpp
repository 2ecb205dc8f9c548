// envmap-sky: writes the project's own sample HDR environment, a synthetic sky panorama, so that
// `scripts/dev run` and the tests can show HDR environments without downloading one. An
// equirectangular (2:1) image in linear light: a blue sky that brightens towards a hazy horizon
// (about 1.0 there), a dim ground, and a sun of radiance 20000 with a glow around it: far past 1.0,
// which is what the tone mapping (io/tone_map.h) is for. Radiance .hdr or OpenEXR .exr by the
// output's extension. Not installed: a developer tool.
// CLI11 2.1 inlines std::string moves that GCC 12's -Wnull-dereference misreads at -O2 (a false
// positive, as in envmap_render.cpp).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/log.h"
#include "io/equirect.h"
#include "io/hdr_image.h"

namespace {

struct Sky {
  double sun_elevation_deg = 35.0;
  double sun_azimuth_deg = 40.0;  // from -Z (the panorama's centre) towards +X
  double sun_radiance = 20000.0;
  double sun_radius_deg = 1.5;  // the real sun is 0.27 degrees: too small for a 1024-wide panorama
};

glm::dvec3 sun_direction(const Sky& sky) {
  const double e = sky.sun_elevation_deg * std::numbers::pi / 180.0, a = sky.sun_azimuth_deg * std::numbers::pi / 180.0;
  return {std::cos(e) * std::sin(a), std::sin(e), -std::cos(e) * std::cos(a)};
}

// Linear RGB radiance in direction d (unit).
glm::dvec3 radiance(const Sky& sky, glm::dvec3 d) {
  const glm::dvec3 sun = sun_direction(sky);
  const double angle_deg = std::acos(std::clamp(glm::dot(d, sun), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  glm::dvec3 c;
  if (d.y >= 0.0) {
    const double haze = std::pow(1.0 - d.y, 4.0);  // 1 at the horizon, 0 at the zenith
    c = glm::mix(glm::dvec3(0.10, 0.22, 0.60), glm::dvec3(0.85, 0.90, 1.00), haze);
  } else {
    c = glm::dvec3(0.22, 0.18, 0.13) * (0.4 + 0.6 * std::pow(1.0 + d.y, 8.0));  // darker straight down
  }
  // The glow (aureole) around the sun, then the disc itself.
  c += glm::dvec3(1.0, 0.85, 0.6) * (12.0 * std::exp(-angle_deg / 4.0));
  if (angle_deg <= sky.sun_radius_deg) c += glm::dvec3(1.0, 0.95, 0.85) * sky.sun_radiance;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  envmap::set_log_program("envmap-sky");
  CLI::App app{"envmap-sky: writes a synthetic HDR sky panorama (equirectangular, linear light)"};
  std::string out;
  int width = 1024;
  Sky sky;
  app.add_option("--out", out, "The file to write: .exr for OpenEXR, anything else Radiance HDR")
      ->required()
      ->type_name("PATH");
  app.add_option("--width", width, "Panorama width in texels (the height is half)")->check(CLI::Range(2, 16384));
  app.add_option("--sun-elevation", sky.sun_elevation_deg, "Degrees above the horizon")->check(CLI::Range(-90.0, 90.0));
  app.add_option("--sun-azimuth", sky.sun_azimuth_deg, "Degrees from -Z towards +X")->check(CLI::Range(-360.0, 360.0));
  app.add_option("--sun-radiance", sky.sun_radiance, "Linear radiance of the sun's disc")
      ->check(CLI::Range(0.0, 60000.0));
  CLI11_PARSE(app, argc, argv);
  width -= width % 2;
  const int height = width / 2;

  std::vector<float> rgb(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
  float brightest = 0.0f;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const glm::dvec3 d = envmap::io::equirect_direction({(x + 0.5) / width, (y + 0.5) / height});
      const glm::dvec3 c = radiance(sky, d);
      float* p = rgb.data() + (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) * 3;
      for (int k = 0; k < 3; ++k) {
        p[k] = static_cast<float>(c[k]);
        brightest = std::max(brightest, p[k]);
      }
    }
  const bool exr = out.size() >= 4 && out.compare(out.size() - 4, 4, ".exr") == 0;
  envmap::Result<std::vector<uint8_t>> bytes = exr ? envmap::io::encode_openexr(rgb.data(), width, height)
                                                   : envmap::io::encode_radiance(rgb.data(), width, height);
  if (!bytes) {
    std::cerr << "envmap-sky: " << out << ": " << bytes.error().message << "\n";
    return 1;
  }
  std::ofstream file(out, std::ios::binary | std::ios::trunc);
  file.write(reinterpret_cast<const char*>(bytes->data()), static_cast<std::streamsize>(bytes->size()));
  file.close();
  if (!file) {
    std::cerr << "envmap-sky: " << out << ": cannot write the file\n";
    return 1;
  }
  std::printf("wrote %s: %dx%d %s, brightest value %.0f (the sun)\n", out.c_str(), width, height,
              exr ? "OpenEXR" : "Radiance HDR", static_cast<double>(brightest));
  return 0;
}
