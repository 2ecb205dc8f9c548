// The environment as GL textures: the atlas (one 2D texture, faces plus neighbour-filled gutters,
// optional mipmaps that keep their gutters) and the same faces as a native cube map. Both are created
// once and updated in place (glTexSubImage2D) when new faces of the same size arrive; update_faces
// re-uploads only what some changed faces feed, so a camera refreshing one face pays for one.
//
// A texture uploaded with its mip chain samples either way, chosen per frame (set_trilinear): bilinear
// from level 0 only (GL_LINEAR; the chain is then never read) or trilinear over the chain. So one
// renderer built with mipmaps serves frames of both kinds, and a bilinear frame from it is the frame a
// texture without the chain gives.
#pragma once

#include <vector>

#include "common/result.h"
#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "gl/atlas_levels.h"
#include "gl/cube_faces.h"
#include "gl/gl_api.h"

namespace envmap::gl {

// What the atlas and the cube map share: the texture's GL name, whether its mip chain was uploaded,
// and the minification filter the draws that follow sample it with.
class EnvironmentTexture {
 public:
  // Trilinear over the mip chain or bilinear from level 0 for the draws that follow; sets
  // GL_TEXTURE_MIN_FILTER (binding the texture) only when that changes. Trilinear needs the chain
  // (upload with mipmaps). An upload starts bilinear.
  Status set_trilinear(const GlApi& gl, bool trilinear);
  bool has_mipmaps() const { return mipmaps_; }
  GLuint texture() const { return texture_; }

 protected:
  explicit EnvironmentTexture(GLenum target) : target_(target) {}
  void delete_texture(const GlApi& gl);

  GLenum target_;  // GL_TEXTURE_2D or GL_TEXTURE_CUBE_MAP
  GLuint texture_ = 0;
  bool mipmaps_ = false;  // uploaded with its mip chain
  bool trilinear_ = false;
};

class AtlasTexture : public EnvironmentTexture {
 public:
  AtlasTexture() : EnvironmentTexture(GL_TEXTURE_2D) {}
  // Builds the atlas image(s) on the CPU (atlas_image.h) and uploads them. With mipmaps the chain goes
  // as deep as the layout's gutter keeps it exact (exact_atlas_levels; the renderer widens the gutter
  // for it, mipmapped_gutter), then on GLES 2 on to 1x1 (atlas_levels.h). Mipmaps need NPOT mipmap
  // support (OES_texture_npot, GLES 3 or desktop); without it the call fails rather than silently
  // drawing unfiltered.
  Status upload(const GlApi& gl, const CubeFaces& faces, const AtlasLayout& layout, bool mipmaps);
  // `faces` are those of the last upload with the ones in `changed` replaced (same size): rebuilds on
  // the CPU and re-uploads, at every level, only the texels they feed (atlas_levels.h). The texture
  // then holds what upload(faces) would give, bit for bit.
  Status update_faces(const GlApi& gl, const CubeFaces& faces, FaceMask changed);
  void release(const GlApi& gl);
  void abandon() { *this = AtlasTexture{}; }

  const AtlasLayout& layout() const { return layout_; }

 private:
  AtlasLayout layout_{};
  int width_ = 0, height_ = 0, levels_ = 0;
  AtlasLevels cpu_;               // what the texture holds, kept for update_faces
  std::vector<uint8_t> scratch_;  // a rectangle packed for upload (GLES 2 has no UNPACK_ROW_LENGTH)
};

class CubeMapTexture : public EnvironmentTexture {
 public:
  CubeMapTexture() : EnvironmentTexture(GL_TEXTURE_CUBE_MAP) {}
  Status upload(const GlApi& gl, const CubeFaces& faces, bool mipmaps);
  // Re-uploads the faces in `changed` (and their mip levels); they must have the uploaded size.
  Status update_faces(const GlApi& gl, const CubeFaces& faces, FaceMask changed);
  void release(const GlApi& gl);
  void abandon() { *this = CubeMapTexture{}; }

 private:
  int size_ = 0, levels_ = 0;
};

// Sampler state shared by every environment texture: bilinear (the reference's lookup) or trilinear,
// clamped to the edge (the gutters, not wrapping, supply the neighbours), and where GL has
// GL_TEXTURE_MAX_LEVEL the chain's end at level_count - 1 (whichever filter: a bilinear texture reads
// level 0 only, and a later switch to trilinear then needs no other parameter).
void set_environment_sampling(const GlApi& gl, GLenum target, bool trilinear, int level_count);

}  // namespace envmap::gl
