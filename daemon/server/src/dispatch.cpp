// The request handlers: decode, check the connection's state, answer or queue a render.
#include <string>

#include "gl/context.h"
#include "server/log.h"
#include "server/server.h"
#include "server_send.h"
#include "server/wire_convert.h"

namespace envmap::server {

using protocol::ErrorCode;

namespace {

constexpr uint64_t kFrameOverhead = 24 + 80;  // frame header + frame's fixed body (SPEC §5.7)

uint64_t elapsed_ns(std::chrono::steady_clock::time_point since) {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - since).count());
}

std::optional<protocol::Backend> wire_backend(std::string_view name) {
  if (name == "egl-device") return protocol::Backend::EglDevice;
  if (name == "egl-gbm") return protocol::Backend::EglGbm;
  if (name == "egl-surfaceless") return protocol::Backend::EglSurfaceless;
  if (name == "osmesa") return protocol::Backend::OsMesa;
  return std::nullopt;
}

}  // namespace

void Server::send_error(Session& s, uint64_t request_id, ErrorCode code, uint16_t failed_type, std::string detail) {
  ++stats_.message_errors;
  log_debug(s.name + ": " + std::string(protocol::error_code_name(code)) + ": " + detail);
  send(s, protocol::make_error_reply(protocol::MessageError{code, std::move(detail)}, failed_type, config_.limits), request_id);
}

void Server::handle_frame(Session& s, const protocol::Frame& frame) {
  ++stats_.requests_total;
  const uint64_t id = frame.header.request_id;
  const uint16_t type = frame.header.type;
  protocol::DecodeResult<protocol::Request> request = protocol::decode_request(frame, config_.limits);
  if (!request) {
    send_error(s, id, request.error().code, type, request.error().detail);
    return;
  }
  const bool is_hello = std::holds_alternative<protocol::Hello>(request.value());
  if (stopping_ && !is_hello) {
    send_error(s, id, ErrorCode::ShuttingDown, type, "the daemon is shutting down");
    return;
  }
  if (!s.hello_done && !is_hello) {
    send_error(s, id, ErrorCode::HelloRequired, type, "the first request must be hello");
    return;
  }
  std::visit([&](auto& m) { handle(s, id, m); }, request.value());
}

protocol::HelloReply Server::hello_reply(const Session& s, uint32_t version) const {
  protocol::HelloReply r;
  r.version = version;
  for (uint32_t m = 0; m < protocol::kRenderModeCount; ++m) {
    const auto mode = static_cast<protocol::RenderMode>(m);
    if (renderer_->has_gl() || mode == protocol::RenderMode::Raytrace) r.capabilities.modes.push_back(mode);
  }
  r.capabilities.formats = {protocol::ImageFormat::RawRgba8, protocol::ImageFormat::Png};
  r.capabilities.deliveries = {protocol::Delivery::Inline};
  if (s.can_pass_fds) r.capabilities.deliveries.push_back(protocol::Delivery::Memfd);
  for (std::string_view name : gl::backend_names())
    if (name != "osmesa" || gl::osmesa_built())
      if (auto b = wire_backend(name)) r.capabilities.backends.push_back(*b);
  r.capabilities.active_backend = wire_backend(renderer_->backend_name()).value_or(protocol::Backend::EglSurfaceless);
  r.limits = config_.limits;
  r.server_description = "envmapd 0.1.0, " + renderer_->describe();
  return r;
}

void Server::handle(Session& s, uint64_t id, const protocol::Hello& m) {
  const uint16_t type = static_cast<uint16_t>(protocol::MessageType::Hello);
  if (s.hello_done) return send_error(s, id, ErrorCode::HelloRepeated, type, "hello was already done on this connection");
  const std::optional<uint32_t> version = protocol::negotiate_version({m.min_version, m.max_version});
  if (!version) {
    send_error(s, id, ErrorCode::UnsupportedVersion, type,
               "no common protocol version: client speaks " + std::to_string(m.min_version) + ".." + std::to_string(m.max_version) +
                   ", daemon " + std::to_string(protocol::kMinProtocolVersion) + ".." + std::to_string(protocol::kMaxProtocolVersion));
    s.closing = true;
    return;
  }
  s.hello_done = true;
  s.version = *version;
  if (!m.client_name.empty()) s.name = "client " + std::to_string(s.id) + " (" + m.client_name + ")";
  log_debug(s.name + ": hello, version " + std::to_string(*version));
  send(s, hello_reply(s, *version), id);
}

void Server::handle(Session& s, uint64_t id, const protocol::SelectScene& m) {
  if (auto err = scene_.select(m, meshes_, config_.limits))
    return send_error(s, id, err->code, static_cast<uint16_t>(protocol::MessageType::SelectScene), err->detail);
  uv_cache_.clear();  // keyed on the generation anyway; this frees the old buffers' reason to exist
  send(s, protocol::Ack{}, id);
}

void Server::handle(Session& s, uint64_t id, protocol::UploadMesh& m) {
  Mesh mesh;
  mesh.positions.reserve(m.positions.size());
  for (const protocol::Vec3f& p : m.positions) mesh.positions.push_back(to_glm(p));
  mesh.normals.reserve(m.normals.size());
  for (const protocol::Vec3f& n : m.normals) mesh.normals.push_back(to_glm(n));
  mesh.indices = std::move(m.indices);
  const uint16_t type = static_cast<uint16_t>(protocol::MessageType::UploadMesh);
  if (Status v = validate_mesh(mesh); !v) return send_error(s, id, ErrorCode::InvalidField, type, "upload_mesh: " + v.error().message);
  std::optional<protocol::MeshId> mid = meshes_.add(std::move(mesh));
  if (!mid) return send_error(s, id, ErrorCode::Busy, type, "every mesh slot is taken (--max-meshes); release one");
  stats_.meshes_live = meshes_.live();
  send(s, protocol::MeshUploaded{*mid}, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::ReleaseMesh& m) {
  if (auto code = meshes_.check(m.mesh))
    return send_error(s, id, *code, static_cast<uint16_t>(protocol::MessageType::ReleaseMesh), "release_mesh: no live mesh with that id");
  meshes_.release(m.mesh);
  stats_.meshes_live = meshes_.live();
  send(s, protocol::Ack{}, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::UploadEnvironment& m) {
  if (auto err = scene_.set_environment(m))
    return send_error(s, id, err->code, static_cast<uint16_t>(protocol::MessageType::UploadEnvironment), err->detail);
  send(s, protocol::Ack{}, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::Render& m) {
  const uint16_t type = static_cast<uint16_t>(protocol::MessageType::Render);
  const gl::RenderMode mode = to_gl(m.mode);
  if (!renderer_->has_gl() && mode != gl::RenderMode::Raytrace)
    return send_error(s, id, ErrorCode::UnsupportedMode, type, "this daemon runs without GL: only raytrace renders");
  if (m.box_projection && mode != gl::RenderMode::Raytrace && !gl::mode_supports_box_projection(mode))
    return send_error(s, id, ErrorCode::UnsupportedMode, type, "box projection does not apply to mode " + std::string(gl::mode_name(mode)));
  if (m.box_projection && !scene_.has_room())
    return send_error(s, id, ErrorCode::UnsupportedMode, type, "box projection needs a room (select_scene.room)");
  if (m.delivery == protocol::Delivery::Memfd && !s.can_pass_fds)
    return send_error(s, id, ErrorCode::UnsupportedDelivery, type, "memfd delivery needs a Unix socket");
  // SPEC §5.6: a raw frame (24 header + 80 fixed body + pixels, or the memfd image) must fit
  // max_frame_bytes. 64-bit: the decoder bounded width and height; the product cannot overflow.
  // A PNG's size is known only once encoded: render_job checks it then.
  const uint64_t raw_bytes = uint64_t{m.width} * m.height * 4;
  if (m.format == protocol::ImageFormat::RawRgba8 && raw_bytes + kFrameOverhead > config_.limits.max_frame_bytes)
    return send_error(s, id, ErrorCode::LimitExceeded, type,
                      "a " + std::to_string(m.width) + "x" + std::to_string(m.height) + " frame exceeds max_frame_bytes = " +
                          std::to_string(config_.limits.max_frame_bytes));
  if (Status v = validate_pose(pose_of(m)); !v) return send_error(s, id, ErrorCode::InvalidField, type, "render: " + v.error().message);
  std::optional<RenderJob> old = scheduler_.submit(s.id, RenderJob{id, with_kiosk_pose(m), std::chrono::steady_clock::now()});
  if (old) {
    ++stats_.frames_superseded;
    send_error(s, old->request_id, ErrorCode::Superseded, type, "a newer render on this connection replaced it");
  }
}

void Server::handle(Session& s, uint64_t id, const protocol::GetUvs& m) {
  const uint16_t type = static_cast<uint16_t>(protocol::MessageType::GetUvs);
  const auto start = std::chrono::steady_clock::now();
  Result<ObjectTransform> transform = ObjectTransform::from_model(to_glm(m.object_transform));
  if (!transform) return send_error(s, id, ErrorCode::InvalidField, type, "get_uvs.object_transform: " + transform.error().message);
  UvOptions options;
  options.layout.face_size = static_cast<int>(std::min<uint32_t>(m.face_size, AtlasLayout::kMaxFaceSize + 1u));
  options.layout.gutter = static_cast<int>(std::min<uint32_t>(m.gutter, AtlasLayout::kMaxGutter + 1u));
  options.layout.arrangement = to_geometry(m.atlas_layout);
  options.cull_backfaces = m.cull_backfaces;
  if (Status v = options.layout.validate(); !v) return send_error(s, id, ErrorCode::InvalidField, type, "get_uvs: " + v.error().message);
  const glm::vec3 eye = to_glm(m.eye);
  const UvCacheKey key = UvCacheKey::make(scene_.geometry_generation(), transform.value(), eye, options);
  bool generated = false;
  Result<const UvBuffer*> buffer = uv_cache_.get_or_generate(key, [&](UvBuffer& out) {
    generated = true;
    return uv_generator_.generate(scene_.mesh(), transform.value(), eye, options, out);
  });
  if (!buffer) return send_error(s, id, ErrorCode::InvalidField, type, "get_uvs: " + buffer.error().message);
  if (generated) ++stats_.uv_buffers_generated;
  else ++stats_.uv_cache_hits;
  const UvBuffer& b = *buffer.value();
  if (b.vertices.size() > config_.limits.max_uv_vertices || b.indices.size() > config_.limits.max_uv_indices)
    return send_error(s, id, ErrorCode::LimitExceeded, type, "the UV buffer exceeds max_uv_vertices or max_uv_indices");
  const uint64_t reply_bytes = uint64_t{b.vertices.size()} * sizeof(UvVertex) + uint64_t{b.indices.size()} * 4 + 4096;
  if (reply_bytes > config_.limits.max_frame_bytes)
    return send_error(s, id, ErrorCode::LimitExceeded, type, "the UV buffer exceeds max_frame_bytes");
  fill_uv_reply(b, m.uv_kind, uv_reply_);  // a reused reply: steady-state requests do not allocate
  uv_reply_.counters.generate_ns = generated ? elapsed_ns(start) : 0;
  send(s, uv_reply_, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::GetStats&) {
  protocol::StatsReply r = stats_;
  r.uptime_ns = elapsed_ns(started_);
  r.clients_connected = sessions_.size();
  r.meshes_live = meshes_.live();
  // get_uvs and atlas-mode renders alike: a render whose eye, mirror and options are unchanged (a
  // turned view, a re-render) reuses the renderer's UV buffer.
  if (renderer_) {
    r.uv_buffers_generated += renderer_->uv_generations();
    r.uv_cache_hits += renderer_->uv_reuses();
  }
  send(s, r, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::Ping& m) { send(s, protocol::Pong{m.payload}, id); }

}  // namespace envmap::server
