// The request handlers on the event loop (request_handler.h): decode, check the connection's state
// and the request's cost, then answer at once (the cheap requests) or hand the work to a worker
// thread (WorkQueue; uploads in uploads.cpp).
#include "server/request_handler.h"

#include <unistd.h>

#include <algorithm>
#include <string>

#include "common/log.h"
#include "gl/atlas_image.h"
#include "gl/context.h"
#include "server/atlas_job.h"
#include "server/kiosk_controller.h"
#include "server/render_quality.h"
#include "server/state_recording.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using protocol::MessageType;

namespace {

uint64_t elapsed_ns(std::chrono::steady_clock::time_point since) {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - since).count());
}

std::optional<protocol::Backend> wire_backend(std::string_view name) {
  if (name == "egl-device") return protocol::Backend::EglDevice;
  if (name == "egl-gbm") return protocol::Backend::EglGbm;
  if (name == "egl-surfaceless") return protocol::Backend::EglSurfaceless;
  if (name == "osmesa") return protocol::Backend::OsMesa;
  return std::nullopt;
}

// `text` cut to at most `max` bytes at a UTF-8 character boundary, "..." marking the cut (a fallback
// reason naming many EGL devices may pass a lowered max_string_bytes).
std::string fit_string(std::string text, size_t max) {
  if (text.size() <= max) return text;
  size_t cut = max >= 3 ? max - 3 : 0;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  text.resize(cut);
  return max >= 3 ? text + "..." : text;
}

constexpr uint16_t type_of(MessageType t) { return static_cast<uint16_t>(t); }

// The types version 2 added: a version 1 connection does not have them (SPEC.md §8).
bool version2_only(uint16_t type) { return protocol::message_first_version(static_cast<MessageType>(type)) >= 2; }

uint32_t clamp32(uint64_t v) { return static_cast<uint32_t>(std::min<uint64_t>(v, UINT32_MAX)); }

// Peak memory of an upload while it is received and decoded, per byte of body: the body itself, and
// for a mesh the decoded arrays and the Mesh they become (both about the size of the body).
uint64_t upload_input_bytes(protocol::MessageType type, uint64_t body) {
  return type == protocol::MessageType::UploadMesh ? 3 * body : body;
}

MeshTable::Limits mesh_limits(const ServerConfig& c) {
  return MeshTable::Limits{
      .max_meshes = c.max_meshes,
      .max_meshes_per_peer = c.max_meshes_per_peer,
      .max_bytes_per_peer = c.max_mesh_bytes_per_peer ? c.max_mesh_bytes_per_peer : c.memory_budget / 4};
}

}  // namespace

RequestHandler::RequestHandler(const ServerConfig& config, MemoryBudget& budget, Transport& transport, WorkQueue& work,
                               const KioskController& kiosk, protocol::StatsReply& stats)
    : config_(config),
      budget_(budget),
      transport_(transport),
      work_(work),
      kiosk_(kiosk),
      stats_(stats),
      meshes_(mesh_limits(config)) {}

std::optional<protocol::MessageError> RequestHandler::admit_upload(Session& s, const protocol::FrameHeader& h) {
  const auto type = h.message_type();
  // Reserved whatever the connection's state: on_frame may still refuse it (no hello yet,
  // shutting down) and the reservation then goes with the frame.
  if (type == protocol::MessageType::UploadMesh) {
    // The mesh will be about as large as its body: the per-peer share is checked before it arrives.
    switch (meshes_.admits(s.peer, h.body_length)) {
      case MeshTable::Refusal::None: break;
      case MeshTable::Refusal::NoSlot:
        return protocol::MessageError{ErrorCode::Busy, "every mesh slot is taken (max_meshes); release one"};
      case MeshTable::Refusal::PeerCount:
        return protocol::MessageError{ErrorCode::OverBudget, describe(s.peer) + " holds " +
                                                                 std::to_string(meshes_.live_of(s.peer)) +
                                                                 " meshes already (max_meshes_per_peer); release one"};
      case MeshTable::Refusal::PeerBytes:
        return protocol::MessageError{ErrorCode::OverBudget,
                                      describe(s.peer) + " holds " + format_bytes(meshes_.bytes_of(s.peer)) +
                                          " of meshes; this one would pass max_mesh_bytes_per_peer = " +
                                          format_bytes(meshes_.limits().max_bytes_per_peer)};
    }
  }
  const uint64_t wanted = upload_input_bytes(type, h.body_length);
  Reservation r = budget_.try_reserve(MemoryUse::Input, wanted);
  if (r.empty())
    return protocol::MessageError{ErrorCode::OverBudget, budget_.refusal("this upload", wanted) + "; body discarded"};
  s.inputs.push_back(std::move(r));
  return std::nullopt;
}

std::vector<KeptMeshRecord> RequestHandler::restore_kept_meshes(const std::vector<KeptMeshRecord>& saved) {
  std::vector<KeptMeshRecord> restored;
  for (const KeptMeshRecord& k : saved) {
    if (Status v = validate_mesh(*k.mesh); !v) {
      log_warning("state: kept mesh " + std::to_string(k.id.index) + " not restored: " + v.error().message);
      continue;
    }
    const PeerKey peer{.tcp = k.tcp, .uid = static_cast<uid_t>(k.uid)};
    if (!meshes_.restore(k.id, k.mesh, peer, budget_.reserve_anyway(MemoryUse::Meshes, mesh_bytes(*k.mesh)))) {
      log_warning("state: kept mesh " + std::to_string(k.id.index) + " not restored: its slot or " + describe(peer) +
                  "'s share is taken (max_meshes, max_meshes_per_peer, max_mesh_bytes_per_peer)");
      continue;
    }
    restored.push_back(k);
  }
  stats_.meshes_live = meshes_.live();
  return restored;
}

void RequestHandler::on_session_closed(Session& s) {
  work_.forget(s);
  if (size_t n = meshes_.release_owned_by(s.id))
    log_debug(s.name + ": released its " + std::to_string(n) + " mesh(es)");
}

void RequestHandler::on_frame(Session& s, protocol::Frame& frame) {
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
    return transport_.send_error(s, id, ErrorCode::UnknownMessageType, type,
                                 "message type " + std::to_string(type) + " needs protocol version 2");
  const bool is_hello = type == type_of(MessageType::Hello);
  if (stopping_ && !is_hello)
    return transport_.send_error(s, id, ErrorCode::ShuttingDown, type, "the daemon is shutting down");
  if (!s.hello_done && !is_hello)
    return transport_.send_error(s, id, ErrorCode::HelloRequired, type, "the first request must be hello");
  if (upload) {
    // Parsing a large body is work: the decode thread does it, with the body's reservation.
    return post_upload(s, std::move(frame), std::move(input));
  }
  protocol::DecodeResult<protocol::Request> request = protocol::decode_request(frame, config_.limits, s.version);
  if (!request) return transport_.send_error(s, id, request.error().code, type, request.error().detail);
  std::visit([&](auto& m) { handle(s, id, m); }, request.value());
}

protocol::HelloReply RequestHandler::hello_reply(const Session& s, uint32_t version) const {
  protocol::HelloReply r;
  r.version = version;
  for (uint32_t m = 0; m < protocol::kRenderModeCount; ++m) {
    const auto mode = static_cast<protocol::RenderMode>(m);
    if (work_.gl().has_gl() || mode == protocol::RenderMode::Raytrace) r.capabilities.modes.push_back(mode);
  }
  r.capabilities.formats = {protocol::ImageFormat::RawRgba8, protocol::ImageFormat::Png};
  r.capabilities.deliveries = {protocol::Delivery::Inline};
  if (s.can_pass_fds) r.capabilities.deliveries.push_back(protocol::Delivery::Memfd);
  for (std::string_view name : gl::backend_names())
    if (name != "osmesa" || gl::osmesa_built())
      if (auto b = wire_backend(name)) r.capabilities.backends.push_back(*b);
  r.capabilities.active_backend = wire_backend(work_.gl().backend_name()).value_or(protocol::Backend::EglSurfaceless);
  if (version >= 2) {  // what was asked for, and a fallback's reason (gl/context.h; SPEC.md §5.12)
    const gl::BackendSelection& selection = work_.gl().backend_selection();
    if (selection.requested == "auto")
      r.capabilities.requested_backend = protocol::BackendRequest::Auto;
    else if (selection.requested == "none")
      r.capabilities.requested_backend = protocol::BackendRequest::None;
    else if (auto b = wire_backend(selection.requested))
      r.capabilities.requested_backend = static_cast<protocol::BackendRequest>(*b);
    r.capabilities.backend_fallback_reason = fit_string(selection.fallback_reason(), config_.limits.max_string_bytes);
  }
  r.limits = config_.limits;
  r.server_description = "envmapd " ENVMAPD_VERSION ", " + work_.gl().describe();
  return r;
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::Hello& m) {
  const uint16_t type = type_of(MessageType::Hello);
  if (s.hello_done)
    return transport_.send_error(s, id, ErrorCode::HelloRepeated, type, "hello was already done on this connection");
  const std::optional<uint32_t> version = protocol::negotiate_version({m.min_version, m.max_version});
  if (!version) {
    transport_.send_error(s, id, ErrorCode::UnsupportedVersion, type,
                          "no common protocol version: client speaks " + std::to_string(m.min_version) + ".." +
                              std::to_string(m.max_version) + ", daemon " +
                              std::to_string(protocol::kMinProtocolVersion) + ".." +
                              std::to_string(protocol::kMaxProtocolVersion));
    s.closing = true;
    return;
  }
  s.hello_done = true;
  s.version = *version;
  if (!m.client_name.empty()) s.name = "client " + std::to_string(s.id) + " (" + m.client_name + ")";
  log_debug(s.name + ": hello, version " + std::to_string(*version));
  transport_.send(s, hello_reply(s, *version), id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::SelectScene& m) {
  const uint16_t type = type_of(MessageType::SelectScene);
  std::shared_ptr<const Mesh> uploaded;
  if (const auto* mesh_id = std::get_if<protocol::MeshId>(&m.object)) {
    if (auto code = meshes_.check(*mesh_id))
      return transport_.send_error(s, id, *code, type, "select_scene.object: mesh id names no live mesh");
    uploaded = meshes_.get(*mesh_id);
  } else if (builtin_triangles(m.object) > config_.limits.max_scene_triangles) {
    return transport_.send_error(
        s, id, ErrorCode::LimitExceeded, type,
        "select_scene.object: more than max_scene_triangles = " + std::to_string(config_.limits.max_scene_triangles));
  }
  std::shared_ptr<CancelToken> token = work_.start_job(s);
  const ClientId client = s.id;
  work_.gl_thread().post(
      [this, client, id, m, uploaded, token] {
        std::optional<protocol::MessageError> err = work_.gl().select(m, uploaded);
        // Here, in the GL thread's order of scene changes; the mesh recorded is the scene's own copy,
        // which the scene's reservation pays for, not the upload (that goes with its connection).
        if (!err) record_scene(state_, m, work_.gl().mirror_snapshot()->mesh);
        answer_from_mailbox(client, id, type, token, std::move(err));
      },
      token);
}

void RequestHandler::answer_from_mailbox(ClientId client, uint64_t id, uint16_t type,
                                         std::shared_ptr<CancelToken> token,
                                         std::optional<protocol::MessageError> error) {
  work_.mailbox().post([this, client, id, type, token = std::move(token), error = std::move(error)] {
    if (Session* live = transport_.find(client)) {
      if (error)
        transport_.send_error(*live, id, type, *error);
      else
        transport_.send(*live, protocol::Ack{}, id);
    }
    work_.finish_job(client, token);
  });
}

void RequestHandler::handle(Session&, uint64_t, protocol::UploadMesh&) {}  // decoded on the decode thread (uploads.cpp)
void RequestHandler::handle(Session&, uint64_t, const protocol::UploadEnvironment&) {}  // likewise

void RequestHandler::handle(Session& s, uint64_t id, const protocol::ReleaseMesh& m) {
  const uint16_t type = type_of(MessageType::ReleaseMesh);
  if (auto code = meshes_.check(m.mesh))
    return transport_.send_error(s, id, *code, type, "release_mesh: no live mesh with that id");
  if (!meshes_.owned_by(m.mesh, s.id))
    return transport_.send_error(s, id, ErrorCode::NotOwner, type,
                                 "release_mesh: the mesh belongs to another connection");
  if (meshes_.is_persistent(m.mesh)) record_released_mesh(state_, m.mesh);
  meshes_.release(m.mesh);
  stats_.meshes_live = meshes_.live();
  transport_.send(s, protocol::Ack{}, id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::KeepMesh& m) {
  const uint16_t type = type_of(MessageType::KeepMesh);
  if (auto code = meshes_.check(m.mesh))
    return transport_.send_error(s, id, *code, type, "keep_mesh: no live mesh with that id");
  if (!meshes_.owned_by(m.mesh, s.id))
    return transport_.send_error(s, id, ErrorCode::NotOwner, type, "keep_mesh: the mesh belongs to another connection");
  const auto& uids = config_.persistent_mesh_uids;
  if (s.peer.tcp || std::find(uids.begin(), uids.end(), s.peer.uid) == uids.end())
    return transport_.send_error(s, id, ErrorCode::NotOwner, type,
                                 "keep_mesh: " + describe(s.peer) + " may not keep meshes (persistent_mesh_uids)");
  meshes_.make_persistent(m.mesh);
  record_kept_mesh(state_,
                   KeptMeshRecord{.id = m.mesh, .uid = s.peer.uid, .tcp = s.peer.tcp, .mesh = meshes_.get(m.mesh)});
  transport_.send(s, protocol::Ack{}, id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::ReleaseFrame& m) {
  auto& frames = s.memfd_frames;
  auto it = std::find_if(frames.begin(), frames.end(),
                         [&](const Session::MemfdFrame& f) { return f.sequence == m.sequence; });
  if (it == frames.end())
    return transport_.send_error(
        s, id, ErrorCode::InvalidField, type_of(MessageType::ReleaseFrame),
        "release_frame: no memfd frame " + std::to_string(m.sequence) + " in flight on this connection");
  frames.erase(it);  // its reservation goes with it
  transport_.send(s, protocol::Ack{}, id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::Render& m) {
  const uint16_t type = type_of(MessageType::Render);
  const gl::RenderMode mode = to_gl(m.mode);
  if (!work_.gl().has_gl() && mode != gl::RenderMode::Raytrace)
    return transport_.send_error(s, id, ErrorCode::UnsupportedMode, type,
                                 "this daemon runs without GL: only raytrace renders");
  if (std::optional<std::string> refused = quality_refusal(m, mode, config_.render, work_.gl().scene_has_room()))
    return transport_.send_error(s, id, ErrorCode::UnsupportedMode, type, *refused);
  if (m.delivery == protocol::Delivery::Memfd && !s.can_pass_fds)
    return transport_.send_error(s, id, ErrorCode::UnsupportedDelivery, type, "memfd delivery needs a Unix socket");
  // SPEC §5.6: a raw inline frame (24 header + 80 fixed body, 88 on version 2, + the pixels padded to
  // 8) must fit max_frame_bytes, and a raw memfd image too. 64-bit: the decoder bounded width and
  // height. A PNG's size is known only once encoded: the job checks it then.
  const uint64_t raw = uint64_t{m.width} * m.height * 4;
  const uint64_t frame_bytes =
      m.delivery == protocol::Delivery::Inline ? raw_inline_frame_bytes(m.width, m.height, s.version) : raw;
  if (m.format == protocol::ImageFormat::RawRgba8 && frame_bytes > config_.limits.max_frame_bytes)
    return transport_.send_error(s, id, ErrorCode::LimitExceeded, type,
                                 "a " + std::to_string(m.width) + "x" + std::to_string(m.height) + " raw frame is " +
                                     std::to_string(frame_bytes) + " bytes, more than max_frame_bytes = " +
                                     std::to_string(config_.limits.max_frame_bytes) + "; ask for png or memfd");
  // A frame whose memfd alone is larger than a connection may have in flight can never be sent.
  if (const uint64_t memfd = m.delivery == protocol::Delivery::Memfd ? memfd_frame_bytes(m) : 0;
      memfd > config_.max_memfd_bytes)
    return transport_.send_error(s, id, ErrorCode::LimitExceeded, type,
                                 "a " + format_bytes(memfd) +
                                     " memfd frame is more than a connection may have in flight (max_memfd_bytes = " +
                                     format_bytes(config_.max_memfd_bytes) + ")");
  if (std::optional<std::string> refused = trace_rays_refusal(m))
    return transport_.send_error(s, id, ErrorCode::LimitExceeded, type, *refused);
  if (Status v = validate_pose(pose_of(m)); !v)
    return transport_.send_error(s, id, ErrorCode::InvalidField, type, "render: " + v.error().message);
  work_.submit_render(s, id, kiosk_.with_kiosk_pose(m));
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::GetUvs& m) {
  if (std::optional<std::string> refused = uv_quality_refusal(m, work_.gl().scene_has_room()))
    return transport_.send_error(s, id, ErrorCode::UnsupportedMode, type_of(MessageType::GetUvs), *refused);
  std::shared_ptr<CancelToken> token = work_.start_job(s);
  const ClientId client = s.id;
  const uint32_t version = s.version;
  work_.uv_thread().post(
      [this, client, id, m, version, token] {
        auto outcome = std::make_shared<JobOutcome>(
            work_.uv().get_uvs(m, id, version, work_.gl().environment_generation(), *token));
        work_.mailbox().post([this, client, id, outcome, token] {
          // Cancelled here means SIGTERM (a disconnect leaves nobody to answer): say so, not superseded.
          if (outcome->cancelled && stopping_)
            outcome->error = protocol::MessageError{ErrorCode::ShuttingDown, "get_uvs: the daemon is shutting down"};
          if (Session* live = transport_.find(client))
            transport_.queue_reply(*live, id, type_of(MessageType::GetUvs), std::move(*outcome));
          work_.finish_job(client, token);
        });
      },
      token);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::GetAtlas& m) {
  const uint16_t type = type_of(MessageType::GetAtlas);
  if (m.delivery == protocol::Delivery::Memfd && !s.can_pass_fds)
    return transport_.send_error(s, id, ErrorCode::UnsupportedDelivery, type, "memfd delivery needs a Unix socket");
  // What the atlas will be, from the last scene change (the job measures it again: an upload may come
  // between): checked against the limits before anything is reserved.
  const AtlasLayout layout = work_.gl().atlas_layout();
  if (std::optional<std::string> refused = atlas_level_refusal(layout, m.level))
    return transport_.send_error(s, id, ErrorCode::LimitExceeded, type, *refused);
  const AtlasLayout level_layout = gl::atlas_level_layout(layout, static_cast<int>(m.level));
  const uint64_t w = static_cast<uint64_t>(level_layout.width()), h = static_cast<uint64_t>(level_layout.height());
  const uint64_t raw = w * h * 4;
  const bool png = m.format == protocol::ImageFormat::Png;
  if (!png && m.delivery == protocol::Delivery::Inline &&
      24 + protocol::kAtlasFixedBodySize + pad8(raw) > config_.limits.max_frame_bytes)
    return transport_.send_error(s, id, ErrorCode::LimitExceeded, type,
                                 "a raw " + std::to_string(w) + "x" + std::to_string(h) +
                                     " atlas does not fit max_frame_bytes = " +
                                     std::to_string(config_.limits.max_frame_bytes) + "; ask for png or memfd");
  Reservation memfd;
  if (m.delivery == protocol::Delivery::Memfd) {
    const uint64_t size = png ? png_bound(static_cast<uint32_t>(w), static_cast<uint32_t>(h)) : raw;
    if (size > config_.max_memfd_bytes)
      return transport_.send_error(s, id, ErrorCode::LimitExceeded, type,
                                   "a " + format_bytes(size) +
                                       " memfd atlas is more than a connection may have in flight (max_memfd_bytes = " +
                                       format_bytes(config_.max_memfd_bytes) + ")");
    if (s.memfd_frames.size() >= config_.max_memfd_frames || s.memfd_bytes() + size > config_.max_memfd_bytes)
      return transport_.send_error(s, id, ErrorCode::Busy, type,
                                   std::to_string(s.memfd_frames.size()) +
                                       " memfd frames in flight (max_memfd_frames = " +
                                       std::to_string(config_.max_memfd_frames) + "); release_frame one and ask again");
    memfd = budget_.try_reserve(MemoryUse::Memfd, size);
    if (memfd.empty())
      return transport_.send_error(s, id, ErrorCode::OverBudget, type, budget_.refusal("this memfd atlas", size));
  }
  std::shared_ptr<CancelToken> token = work_.start_job(s);
  const ClientId client = s.id;
  auto memory = std::make_shared<Reservation>(std::move(memfd));
  work_.gl_thread().post(
      [this, client, id, m, memory, token] {
        auto outcome = std::make_shared<JobOutcome>(work_.gl().get_atlas(m, id, std::move(*memory)));
        work_.mailbox().post([this, client, id, outcome, token] {
          if (Session* live = transport_.find(client))
            transport_.queue_reply(*live, id, type_of(MessageType::GetAtlas), std::move(*outcome));
          work_.finish_job(client, token);
        });
      },
      token);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::Subscribe& m) {
  s.event_mask = m.events;
  log_debug(s.name + ": subscribed to events " + std::to_string(m.events));
  transport_.send(s, protocol::Ack{}, id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::GetStats&) {
  protocol::StatsReply r = stats_;
  r.uptime_ns = elapsed_ns(started_);
  r.clients_connected = transport_.size();
  r.meshes_live = meshes_.live();
  // get_uvs and atlas-mode renders alike, from the one UV provider: a request whose eye, mirror and
  // options are unchanged (a turned view, a re-render) is served from its cache.
  const GlWorker::Counters c = work_.gl().counters();
  r.frames_rendered = c.frames_rendered;
  r.uv_buffers_generated = work_.uv().generations() + c.uv_buffers_generated;
  r.uv_cache_hits = work_.uv().hits();
  // Version 3's list has room for counters the fixed layout never had (SPEC.md §5.10).
  if (s.version >= 3) {
    r.counter_list = true;
    r.more = {{"environment_full_uploads", c.environment_full_uploads},
              {"environment_face_uploads", c.environment_face_uploads}};
  }
  transport_.send(s, r, id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::GetResources&) {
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
  r.jobs_cancelled = work_.jobs_cancelled();
  r.clients_connected = clamp32(transport_.size());
  r.max_clients = clamp32(config_.max_clients);
  r.peer_connections = clamp32(transport_.connections_of(s.peer));
  r.max_connections_per_peer = clamp32(config_.max_connections_per_peer);
  r.connection_meshes = clamp32(meshes_.owned_by(s.id));
  r.max_meshes_per_peer = clamp32(config_.max_meshes_per_peer);
  r.memfd_frames_in_flight = clamp32(s.memfd_frames.size());
  r.max_memfd_frames = clamp32(config_.max_memfd_frames);
  r.hello_timeout_ms = clamp32(static_cast<uint64_t>(config_.hello_timeout.count()));
  r.idle_timeout_ms = clamp32(static_cast<uint64_t>(config_.idle_timeout.count()));
  transport_.send(s, r, id);
}

void RequestHandler::handle(Session& s, uint64_t id, const protocol::Ping& m) {
  transport_.send(s, protocol::Pong{m.payload}, id);
}

}  // namespace envmap::server
