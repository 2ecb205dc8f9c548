// Handing work to the worker threads and taking their results back: uploads (decode thread, then
// the GL thread for an environment), renders (GL or trace thread, one at a time each, clients
// round-robin) and the memfd frames they leave in flight. The posted closures run on the workers;
// the callbacks they post back run here, on the event loop, and find their connection by id (it may
// have gone meanwhile: then the result is dropped and its memory released).
#include <sys/ioctl.h>
#include <linux/sockios.h>

#include <string>

#include "geometry/mesh.h"
#include "protocol/codec.h"
#include "server/log.h"
#include "server/server.h"
#include "server/trace_job.h"
#include "server_send.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using protocol::MessageType;

namespace {
constexpr uint16_t type_of(MessageType t) { return static_cast<uint16_t>(t); }

// upload_mesh as a Mesh, or why not. The arrays are converted one by one and the request's given
// back as they go, so the peak stays near two copies of the mesh (what admit_body reserved).
std::optional<protocol::MessageError> mesh_of(protocol::UploadMesh& m, Mesh& mesh) {
  mesh.positions.reserve(m.positions.size());
  for (const protocol::Vec3f& p : m.positions) mesh.positions.push_back(to_glm(p));
  m.positions = {};
  mesh.normals.reserve(m.normals.size());
  for (const protocol::Vec3f& n : m.normals) mesh.normals.push_back(to_glm(n));
  m.normals = {};
  mesh.indices = std::move(m.indices);
  if (Status v = validate_mesh(mesh); !v) return protocol::MessageError{ErrorCode::InvalidField, "upload_mesh: " + v.error().message};
  return std::nullopt;
}
}  // namespace

std::shared_ptr<CancelToken> Server::start_job(Session& s) {
  auto token = std::make_shared<CancelToken>();
  s.jobs.push_back(token);
  s.awaiting_job = true;
  ++jobs_in_flight_;
  return token;
}

void Server::finish_job(ClientId client, const std::shared_ptr<CancelToken>& token) {
  --jobs_in_flight_;
  if (token->stop_requested()) ++jobs_cancelled_;
  Session* s = find(client);
  if (!s) return;
  std::erase(s->jobs, token);
  s->awaiting_job = false;
  // The requests that waited behind the job go on now.
  handle_buffered(*s);
}

void Server::post_upload(Session& s, protocol::Frame frame, Reservation input) {
  std::shared_ptr<CancelToken> token = start_job(s);
  const ClientId client = s.id;
  const uint64_t id = frame.header.request_id;
  struct Upload {
    protocol::Frame frame;
    Reservation input;
  };
  auto upload = std::make_shared<Upload>(Upload{std::move(frame), std::move(input)});
  const protocol::Limits limits = config_.limits;
  decode_thread_->post([this, upload, token, client, id, limits] {
    protocol::DecodeResult<protocol::Request> request = protocol::decode_request(upload->frame, limits);
    upload->frame.body = {};  // the decoded message holds what is needed
    const uint16_t type = upload->frame.header.type;
    if (!request) {
      mailbox_->post([this, client, id, type, token, error = request.error()] {
        if (Session* live = find(client)) send_error(*live, id, type, protocol::MessageError{error.code, error.detail});
        finish_job(client, token);
      });
      return;
    }
    if (auto* m = std::get_if<protocol::UploadMesh>(&request.value())) {
      auto mesh = std::make_shared<Mesh>();
      std::optional<protocol::MessageError> err = mesh_of(*m, *mesh);
      auto held = std::make_shared<Reservation>(std::move(upload->input));
      mailbox_->post([this, client, id, token, mesh, err, held] {
        on_mesh_decoded(client, id, mesh, err, std::move(*held));
        finish_job(client, token);
      });
      return;
    }
    auto& env = std::get<protocol::UploadEnvironment>(request.value());
    // The decoded images and the faces the scene will keep, from the descriptors (whose PNG sizes
    // the decoder checked against each IHDR) before a pixel is inflated.
    const uint64_t face = env.images.empty() ? 0 : env.images[0].width;
    const uint64_t wanted = decoded_environment_bytes(env) + scene_bytes(0, face);
    Reservation work = budget_.try_reserve(MemoryUse::Work, wanted);
    gl::CubeFaces faces;
    std::optional<protocol::MessageError> err;
    if (work.empty()) err = protocol::MessageError{ErrorCode::OverBudget, budget_.refusal("this environment", wanted)};
    else if (token->stop_requested()) err = protocol::MessageError{ErrorCode::ShuttingDown, "upload_environment: cancelled"};
    else err = decode_environment(env, faces);
    upload->input.release();
    if (err) {
      mailbox_->post([this, client, id, token, err] {
        if (Session* live = find(client)) send_error(*live, id, type_of(MessageType::UploadEnvironment), *err);
        finish_job(client, token);
      });
      return;
    }
    auto state = std::make_shared<std::pair<gl::CubeFaces, Reservation>>(std::move(faces), std::move(work));
    mailbox_->post([this, client, id, token, state] { post_environment(client, id, token, std::move(state->first), std::move(state->second)); });
  }, token);
}

void Server::post_environment(ClientId client, uint64_t id, std::shared_ptr<CancelToken> token, gl::CubeFaces faces, Reservation work) {
  // Decoded: the GL thread applies it, in order with the renders of everyone.
  auto state = std::make_shared<std::pair<gl::CubeFaces, Reservation>>(std::move(faces), std::move(work));
  gl_thread_->post([this, client, id, token, state] {
    std::optional<protocol::MessageError> err = gl_->set_environment(std::move(state->first));
    state->second.release();
    mailbox_->post([this, client, id, token, err] {
      if (Session* live = find(client)) {
        if (err) send_error(*live, id, type_of(MessageType::UploadEnvironment), *err);
        else send(*live, protocol::Ack{}, id);
      }
      finish_job(client, token);
    });
  }, token);
}

void Server::on_mesh_decoded(ClientId client, uint64_t id, std::shared_ptr<Mesh> mesh, std::optional<protocol::MessageError> error,
                             Reservation input) {
  Session* s = find(client);
  if (!s) return;
  const uint16_t type = type_of(MessageType::UploadMesh);
  if (error) return send_error(*s, id, type, *error);
  const uint64_t bytes = mesh_bytes(*mesh);
  // The upload's reservation covered the mesh; from here the table's reservation pays for it.
  Reservation held = budget_.reserve_anyway(MemoryUse::Meshes, bytes);
  input.release();
  std::optional<protocol::MeshId> mid = meshes_.add(std::move(mesh), s->id, s->peer, std::move(held));
  if (!mid) return send_error(*s, id, ErrorCode::OverBudget, type, "the mesh slots or this peer's share filled up meanwhile; release a mesh");
  stats_.meshes_live = meshes_.live();
  send(*s, protocol::MeshUploaded{*mid}, id);
}

void Server::release_read_memfd_frames(Session& s) {
  // Version 1 has no release_frame: a frame counts as released once the client has read it, i.e.
  // once nothing the daemon sent is unread (SIOCOUTQ is the socket's unread send queue).
  if (s.version >= 2 || s.memfd_frames.empty() || !s.output.empty()) return;
  int unread = 0;
  if (::ioctl(s.socket.get(), SIOCOUTQ, &unread) == 0 && unread == 0) s.memfd_frames.clear();
}

bool Server::memfd_room(Session& s, const protocol::Render& m) {
  if (m.delivery != protocol::Delivery::Memfd) return true;
  release_read_memfd_frames(s);
  const uint64_t size = m.format == protocol::ImageFormat::RawRgba8 ? uint64_t{m.width} * m.height * 4 : png_bound(m.width, m.height);
  return s.memfd_frames.size() < config_.max_memfd_frames && s.memfd_bytes() + size <= config_.max_memfd_bytes;
}

bool Server::render_ready(ClientId client, bool trace) {
  Session* s = find(client);
  if (!s) return true;  // popped and dropped
  if (s->render_in_flight) return false;
  // A client still holding unsent frames, or its share of memfd frames, waits (its render stays
  // pending and supersedable).
  if (s->output.bytes_queued() > config_.render_ready_bytes) return false;
  const RenderJob* job = (trace ? trace_renders_ : gl_renders_).peek(client);
  return job == nullptr || memfd_room(*s, job->request);
}

void Server::pump_renders() {
  if (!gl_render_in_flight_)
    if (auto next = gl_renders_.pop_next([this](ClientId c) { return render_ready(c, false); })) dispatch_render(next->first, std::move(next->second), false);
  if (!trace_in_flight_)
    if (auto next = trace_renders_.pop_next([this](ClientId c) { return render_ready(c, true); })) dispatch_render(next->first, std::move(next->second), true);
}

void Server::dispatch_render(ClientId client, RenderJob job, bool trace) {
  Session* s = find(client);
  if (!s) return;
  const protocol::Render& m = job.request;
  const uint16_t type = type_of(MessageType::Render);
  // A memfd frame's memory is the connection's until the client releases it (SPEC.md §6).
  Reservation memfd;
  if (m.delivery == protocol::Delivery::Memfd) {
    const uint64_t size = m.format == protocol::ImageFormat::RawRgba8 ? uint64_t{m.width} * m.height * 4 : png_bound(m.width, m.height);
    memfd = budget_.try_reserve(MemoryUse::Memfd, size);
    if (memfd.empty()) return send_error(*s, job.request_id, ErrorCode::OverBudget, type, budget_.refusal("this memfd frame", size));
  }
  auto token = std::make_shared<CancelToken>();
  s->render_in_flight = true;
  s->render_token = token;
  s->render_is_trace = trace;
  ++jobs_in_flight_;
  auto task = std::make_shared<RenderTask>(RenderTask{job.request_id, m, job.received, config_.limits});
  auto memory = std::make_shared<Reservation>(std::move(memfd));
  const bool atlas = m.mode == protocol::RenderMode::Atlas || m.mode == protocol::RenderMode::AtlasProj;
  if (!trace) {
    gl_render_in_flight_ = true;
    set_rendering_output(true);
    gl_thread_->post([this, client, task, token, memory, atlas] {
      auto outcome = std::make_shared<JobOutcome>(gl_->render(*task, *token, std::move(*memory)));
      if (camera_) gl_->note_used_faces(*camera_, !atlas);
      mailbox_->post([this, client, task, outcome, atlas] { on_render_done(client, task->request_id, false, atlas, std::move(*outcome)); });
    }, token);
    return;
  }
  trace_in_flight_ = true;
  std::shared_ptr<const Scene> scene = gl_->scene_snapshot();
  trace_thread_->post([this, client, task, token, memory, scene] {
    auto outcome = std::make_shared<JobOutcome>(
        trace_render(*scene, *task, *token, std::move(*memory), budget_, [this] { return gl_->next_frame_sequence(); }));
    mailbox_->post([this, client, task, outcome] { on_render_done(client, task->request_id, true, false, std::move(*outcome)); });
  }, token);
}

void Server::on_render_done(ClientId client, uint64_t id, bool trace, bool atlas_mode, JobOutcome outcome) {
  --jobs_in_flight_;
  if (trace) {
    trace_in_flight_ = false;
    // A traced view may sample any face: the camera keeps them all fresh.
    if (camera_) gl_thread_->post([this] { gl_->note_used_faces(*camera_, true); });
  } else {
    gl_render_in_flight_ = false;
    set_rendering_output(false);
  }
  (void)atlas_mode;
  if (outcome.cancelled) ++jobs_cancelled_;
  Session* s = find(client);
  if (!s) return;
  s->render_in_flight = false;
  s->render_token.reset();
  if (outcome.cancelled && stopping_) outcome.error = protocol::MessageError{ErrorCode::ShuttingDown, "the daemon is shutting down"};
  else if (outcome.cancelled) outcome.error = protocol::MessageError{ErrorCode::Superseded, "a newer render on this connection replaced it"};
  if (outcome.cancelled) ++stats_.frames_superseded;
  queue_reply(*s, id, type_of(MessageType::Render), std::move(outcome));
  pump_renders();
}

}  // namespace envmap::server
