#include "gl/environment_textures.h"

#include "gl/atlas_image.h"

namespace envmap::gl {
namespace {

constexpr GLenum kTextureMaxLevel = 0x813D;  // GL_TEXTURE_MAX_LEVEL: GLES 3 and desktop only

// Uploads level `level` in place when its size is unchanged, else (re)defines it.
void put_level(const GlApi& gl, GLenum target, int level, const Image& img, bool redefine) {
  if (redefine)
    gl.TexImage2D(target, level, GL_RGBA, img.width, img.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
  else
    gl.TexSubImage2D(target, level, 0, 0, img.width, img.height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
}

}  // namespace

void set_environment_sampling(const GlApi& gl, GLenum target, bool mipmapped, int level_count) {
  gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, mipmapped ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
  gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl.TexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (gl.caps.texture_max_level) gl.TexParameteri(target, kTextureMaxLevel, mipmapped ? level_count - 1 : 0);
}

Status AtlasTexture::upload(const GlApi& gl, const CubeFaces& faces, const AtlasLayout& layout, bool mipmaps) {
  if (mipmaps && !gl.caps.npot_mipmaps) return Error{"atlas mipmaps need GL_OES_texture_npot (or GLES 3)"};
  GLint max_size = 0;
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  if (layout.width() > max_size || layout.height() > max_size)
    return Error{"atlas " + std::to_string(layout.width()) + "x" + std::to_string(layout.height()) + " exceeds GL_MAX_TEXTURE_SIZE " +
                 std::to_string(max_size)};

  std::vector<Image> chain;
  if (mipmaps) {
    // Without GL_TEXTURE_MAX_LEVEL a mipmapped texture is complete only down to 1x1.
    Result<std::vector<Image>> built = build_atlas_mip_chain(faces, layout, !gl.caps.texture_max_level);
    if (!built) return built.error();
    chain = std::move(built.value());
  } else if (Status s = build_atlas_image(faces, layout, level0_); !s) {
    return s;
  }
  const int levels = mipmaps ? static_cast<int>(chain.size()) : 1;
  const bool redefine = texture_ == 0 || width_ != layout.width() || height_ != layout.height() || levels_ != levels;
  if (texture_ == 0) gl.GenTextures(1, &texture_);
  gl.BindTexture(GL_TEXTURE_2D, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int k = 0; k < levels; ++k) put_level(gl, GL_TEXTURE_2D, k, mipmaps ? chain[static_cast<size_t>(k)] : level0_, redefine);
  set_environment_sampling(gl, GL_TEXTURE_2D, mipmaps, levels);
  layout_ = layout;
  width_ = layout.width();
  height_ = layout.height();
  levels_ = levels;
  return check_gl(gl, "uploading the atlas texture");
}

void AtlasTexture::release(const GlApi& gl) {
  if (texture_ != 0) gl.DeleteTextures(1, &texture_);
  abandon();
}

Status CubeMapTexture::upload(const GlApi& gl, const CubeFaces& faces, bool mipmaps) {
  if (Status s = validate_cube_faces(faces); !s) return s;
  const int n = faces[0].width;
  GLint max_size = 0;
  gl.GetIntegerv(GL_MAX_CUBE_MAP_TEXTURE_SIZE, &max_size);
  if (n > max_size) return Error{"cube faces of " + std::to_string(n) + " exceed GL_MAX_CUBE_MAP_TEXTURE_SIZE " + std::to_string(max_size)};
  if (mipmaps && !gl.caps.npot_mipmaps && (n & (n - 1)) != 0) return Error{"cube-map mipmaps of NPOT faces need GL_OES_texture_npot"};
  int levels = 1;
  if (mipmaps)
    for (int s = n; s > 1; s /= 2) ++levels;
  const bool redefine = texture_ == 0 || size_ != n || levels_ != levels;
  if (texture_ == 0) gl.GenTextures(1, &texture_);
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (CubeFace f : kAllCubeFaces) {
    const GLenum target = GL_TEXTURE_CUBE_MAP_POSITIVE_X + static_cast<GLenum>(face_index(f));
    const Image& face = faces[static_cast<size_t>(face_index(f))];
    put_level(gl, target, 0, face, redefine);
    Image level = face, smaller;
    for (int k = 1; k < levels; ++k) {
      box_downsample(level, smaller);
      put_level(gl, target, k, smaller, redefine);
      std::swap(level, smaller);
    }
  }
  set_environment_sampling(gl, GL_TEXTURE_CUBE_MAP, mipmaps, levels);
  size_ = n;
  levels_ = levels;
  return check_gl(gl, "uploading the cube map");
}

void CubeMapTexture::release(const GlApi& gl) {
  if (texture_ != 0) gl.DeleteTextures(1, &texture_);
  abandon();
}

}  // namespace envmap::gl
