// The request handlers on the event loop: decode, check the connection's state and the request's
// cost, then answer at once (the cheap requests) or hand the work to a worker thread (jobs.cpp).
#include <unistd.h>

#include <algorithm>
#include <string>

#include "gl/context.h"
#include "server/log.h"
#include "server/server.h"
#include "server_send.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using protocol::MessageType;

namespace {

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

constexpr uint16_t type_of(MessageType t) { return static_cast<uint16_t>(t); }

// The types version 2 added: a version 1 connection does not have them (SPEC.md §8).
bool version2_only(uint16_t type) {
  return type == type_of(MessageType::ReleaseFrame) || type == type_of(MessageType::GetResources) || type == type_of(MessageType::KeepMesh);
}

uint32_t clamp32(uint64_t v) { return static_cast<uint32_t>(std::min<uint64_t>(v, UINT32_MAX)); }

}  // namespace

void Server::handle_frame(Session& s, protocol::Frame& frame) {
  ++stats_.requests_total;
  const uint64_t id = frame.header.request_id;
  const uint16_t type = frame.header.type;
  const bool upload = type == type_of(MessageType::UploadMesh) || type == type_of(MessageType::UploadEnvironment);
  // An upload's body reservation (admit_body) goes with its frame, whatever becomes of it.
  Reservation input;
  if (upload && !s.inputs.empty()) {
    input = std::move(s.inputs.front());
    s.inputs.pop_front();
  }
  if (version2_only(type) && s.hello_done && s.version < 2)
    return send_error(s, id, ErrorCode::UnknownMessageType, type, "message type " + std::to_string(type) + " needs protocol version 2");
  const bool is_hello = type == type_of(MessageType::Hello);
  if (stopping_ && !is_hello) return send_error(s, id, ErrorCode::ShuttingDown, type, "the daemon is shutting down");
  if (!s.hello_done && !is_hello) return send_error(s, id, ErrorCode::HelloRequired, type, "the first request must be hello");
  if (upload) {
    // Parsing a large body is work: the decode thread does it, with the body's reservation.
    return post_upload(s, std::move(frame), std::move(input));
  }
  protocol::DecodeResult<protocol::Request> request = protocol::decode_request(frame, config_.limits);
  if (!request) return send_error(s, id, request.error().code, type, request.error().detail);
  std::visit([&](auto& m) { handle(s, id, m); }, request.value());
}

protocol::HelloReply Server::hello_reply(const Session& s, uint32_t version) const {
  protocol::HelloReply r;
  r.version = version;
  for (uint32_t m = 0; m < protocol::kRenderModeCount; ++m) {
    const auto mode = static_cast<protocol::RenderMode>(m);
    if (gl_->has_gl() || mode == protocol::RenderMode::Raytrace) r.capabilities.modes.push_back(mode);
  }
  r.capabilities.formats = {protocol::ImageFormat::RawRgba8, protocol::ImageFormat::Png};
  r.capabilities.deliveries = {protocol::Delivery::Inline};
  if (s.can_pass_fds) r.capabilities.deliveries.push_back(protocol::Delivery::Memfd);
  for (std::string_view name : gl::backend_names())
    if (name != "osmesa" || gl::osmesa_built())
      if (auto b = wire_backend(name)) r.capabilities.backends.push_back(*b);
  r.capabilities.active_backend = wire_backend(gl_->backend_name()).value_or(protocol::Backend::EglSurfaceless);
  r.limits = config_.limits;
  r.server_description = "envmapd 0.2.0, " + gl_->describe();
  return r;
}

void Server::handle(Session& s, uint64_t id, const protocol::Hello& m) {
  const uint16_t type = type_of(MessageType::Hello);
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
  const uint16_t type = type_of(MessageType::SelectScene);
  std::shared_ptr<const Mesh> uploaded;
  if (const auto* mesh_id = std::get_if<protocol::MeshId>(&m.object)) {
    if (auto code = meshes_.check(*mesh_id)) return send_error(s, id, *code, type, "select_scene.object: mesh id names no live mesh");
    uploaded = meshes_.get(*mesh_id);
  } else if (builtin_triangles(m.object) > config_.limits.max_scene_triangles) {
    return send_error(s, id, ErrorCode::LimitExceeded, type,
                      "select_scene.object: more than max_scene_triangles = " + std::to_string(config_.limits.max_scene_triangles));
  }
  std::shared_ptr<CancelToken> token = start_job(s);
  const ClientId client = s.id;
  gl_thread_->post([this, client, id, m, uploaded, token] {
    std::optional<protocol::MessageError> err = gl_->select(m, uploaded);
    mailbox_->post([this, client, id, err, token] {
      if (Session* live = find(client)) {
        if (err) send_error(*live, id, type_of(MessageType::SelectScene), *err);
        else send(*live, protocol::Ack{}, id);
      }
      finish_job(client, token);
    });
  }, token);
}

void Server::handle(Session&, uint64_t, protocol::UploadMesh&) {}               // decoded on the decode thread (jobs.cpp)
void Server::handle(Session&, uint64_t, const protocol::UploadEnvironment&) {}  // likewise

void Server::handle(Session& s, uint64_t id, const protocol::ReleaseMesh& m) {
  const uint16_t type = type_of(MessageType::ReleaseMesh);
  if (auto code = meshes_.check(m.mesh)) return send_error(s, id, *code, type, "release_mesh: no live mesh with that id");
  if (!meshes_.owned_by(m.mesh, s.id))
    return send_error(s, id, ErrorCode::NotOwner, type, "release_mesh: the mesh belongs to another connection");
  meshes_.release(m.mesh);
  stats_.meshes_live = meshes_.live();
  send(s, protocol::Ack{}, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::KeepMesh& m) {
  const uint16_t type = type_of(MessageType::KeepMesh);
  if (auto code = meshes_.check(m.mesh)) return send_error(s, id, *code, type, "keep_mesh: no live mesh with that id");
  if (!meshes_.owned_by(m.mesh, s.id)) return send_error(s, id, ErrorCode::NotOwner, type, "keep_mesh: the mesh belongs to another connection");
  const auto& uids = config_.persistent_mesh_uids;
  if (s.peer.tcp || std::find(uids.begin(), uids.end(), s.peer.uid) == uids.end())
    return send_error(s, id, ErrorCode::NotOwner, type, "keep_mesh: " + describe(s.peer) + " may not keep meshes (persistent_mesh_uids)");
  meshes_.make_persistent(m.mesh);
  send(s, protocol::Ack{}, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::ReleaseFrame& m) {
  auto& frames = s.memfd_frames;
  auto it = std::find_if(frames.begin(), frames.end(), [&](const Session::MemfdFrame& f) { return f.sequence == m.sequence; });
  if (it == frames.end())
    return send_error(s, id, ErrorCode::InvalidField, type_of(MessageType::ReleaseFrame),
                      "release_frame: no memfd frame " + std::to_string(m.sequence) + " in flight on this connection");
  frames.erase(it);  // its reservation goes with it
  send(s, protocol::Ack{}, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::Render& m) {
  const uint16_t type = type_of(MessageType::Render);
  const gl::RenderMode mode = to_gl(m.mode);
  if (!gl_->has_gl() && mode != gl::RenderMode::Raytrace)
    return send_error(s, id, ErrorCode::UnsupportedMode, type, "this daemon runs without GL: only raytrace renders");
  if (m.box_projection && mode != gl::RenderMode::Raytrace && !gl::mode_supports_box_projection(mode))
    return send_error(s, id, ErrorCode::UnsupportedMode, type, "box projection does not apply to mode " + std::string(gl::mode_name(mode)));
  if (m.box_projection && !gl_->scene_has_room())
    return send_error(s, id, ErrorCode::UnsupportedMode, type, "box projection needs a room (select_scene.room)");
  if (m.delivery == protocol::Delivery::Memfd && !s.can_pass_fds)
    return send_error(s, id, ErrorCode::UnsupportedDelivery, type, "memfd delivery needs a Unix socket");
  // SPEC §5.6: a raw inline frame (24 header + 80 fixed body + the pixels padded to 8) must fit
  // max_frame_bytes, and a raw memfd image too. 64-bit: the decoder bounded width and height.
  // A PNG's size is known only once encoded: the job checks it then.
  const uint64_t raw = uint64_t{m.width} * m.height * 4;
  const uint64_t frame_bytes = m.delivery == protocol::Delivery::Inline ? raw_inline_frame_bytes(m.width, m.height) : raw;
  if (m.format == protocol::ImageFormat::RawRgba8 && frame_bytes > config_.limits.max_frame_bytes)
    return send_error(s, id, ErrorCode::LimitExceeded, type,
                      "a " + std::to_string(m.width) + "x" + std::to_string(m.height) + " raw frame is " + std::to_string(frame_bytes) +
                          " bytes, more than max_frame_bytes = " + std::to_string(config_.limits.max_frame_bytes) + "; ask for png or memfd");
  // A frame whose image alone is larger than a connection may have in flight can never be sent.
  if (m.delivery == protocol::Delivery::Memfd && m.format == protocol::ImageFormat::RawRgba8 && raw > config_.max_memfd_bytes)
    return send_error(s, id, ErrorCode::LimitExceeded, type,
                      "a " + format_bytes(raw) + " memfd frame is more than a connection may have in flight (max_memfd_bytes = " +
                          format_bytes(config_.max_memfd_bytes) + ")");
  if (Status v = validate_pose(pose_of(m)); !v) return send_error(s, id, ErrorCode::InvalidField, type, "render: " + v.error().message);
  const bool trace = mode == gl::RenderMode::Raytrace;
  // One pending render per connection, whichever thread it is for: the newest wins.
  RenderScheduler<RenderJob>& mine = trace ? trace_renders_ : gl_renders_;
  RenderScheduler<RenderJob>& other = trace ? gl_renders_ : trace_renders_;
  std::optional<RenderJob> old = other.cancel(s.id);
  if (std::optional<RenderJob> replaced = mine.submit(s.id, RenderJob{id, with_kiosk_pose(m), std::chrono::steady_clock::now()})) old = replaced;
  if (old) {
    ++stats_.frames_superseded;
    send_error(s, old->request_id, ErrorCode::Superseded, type, "a newer render on this connection replaced it");
  }
  // A trace in flight is stopped by a newer pose: its answer (superseded) comes from the job.
  if (s.render_in_flight && s.render_is_trace && s.render_token) s.render_token->request_stop();
}

void Server::handle(Session& s, uint64_t id, const protocol::GetUvs& m) {
  std::shared_ptr<CancelToken> token = start_job(s);
  const ClientId client = s.id;
  gl_thread_->post([this, client, id, m, token] {
    auto outcome = std::make_shared<JobOutcome>(gl_->get_uvs(m, id, *token));
    mailbox_->post([this, client, id, outcome, token] {
      if (Session* live = find(client)) queue_reply(*live, id, type_of(MessageType::GetUvs), std::move(*outcome));
      finish_job(client, token);
    });
  }, token);
}

void Server::handle(Session& s, uint64_t id, const protocol::GetStats&) {
  protocol::StatsReply r = stats_;
  r.uptime_ns = elapsed_ns(started_);
  r.clients_connected = sessions_.size();
  r.meshes_live = meshes_.live();
  // get_uvs and atlas-mode renders alike: a render whose eye, mirror and options are unchanged (a
  // turned view, a re-render) reuses the renderer's UV buffer.
  const GlWorker::Counters c = gl_->counters();
  r.frames_rendered = c.frames_rendered;
  r.uv_buffers_generated = c.uv_buffers_generated;
  r.uv_cache_hits = c.uv_cache_hits;
  send(s, r, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::GetResources&) {
  const MemoryBudget::Snapshot b = budget_.snapshot();
  protocol::ResourcesReply r;
  r.memory_budget = b.total;
  r.memory_used = b.used;
  r.memory_peak = b.peak;
  r.meshes_bytes = b.of(MemoryUse::Meshes);
  r.scene_bytes = b.of(MemoryUse::Scene);
  r.input_bytes = b.of(MemoryUse::Input);
  r.output_bytes = b.of(MemoryUse::Output);
  r.memfd_bytes = b.of(MemoryUse::Memfd);
  r.work_bytes = b.of(MemoryUse::Work);
  r.over_budget_refusals = b.refusals;
  r.jobs_cancelled = jobs_cancelled_;
  r.clients_connected = clamp32(sessions_.size());
  r.max_clients = clamp32(config_.max_clients);
  r.peer_connections = clamp32(connections_of(s.peer));
  r.max_connections_per_peer = clamp32(config_.max_connections_per_peer);
  r.connection_meshes = clamp32(meshes_.owned_by(s.id));
  r.max_meshes_per_peer = clamp32(config_.max_meshes_per_peer);
  r.memfd_frames_in_flight = clamp32(s.memfd_frames.size());
  r.max_memfd_frames = clamp32(config_.max_memfd_frames);
  r.hello_timeout_ms = clamp32(static_cast<uint64_t>(config_.hello_timeout.count()));
  r.idle_timeout_ms = clamp32(static_cast<uint64_t>(config_.idle_timeout.count()));
  send(s, r, id);
}

void Server::handle(Session& s, uint64_t id, const protocol::Ping& m) { send(s, protocol::Pong{m.payload}, id); }

}  // namespace envmap::server
