#include "gl/environment_textures.h"

#include <cstring>
#include <string>

#include "gl/atlas_image.h"

namespace envmap::gl {
namespace {

constexpr GLenum kTextureMaxLevel = 0x813D;  // GL_TEXTURE_MAX_LEVEL: GLES 3 and desktop only
constexpr GLenum kUnpackRowLength = 0x0CF2;  // GL_UNPACK_ROW_LENGTH: GLES 3 and desktop only

// Uploads level `level` in place when its size is unchanged, else (re)defines it.
void put_level(const GlApi& gl, GLenum target, int level, const Image& img, bool redefine) {
  if (redefine)
    gl.TexImage2D(target, level, GL_RGBA, img.width, img.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
  else
    gl.TexSubImage2D(target, level, 0, 0, img.width, img.height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
}

// Uploads rectangle r of `img` into level `level` in place: straight from the image when its rows are
// whole (then they are contiguous) or GL_UNPACK_ROW_LENGTH can skip the rest of each row, else
// packed into `scratch` first (GLES 2).
void put_rect(const GlApi& gl, GLenum target, int level, const Image& img, const AtlasRect& r,
              std::vector<uint8_t>& scratch) {
  const uint8_t* data = img.pixel(r.x, r.y);
  if (r.width != img.width && gl.caps.unpack_row_length) {
    gl.PixelStorei(kUnpackRowLength, img.width);
    gl.TexSubImage2D(target, level, r.x, r.y, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, data);
    gl.PixelStorei(kUnpackRowLength, 0);  // GL's default again: every other upload here is tightly packed
    return;
  }
  if (r.width != img.width) {
    const size_t row = static_cast<size_t>(r.width) * 4;
    scratch.resize(row * static_cast<size_t>(r.height));
    for (int y = 0; y < r.height; ++y)
      std::memcpy(scratch.data() + row * static_cast<size_t>(y), img.pixel(r.x, r.y + y), row);
    data = scratch.data();
  }
  gl.TexSubImage2D(target, level, r.x, r.y, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, data);
}

// One cube-map face and its box-filtered levels below it.
void put_cube_face(const GlApi& gl, CubeFace f, const Image& face, int levels, bool redefine) {
  const GLenum target = GL_TEXTURE_CUBE_MAP_POSITIVE_X + static_cast<GLenum>(face_index(f));
  put_level(gl, target, 0, face, redefine);
  Image level = face, smaller;
  for (int k = 1; k < levels; ++k) {
    box_downsample(level, smaller);
    put_level(gl, target, k, smaller, redefine);
    std::swap(level, smaller);
  }
}

// Binds `texture` and sets its min filter, only when `trilinear` differs from `current` (its state).
Status switch_min_filter(const GlApi& gl, GLenum target, GLuint texture, bool has_chain, bool& current,
                         bool trilinear) {
  if (trilinear && !has_chain) return Error{"trilinear sampling needs the texture's mip chain (uploaded with mipmaps)"};
  if (trilinear == current) return ok_status();
  gl.BindTexture(target, texture);
  gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, trilinear ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
  current = trilinear;
  return check_gl(gl, "switching the environment's texture filter");
}

}  // namespace

void set_environment_sampling(const GlApi& gl, GLenum target, bool trilinear, int level_count) {
  gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, trilinear ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
  gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl.TexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (gl.caps.texture_max_level) gl.TexParameteri(target, kTextureMaxLevel, level_count - 1);
}

Status AtlasTexture::upload(const GlApi& gl, const CubeFaces& faces, const AtlasLayout& layout, bool mipmaps) {
  if (mipmaps && !gl.caps.npot_mipmaps) return Error{"atlas mipmaps need GL_OES_texture_npot (or GLES 3)"};
  GLint max_size = 0;
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  if (layout.width() > max_size || layout.height() > max_size)
    return Error{"atlas " + std::to_string(layout.width()) + "x" + std::to_string(layout.height()) +
                 " exceeds GL_MAX_TEXTURE_SIZE " + std::to_string(max_size)};

  // Without GL_TEXTURE_MAX_LEVEL a mipmapped texture is complete only down to 1x1.
  const AtlasMips mips = !mipmaps                    ? AtlasMips::None
                         : gl.caps.texture_max_level ? AtlasMips::Exact
                                                     : AtlasMips::CompleteTo1x1;
  if (Status s = build_atlas_levels(faces, layout, mips, cpu_); !s) return s;
  const int levels = static_cast<int>(cpu_.images.size());
  const bool redefine = texture_ == 0 || width_ != layout.width() || height_ != layout.height() || levels_ != levels;
  if (texture_ == 0) gl.GenTextures(1, &texture_);
  gl.BindTexture(GL_TEXTURE_2D, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int k = 0; k < levels; ++k) put_level(gl, GL_TEXTURE_2D, k, cpu_.images[static_cast<size_t>(k)], redefine);
  set_environment_sampling(gl, GL_TEXTURE_2D, false, levels);
  mipmaps_ = mipmaps;
  trilinear_ = false;
  layout_ = layout;
  width_ = layout.width();
  height_ = layout.height();
  levels_ = levels;
  return check_gl(gl, "uploading the atlas texture");
}

Status AtlasTexture::update_faces(const GlApi& gl, const CubeFaces& faces, FaceMask changed) {
  if (texture_ == 0) return Error{"atlas: a face update needs a full upload first"};
  Result<AtlasLevelRects> rects = update_atlas_levels(faces, changed, cpu_);
  if (!rects) return rects.error();
  gl.BindTexture(GL_TEXTURE_2D, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (size_t k = 0; k < rects->size(); ++k)
    for (const AtlasRect& r : rects.value()[k])
      put_rect(gl, GL_TEXTURE_2D, static_cast<int>(k), cpu_.images[k], r, scratch_);
  return check_gl(gl, "updating atlas faces");
}

Status EnvironmentTexture::set_trilinear(const GlApi& gl, bool trilinear) {
  return switch_min_filter(gl, target_, texture_, has_mipmaps(), trilinear_, trilinear);
}

void EnvironmentTexture::delete_texture(const GlApi& gl) {
  if (texture_ != 0) gl.DeleteTextures(1, &texture_);
  texture_ = 0;
}

void AtlasTexture::release(const GlApi& gl) {
  delete_texture(gl);
  abandon();
}

Status CubeMapTexture::upload(const GlApi& gl, const CubeFaces& faces, bool mipmaps) {
  if (Status s = validate_cube_faces(faces); !s) return s;
  const int n = faces[0].width;
  GLint max_size = 0;
  gl.GetIntegerv(GL_MAX_CUBE_MAP_TEXTURE_SIZE, &max_size);
  if (n > max_size)
    return Error{"cube faces of " + std::to_string(n) + " exceed GL_MAX_CUBE_MAP_TEXTURE_SIZE " +
                 std::to_string(max_size)};
  if (mipmaps && !gl.caps.npot_mipmaps && (n & (n - 1)) != 0)
    return Error{"cube-map mipmaps of NPOT faces need GL_OES_texture_npot"};
  int levels = 1;
  if (mipmaps)
    for (int s = n; s > 1; s /= 2) ++levels;
  const bool redefine = texture_ == 0 || size_ != n || levels_ != levels;
  if (texture_ == 0) gl.GenTextures(1, &texture_);
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (CubeFace f : kAllCubeFaces) put_cube_face(gl, f, faces[static_cast<size_t>(face_index(f))], levels, redefine);
  set_environment_sampling(gl, GL_TEXTURE_CUBE_MAP, false, levels);
  mipmaps_ = mipmaps;
  trilinear_ = false;
  size_ = n;
  levels_ = levels;
  return check_gl(gl, "uploading the cube map");
}

Status CubeMapTexture::update_faces(const GlApi& gl, const CubeFaces& faces, FaceMask changed) {
  if (texture_ == 0) return Error{"cube map: a face update needs a full upload first"};
  for (CubeFace f : kAllCubeFaces) {
    const Image& face = faces[static_cast<size_t>(face_index(f))];
    if (changed.test(static_cast<size_t>(face_index(f))) && !face.is(size_, size_))
      return Error{"cube map: face " + std::string(face_name(f)) + " is " + std::to_string(face.width) + "x" +
                   std::to_string(face.height) + ", the cube map's faces are " + std::to_string(size_)};
  }
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (CubeFace f : kAllCubeFaces)
    if (changed.test(static_cast<size_t>(face_index(f))))
      put_cube_face(gl, f, faces[static_cast<size_t>(face_index(f))], levels_, false);
  return check_gl(gl, "updating cube-map faces");
}

void CubeMapTexture::release(const GlApi& gl) {
  delete_texture(gl);
  abandon();
}

}  // namespace envmap::gl
