#include "uv_export.h"

#include <cstdio>

#include "protocol/codec.h"

namespace envmapctl {
namespace p = envmap::protocol;

namespace {

constexpr const char* kFaceNames[6] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};

// %.9g round-trips every float.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

const char* kind_name(p::UvKind kind) {
  switch (kind) {
    case p::UvKind::Affine: return "affine";
    case p::UvKind::Projective: return "projective";
    case p::UvKind::Both: return "both";
  }
  return "?";
}

}  // namespace

std::vector<uint8_t> uv_buffer_binary(const p::UvBufferReply& uvs) {
  // The file is version 1's body whatever the session negotiated, so its layout never depends on
  // the daemon: version 2's environment generation is not part of it.
  p::UvBufferReply v1 = uvs;
  v1.environment_generation.reset();
  std::vector<uint8_t> frame = p::encode(v1, /*request_id=*/1);
  return std::vector<uint8_t>(frame.begin() + p::kHeaderSize, frame.end());
}

std::string uv_buffer_obj(const p::UvBufferReply& uvs) {
  const p::AtlasExtent atlas = p::atlas_extent(uvs.atlas_layout, uvs.face_size, uvs.gutter);
  std::string out = "# envmapd uv_buffer: " + std::to_string(uvs.vertices.size()) + " vertices, " +
                    std::to_string(uvs.indices.size() / 3) + " triangles, uv_kind " + kind_name(uvs.uv_kind) +
                    ", atlas " + std::string(p::atlas_layout_name(uvs.atlas_layout)) + " " +
                    std::to_string(atlas.width) + "x" + std::to_string(atlas.height) + " (face " +
                    std::to_string(uvs.face_size) + ", gutter " + std::to_string(uvs.gutter) + ")\n";
  const bool affine = uvs.uv_kind != p::UvKind::Projective;
  for (const p::UvVertex& v : uvs.vertices)
    out += "v " + num(v.position.x) + " " + num(v.position.y) + " " + num(v.position.z) + "\n";
  for (const p::UvVertex& v : uvs.vertices)
    out += "vn " + num(v.normal.x) + " " + num(v.normal.y) + " " + num(v.normal.z) + "\n";
  for (const p::UvVertex& v : uvs.vertices) {
    // A viewer can only interpolate affinely: dividing uvq by q gives each vertex's exact point.
    const double q = static_cast<double>(v.uvq.z);
    const double u = affine ? static_cast<double>(v.uv.x) : (q != 0.0 ? static_cast<double>(v.uvq.x) / q : 0.0);
    const double t = affine ? static_cast<double>(v.uv.y) : (q != 0.0 ? static_cast<double>(v.uvq.y) / q : 0.0);
    out += "vt " + num(u) + " " + num(t) + "\n";
  }
  for (int f = 0; f < 6; ++f) {
    const p::FaceRange& range = uvs.faces[static_cast<size_t>(f)];
    if (range.index_count == 0) continue;
    out += std::string("g face_") + kFaceNames[f] + "\n";
    // The decoder has checked every range lies inside indices and every index inside vertices.
    for (uint32_t i = range.first_index; i + 2 < range.first_index + range.index_count; i += 3) {
      out += "f";
      for (uint32_t k = 0; k < 3; ++k) {
        const std::string n = std::to_string(uvs.indices[i + k] + 1);  // OBJ counts from 1
        out += " " + n + "/" + n + "/" + n;
      }
      out += "\n";
    }
  }
  return out;
}

std::string uv_buffer_json(const p::UvBufferReply& uvs) {
  const p::AtlasExtent atlas = p::atlas_extent(uvs.atlas_layout, uvs.face_size, uvs.gutter);
  const p::UvCounters& c = uvs.counters;
  std::string out = "{\n";
  out += "  \"uv_kind\": \"" + std::string(kind_name(uvs.uv_kind)) + "\",\n";
  out += "  \"atlas_layout\": \"" + std::string(p::atlas_layout_name(uvs.atlas_layout)) + "\",\n";
  out += "  \"face_size\": " + std::to_string(uvs.face_size) + ",\n  \"gutter\": " + std::to_string(uvs.gutter) + ",\n";
  out += "  \"atlas_width\": " + std::to_string(atlas.width) +
         ",\n  \"atlas_height\": " + std::to_string(atlas.height) + ",\n";
  out += "  \"counters\": {\"triangles_in\": " + std::to_string(c.triangles_in) +
         ", \"culled\": " + std::to_string(c.culled) + ", \"clipped\": " + std::to_string(c.clipped) +
         ", \"subdivided\": " + std::to_string(c.subdivided) +
         ", \"triangles_out\": " + std::to_string(c.triangles_out) +
         ", \"generate_ns\": " + std::to_string(c.generate_ns) + "},\n";
  out += "  \"faces\": [";
  for (size_t f = 0; f < 6; ++f) {
    out += std::string(f ? ", " : "") + "{\"face\": \"" + kFaceNames[f] +
           "\", \"first_index\": " + std::to_string(uvs.faces[f].first_index) +
           ", \"index_count\": " + std::to_string(uvs.faces[f].index_count) + "}";
  }
  out += "],\n  \"vertices\": [";
  for (size_t i = 0; i < uvs.vertices.size(); ++i) {
    const p::UvVertex& v = uvs.vertices[i];
    out += std::string(i ? ",\n    " : "\n    ") + "{\"position\": [" + num(v.position.x) + ", " + num(v.position.y) +
           ", " + num(v.position.z) + "], \"normal\": [" + num(v.normal.x) + ", " + num(v.normal.y) + ", " +
           num(v.normal.z) + "], \"uv\": [" + num(v.uv.x) + ", " + num(v.uv.y) + "], \"uvq\": [" + num(v.uvq.x) + ", " +
           num(v.uvq.y) + ", " + num(v.uvq.z) + "], \"face\": " + std::to_string(v.face) + "}";
  }
  out += "\n  ],\n  \"indices\": [";
  for (size_t i = 0; i < uvs.indices.size(); ++i) out += (i ? ", " : "") + std::to_string(uvs.indices[i]);
  out += "]\n}\n";
  return out;
}

}  // namespace envmapctl
