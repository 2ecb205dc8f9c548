// A blocking client of envmapd (protocol/SPEC.md), built on envmap::protocol's codec.
//
//   envmapd::Expected<envmapd::Client> c = envmapd::Client::connect(envmapd::Endpoint::unix_socket(path));
//   if (!c) { std::cerr << c.error().describe() << '\n'; return 3; }
//   if (auto h = c->hello("my-tool"); !h) ...
//   envmapd::Expected<envmapd::Frame> f = c->render({.width = 640, .height = 480, .format = Png});
//   write(f->image.bytes());
//
// One request is outstanding at a time: each call sends its request, then reads until the answer
// with its request id arrives or the request timeout passes. Renders are the exception:
// send_render() sends one without waiting and take_frame() collects its frame, so that a client may
// keep its next pose in flight while it uses the last frame (see send_render). Any failure but a daemon error (the
// daemon said no; the connection stays usable) leaves the client closed: after a timeout or a broken
// reply the stream can no longer be trusted to be at a frame boundary. A Client is not thread-safe;
// use one per thread.
//
// Versions: hello offers ClientOptions::versions (1..3 by default) and the daemon picks the highest it
// shares. The version 2 calls (release_frame, resources, keep_mesh) on a session that settled on
// version 1 fail locally with ErrorKind::Usage and send nothing; a daemon that refuses one anyway
// (unknown_message_type) is an ordinary daemon error, and the connection stays usable.
//
// Events (version 2, SPEC.md §5.19): after subscribe(), the daemon pushes events between replies; the
// client keeps those that arrive while a call waits (the newest kEventBacklog) and hands them out by
// take_events(), or waits for the next one with wait_event().
//
// Memfd frames on a version 2 session count against the daemon's per-connection bound until released
// (SPEC.md §6.1): drop the Frame (which unmaps it), then call release_frame(frame.info.sequence).
//
// Resuming (ClientOptions::reconnect, off by default): a client made by connect() whose hello is done
// connects again by itself when the daemon goes away (a restart, a crash, an upgrade): when a call
// finds the connection closed or broken, or the daemon says it is shutting down, the client retries
// the endpoint with capped exponential backoff (initial_delay, doubled each try up to max_delay),
// redoes hello with the same name and versions and the last subscribe(), tells the application
// through on_event (Lost, Retrying, Resumed, GaveUp), and sends the call again once, if it is one a
// second sending cannot harm: render, send_render, get_uvs, get_atlas, stats, ping, resources,
// select_scene, upload_environment, subscribe. Other calls (upload_mesh, release_mesh, keep_mesh,
// release_frame, whose ids belong to the lost connection or whose effect a resend might double) fail
// with their error after the client resumed, so the next call runs on the new connection; renders
// sent ahead and not yet taken are lost with the connection (take_frame says so: send them again).
// A daemon with a state directory (systemd/README.md) comes back with its scene, environment and
// kept meshes, so most applications need nothing more. Past give_up_after of trying, the call fails
// with the last connect error (GaveUp), and the next call starts trying again.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envmapd/client_error.h"
#include "envmapd/endpoint.h"
#include "envmapd/frame_image.h"
#include "protocol/limits.h"
#include "protocol/messages.h"
#include "protocol/version.h"

namespace envmapd {

// What on_event is told about a lost connection, on the thread that made the call.
struct ReconnectEvent {
  enum class Kind {
    Lost,      // the connection went: `error` says how
    Retrying,  // try `attempt` failed (`error`); the next comes after `delay`
    Resumed,   // connected again, hello (and subscribe) redone, after `attempt` tries and `down_for`
    GaveUp,    // give_up_after passed: the call fails with `error`
  };
  Kind kind = Kind::Lost;
  Error error;
  unsigned attempt = 0;
  std::chrono::milliseconds delay{0};
  std::chrono::milliseconds down_for{0};
};

struct ReconnectPolicy {
  bool enabled = false;
  std::chrono::milliseconds initial_delay{50};
  std::chrono::milliseconds max_delay{2000};       // the backoff's cap
  std::chrono::milliseconds give_up_after{60000};  // 0: never give up
  std::function<void(const ReconnectEvent&)> on_event;
};

struct ClientOptions {
  std::chrono::milliseconds connect_timeout{5000};
  std::chrono::milliseconds request_timeout{30000};  // per call, from send to answer
  // Replies are decoded against these (SPEC.md §4: a client uses its own limits); lower them to
  // bound what a daemon can make this process allocate.
  envmap::protocol::Limits limits{};
  // The protocol versions hello offers; {1, 1} makes a version 1 client.
  envmap::protocol::VersionRange versions{};
  // Connecting again by itself when the daemon goes away (see the top of this file).
  ReconnectPolicy reconnect{};
};

// A rendered frame: the reply's fields, and the image however it travelled.
struct Frame {
  envmap::protocol::RenderedFrame info;  // width, height, mode, format, delivery, timings (no pixels)
  FrameImage image;                      // raw RGBA8 rows top to bottom, or a whole PNG file
};

// The daemon's atlas (get_atlas): its layout, face size, gutter and environment generation, and
// the image (raw RGBA8 or a PNG) however it travelled. A memfd atlas is released as a frame is:
// drop it, then release_frame(atlas.info.sequence).
struct Atlas {
  envmap::protocol::AtlasReply info;  // no pixels
  FrameImage image;
};

class Client {
 public:
  static Expected<Client> connect(const Endpoint& endpoint, const ClientOptions& options = {});
  // Tries each of default_socket_paths() in order; when none answers, the error names each path
  // tried and why it failed.
  static Expected<Client> connect_default(const ClientOptions& options = {});
  // Takes over a connected stream socket (socketpair in tests, an inherited fd); `fds_allowed` says
  // whether it is a Unix socket that may carry memfd frames.
  static Client adopt(int fd, bool fds_allowed, const ClientOptions& options = {});

  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;
  ~Client();

  // Version negotiation (SPEC.md §8): sends ClientOptions::versions, checks the daemon's choice lies in
  // it, and keeps the reply (capabilities, the daemon's limits) for hello_reply().
  Expected<envmap::protocol::HelloReply> hello(const std::string& client_name = "envmapd-client");
  Expected<Done> select_scene(const envmap::protocol::SelectScene& scene);
  Expected<envmap::protocol::MeshId> upload_mesh(const envmap::protocol::UploadMesh& mesh);
  Expected<Done> release_mesh(envmap::protocol::MeshId mesh);
  // Sent in the layout of the session's version: on version 2 with exposure_stops (0 when unset);
  // on version 1 HDR images or an exposure are refused here (ErrorKind::Usage), without sending.
  Expected<Done> upload_environment(const envmap::protocol::UploadEnvironment& environment);
  // Memfd delivery needs a Unix socket; the daemon refuses it on TCP (unsupported_delivery). Sent in
  // the layout of the session's version: on version 3 with the request's quality (the daemon's
  // settings when unset); on versions 1 and 2 a quality is refused here (ErrorKind::Usage).
  Expected<Frame> render(const envmap::protocol::Render& request);
  // A render sent ahead: returns its request id at once; take_frame(id) waits for its frame (or the
  // daemon's error for it), and the frames of renders sent ahead arrive in the order they were
  // sent. The daemon makes a render's UV buffer while it draws the connection's previous frame
  // (SPEC.md §10), so a client that sends its next pose before it takes the current frame gets
  // frames at the rate of the GL work rather than of the UV pass plus the GL work plus the round trip.
  // The daemon keeps one render pending per connection and one or two in flight: a render sent while
  // one is still pending supersedes it (its take_frame fails with a daemon error, superseded). At
  // most kMaxRendersAhead may be outstanding; other calls meanwhile keep the renders' answers for
  // take_frame.
  Expected<uint64_t> send_render(const envmap::protocol::Render& request);
  Expected<Frame> take_frame(uint64_t request_id);
  static constexpr size_t kMaxRendersAhead = 4;
  Expected<envmap::protocol::UvBufferReply> get_uvs(const envmap::protocol::GetUvs& request);
  Expected<envmap::protocol::StatsReply> stats();
  // Returns the payload the daemon echoed (equal to `payload` from a sound daemon).
  Expected<uint64_t> ping(uint64_t payload = 0);

  // Version 2 (SPEC.md §5.14-5.16). release_frame: the memfd frame of `sequence` is unmapped and closed
  // here, so the daemon may stop counting it in flight. keep_mesh: let a mesh this connection uploaded
  // outlive it (the daemon allows it only for peers its configuration lists: else not_owner).
  Expected<Done> release_frame(uint64_t sequence);
  Expected<envmap::protocol::ResourcesReply> resources();
  Expected<Done> keep_mesh(envmap::protocol::MeshId mesh);
  // Version 2 (SPEC.md §5.17-5.19): the atlas; the events to push from now on (EventKind bits, 0 for
  // none); the events received so far (oldest first); the next event, waiting at most `timeout`
  // (nothing when none came: the connection stays usable).
  Expected<Atlas> get_atlas(const envmap::protocol::GetAtlas& request = {});
  Expected<Done> subscribe(uint32_t events);
  std::vector<envmap::protocol::Event> take_events();
  Expected<std::optional<envmap::protocol::Event>> wait_event(std::chrono::milliseconds timeout);
  static constexpr size_t kEventBacklog = 64;

  bool is_open() const;
  bool fds_allowed() const;
  // The last successful hello's reply; nullptr before it.
  const envmap::protocol::HelloReply* hello_reply() const;
  // The version hello settled on; 0 before it.
  uint32_t protocol_version() const;
  void close();

 private:
  struct Impl;
  explicit Client(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace envmapd
