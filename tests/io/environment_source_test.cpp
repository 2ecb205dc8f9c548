#include <gtest/gtest.h>

#include <fstream>

#include "io/environment_source.h"
#include "io/equirect.h"
#include "io/jpeg.h"
#include "io_test_support.h"

namespace envmap::io {
namespace {

using namespace testing;

constexpr const char* kFaceFileNames[6] = {"px", "nx", "py", "ny", "pz", "nz"};

std::array<std::string, 6> write_face_pngs(const std::string& dir, const FaceImages& faces) {
  std::array<std::string, 6> paths;
  for (size_t i = 0; i < 6; ++i) {
    paths[i] = dir + "/" + kFaceFileNames[i] + ".png";
    EXPECT_TRUE(write_png(paths[i], faces[i]).ok());
  }
  return paths;
}

TEST(EnvironmentSource, LoadsSixFaceFiles) {
  const FaceImages faces = marked_faces(8);
  EnvironmentSource source;
  source.kind = EnvironmentKind::FaceFiles;
  source.face_paths = write_face_pngs(scratch_dir("six_png"), faces);
  Result<FaceImages> got = load_environment(source);
  ASSERT_TRUE(got.ok()) << got.error().message;
  for (size_t i = 0; i < 6; ++i) EXPECT_TRUE(same_image(got.value()[i], faces[i])) << kFaceFileNames[i];
}

TEST(EnvironmentSource, FaceFilesMayMixPngAndJpeg) {
  const std::string dir = scratch_dir("six_mixed");
  const FaceImages faces = marked_faces(16);
  EnvironmentSource source;
  source.face_paths = write_face_pngs(dir, faces);
  source.face_paths[4] = dir + "/pz.jpg";
  const std::vector<uint8_t> jpg = encode_jpeg(faces[4], 98).value();
  std::ofstream(source.face_paths[4], std::ios::binary)
      .write(reinterpret_cast<const char*>(jpg.data()), static_cast<std::streamsize>(jpg.size()));
  Result<FaceImages> got = load_environment(source);
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got.value()[4].width, 16);
  EXPECT_NEAR(got.value()[4].pixel(8, 8)[2], faces[4].pixel(8, 8)[2], 8);  // lossy, but the face's colour
}

TEST(EnvironmentSource, FaceFileErrorsNameTheFileAndWhatWasExpected) {
  const std::string dir = scratch_dir("six_bad");
  const FaceImages faces = marked_faces(8);
  auto expect_error = [&](FaceImages bad, size_t at, const std::string& what) {
    EnvironmentSource source;
    source.face_paths = write_face_pngs(dir, bad);
    Result<FaceImages> r = load_environment(source);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find(source.face_paths[at]), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  };
  FaceImages not_square = faces;
  not_square[3] = Image(8, 7);
  expect_error(not_square, 3, "not square");
  FaceImages other_size = faces;
  other_size[5] = marked_face(5, 10);
  expect_error(other_size, 5, "same size");

  EnvironmentSource missing;
  missing.face_paths = write_face_pngs(dir, faces);
  missing.face_paths[2] = dir + "/nowhere.png";
  Result<FaceImages> r = load_environment(missing);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("nowhere.png"), std::string::npos) << r.error().message;
  missing.face_paths[2].clear();
  r = load_environment(missing);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("+Y face"), std::string::npos) << r.error().message;
}

TEST(EnvironmentSource, LoadsALayoutFileDetectedOrNamed) {
  const std::string dir = scratch_dir("layout");
  const FaceImages faces = marked_faces(8);
  const std::string path = dir + "/cross.png";
  ASSERT_TRUE(write_png(path, layout_from_faces(faces, CubeLayout::VerticalCross).value()).ok());
  EnvironmentSource source;
  source.kind = EnvironmentKind::LayoutFile;
  source.path = path;
  for (CubeLayout named : {CubeLayout::Auto, CubeLayout::VerticalCross}) {
    source.layout = named;
    Result<FaceImages> got = load_environment(source);
    ASSERT_TRUE(got.ok()) << got.error().message;
    for (size_t i = 0; i < 6; ++i) EXPECT_TRUE(same_image(got.value()[i], faces[i]));
  }
  source.layout = CubeLayout::HorizontalCross;  // the wrong name
  Result<FaceImages> wrong = load_environment(source);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find(path), std::string::npos) << wrong.error().message;
  EXPECT_NE(wrong.error().message.find("24x32"), std::string::npos) << wrong.error().message;
}

TEST(EnvironmentSource, LoadsAnEquirectangularFile) {
  const std::string dir = scratch_dir("equirect");
  Image pano(64, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) put_direction(pano, x, y, equirect_direction({(x + 0.5) / 64, (y + 0.5) / 32}));
  EnvironmentSource source;
  source.kind = EnvironmentKind::EquirectFile;
  source.path = dir + "/sky.png";
  ASSERT_TRUE(write_png(source.path, pano).ok());
  Result<FaceImages> got = load_environment(source);
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got.value()[0].width, 16);  // H / 2
  EXPECT_LT(
      angle_deg(get_direction(got.value()[0], 8, 8), face_direction(CubeFace::PosX, glm::dvec2(8.5 / 16, 8.5 / 16))),
      2.0);
  source.face_size = 5;
  EXPECT_EQ(load_environment(source).value()[0].width, 5);

  source.path = dir + "/square.png";
  ASSERT_TRUE(write_png(source.path, Image(32, 32)).ok());
  Result<FaceImages> bad = load_environment(source);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("square.png"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("2:1"), std::string::npos) << bad.error().message;
}

TEST(EnvironmentSource, EmptySourcesAreErrors) {
  EnvironmentSource s;
  s.kind = EnvironmentKind::LayoutFile;
  EXPECT_FALSE(load_environment(s).ok());
  s.kind = EnvironmentKind::EquirectFile;
  EXPECT_FALSE(load_environment(s).ok());
  s.kind = EnvironmentKind::FaceFiles;
  EXPECT_FALSE(load_environment(s).ok());
}

}  // namespace
}  // namespace envmap::io
