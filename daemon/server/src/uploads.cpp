// The upload requests (request_handler.h), as jobs: the body is parsed and validated on the decode
// thread (a mesh, or an environment's PNG faces), an environment is then applied on the GL thread.
// The posted closures run on the workers; the callbacks they post back run on the event loop and
// find their connection by id (it may have gone meanwhile: then the result is dropped and its
// memory released).
#include <string>

#include "common/log.h"
#include "geometry/mesh.h"
#include "protocol/codec.h"
#include "server/request_handler.h"
#include "server/state_recording.h"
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
  if (Status v = validate_mesh(mesh); !v)
    return protocol::MessageError{ErrorCode::InvalidField, "upload_mesh: " + v.error().message};
  return std::nullopt;
}
}  // namespace

void RequestHandler::post_upload(Session& s, protocol::Frame frame, Reservation input) {
  std::shared_ptr<CancelToken> token = work_.start_job(s);
  const ClientId client = s.id;
  const uint64_t id = frame.header.request_id;
  struct Upload {
    protocol::Frame frame;
    Reservation input;
  };
  auto upload = std::make_shared<Upload>(Upload{std::move(frame), std::move(input)});
  const protocol::Limits limits = config_.limits;
  const uint32_t version = s.version;  // upload_environment's layout depends on it
  work_.decode_thread().post(
      [this, upload, token, client, id, limits, version] {
        protocol::DecodeResult<protocol::Request> request = protocol::decode_request(upload->frame, limits, version);
        // The decoded message holds what is needed, except that the saved state keeps an environment
        // as it was uploaded (state_recording.h).
        std::optional<WireRequest> kept;
        if (state_ && request && std::holds_alternative<protocol::UploadEnvironment>(request.value()))
          kept = kept_upload(std::move(upload->frame.body), version, budget_);
        upload->frame.body = {};
        const uint16_t type = upload->frame.header.type;
        if (!request) {
          answer_from_mailbox(client, id, type, token, request.error());
          return;
        }
        if (auto* m = std::get_if<protocol::UploadMesh>(&request.value())) {
          auto mesh = std::make_shared<Mesh>();
          std::optional<protocol::MessageError> err = mesh_of(*m, *mesh);
          auto held = std::make_shared<Reservation>(std::move(upload->input));
          work_.mailbox().post([this, client, id, token, mesh, err, held] {
            on_mesh_decoded(client, id, mesh, err, std::move(*held));
            work_.finish_job(client, token);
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
        if (work.empty())
          err = protocol::MessageError{ErrorCode::OverBudget, budget_.refusal("this environment", wanted)};
        else if (token->stop_requested())
          err = protocol::MessageError{ErrorCode::ShuttingDown, "upload_environment: cancelled"};
        else
          err = decode_environment(env, faces, config_.scene.environment_exposure_stops);
        upload->input.release();
        if (err) {
          answer_from_mailbox(client, id, type_of(MessageType::UploadEnvironment), token, err);
          return;
        }
        auto state = std::make_shared<std::pair<gl::CubeFaces, Reservation>>(std::move(faces), std::move(work));
        work_.mailbox().post([this, client, id, token, state, kept = std::move(kept)] {
          post_environment(client, id, token, std::move(state->first), std::move(state->second), kept);
        });
      },
      token);
}

void RequestHandler::post_environment(ClientId client, uint64_t id, std::shared_ptr<CancelToken> token,
                                      gl::CubeFaces faces, Reservation work, std::optional<WireRequest> upload) {
  // Decoded: the GL thread applies it, in order with the renders of everyone.
  auto state = std::make_shared<std::pair<gl::CubeFaces, Reservation>>(std::move(faces), std::move(work));
  work_.gl_thread().post(
      [this, client, id, token, state, upload = std::move(upload)] {
        std::optional<protocol::MessageError> err = work_.gl().set_environment(std::move(state->first));
        state->second.release();
        if (!err && upload) record_environment(state_, *upload);
        answer_from_mailbox(client, id, type_of(MessageType::UploadEnvironment), token, std::move(err));
      },
      token);
}

void RequestHandler::on_mesh_decoded(ClientId client, uint64_t id, std::shared_ptr<Mesh> mesh,
                                     std::optional<protocol::MessageError> error, Reservation input) {
  Session* s = transport_.find(client);
  if (!s) return;
  const uint16_t type = type_of(MessageType::UploadMesh);
  if (error) return transport_.send_error(*s, id, type, *error);
  const uint64_t bytes = mesh_bytes(*mesh);
  // The upload's reservation covered the mesh; from here the table's reservation pays for it.
  Reservation held = budget_.reserve_anyway(MemoryUse::Meshes, bytes);
  input.release();
  std::optional<protocol::MeshId> mid = meshes_.add(std::move(mesh), s->id, s->peer, std::move(held));
  if (!mid)
    return transport_.send_error(*s, id, ErrorCode::OverBudget, type,
                                 "the mesh slots or this peer's share filled up meanwhile; release a mesh");
  stats_.meshes_live = meshes_.live();
  transport_.send(*s, protocol::MeshUploaded{*mid}, id);
}

}  // namespace envmap::server
