#include "envmapd/client.h"

#include <algorithm>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <variant>

#include "protocol/codec.h"
#include "protocol/frame_reader.h"
#include "protocol/version.h"
#include "socket_stream.h"

namespace envmapd {

namespace p = envmap::protocol;
using detail::Clock;
using detail::SocketStream;
using envmap::UniqueFd;

namespace {

// One read from the socket; large frames simply take several.
constexpr size_t kReceiveChunk = 256 * 1024;

// A decoded answer to our request, with the fd that came with it (memfd frames only).
struct Answer {
  p::Reply reply;
  UniqueFd fd;
};

std::string_view reply_name(const p::Reply& reply) {
  return std::visit([](const auto& m) { return p::message_type_name(p::message_type_of<std::decay_t<decltype(m)>>()); },
                    reply);
}

Error protocol_error(std::string message, p::ErrorCode code = p::ErrorCode::Internal) {
  return Error{.kind = ErrorKind::Protocol, .code = code, .message = std::move(message)};
}

Error daemon_error(const p::ErrorReply& e) {
  return Error{.kind = ErrorKind::Daemon, .code = e.code, .failed_type = e.failed_type, .message = e.message};
}

}  // namespace

struct Client::Impl {
  Impl(SocketStream s, const ClientOptions& o) : stream(std::move(s)), options(o), reader(o.limits) {
    buffer.resize(kReceiveChunk);
  }

  SocketStream stream;
  ClientOptions options;
  p::FrameReader reader;
  std::deque<UniqueFd> fds;  // received, not yet given to a frame (SPEC.md §6: a FIFO, as libwayland)
  std::vector<uint8_t> buffer;
  uint64_t next_request_id = 1;  // 0 is reserved for errors that answer no request
  std::optional<p::HelloReply> hello;
  std::deque<p::Event> events;  // pushed, not yet taken (the newest kEventBacklog)
  // Renders sent by send_render and not yet taken, and the answers that came for them while the
  // client read for another request.
  std::set<uint64_t> outstanding;
  std::map<uint64_t, Answer> arrived;
  // What resuming needs (client.h): where to connect, and what the session had asked for.
  std::optional<Endpoint> endpoint;  // connect() only: an adopted fd cannot be dialled again
  std::string hello_name;
  uint32_t subscribed = 0;
  std::set<uint64_t> lost_renders;  // sent ahead on a connection that went: take_frame says so

  // Whether `e` means the daemon went away (so that resuming may help).
  bool lost(const Error& e) const {
    return e.kind == ErrorKind::Closed || (e.kind == ErrorKind::Daemon && e.code == p::ErrorCode::ShuttingDown);
  }
  bool may_resume(const Error& e) const { return options.reconnect.enabled && endpoint && hello && lost(e); }
  void tell(ReconnectEvent::Kind kind, Error error = {}, unsigned attempt = 0,
            std::chrono::milliseconds delay = std::chrono::milliseconds(0),
            std::chrono::milliseconds down_for = std::chrono::milliseconds(0)) const {
    if (!options.reconnect.on_event) return;
    ReconnectEvent event;
    event.kind = kind;
    event.error = std::move(error);
    event.attempt = attempt;
    event.delay = delay;
    event.down_for = down_for;
    options.reconnect.on_event(event);
  }

  // The connection is gone: connect again with capped exponential backoff, redo hello and subscribe.
  // Nothing when resumed; the last error when it gave up.
  std::optional<Error> resume(const Error& why) {
    const ReconnectPolicy& policy = options.reconnect;
    fail(Error{});  // whatever was left of the old stream
    const Clock::time_point began = Clock::now();
    tell(ReconnectEvent::Kind::Lost, why);
    std::chrono::milliseconds delay = policy.initial_delay;
    for (unsigned attempt = 1;; ++attempt) {
      Error failed = attempt_once();
      if (failed.kind == ErrorKind::Usage && failed.message.empty()) {  // connected and said hello again
        tell(ReconnectEvent::Kind::Resumed, {}, attempt, std::chrono::milliseconds(0),
             std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - began));
        return std::nullopt;
      }
      if (policy.give_up_after.count() > 0 && Clock::now() - began + delay > policy.give_up_after) {
        tell(ReconnectEvent::Kind::GaveUp, failed, attempt);
        return failed;
      }
      tell(ReconnectEvent::Kind::Retrying, failed, attempt, delay);
      std::this_thread::sleep_for(delay);
      delay = std::min(delay * 2, policy.max_delay);
    }
  }

  // One try: connect, hello, subscribe. An empty Usage error means it worked.
  Error attempt_once() {
    Expected<SocketStream> s = SocketStream::connect(*endpoint, options.connect_timeout);
    if (!s) return s.error();
    stream = std::move(s).value();
    reader = p::FrameReader(options.limits);
    const std::optional<p::HelloReply> before = std::move(hello);
    hello.reset();
    const p::VersionRange offered = options.versions;
    Expected<p::HelloReply> reply = expect<p::HelloReply>(
        call(p::Hello{.min_version = offered.min, .max_version = offered.max, .client_name = hello_name}));
    if (!reply || reply->version < offered.min || reply->version > offered.max) {
      hello = before;  // still the session to resume
      Error e = reply ? protocol_error("the daemon chose a protocol version outside the range this client speaks")
                      : reply.error();
      fail(Error{});
      return e;
    }
    hello = reply.value();
    if (subscribed != 0 && hello->version >= 2) {
      Expected<p::Ack> ack = expect<p::Ack>(call(p::Subscribe{.events = subscribed}));
      if (!ack) {
        fail(Error{});
        return ack.error();
      }
    }
    return Error{.kind = ErrorKind::Usage, .message = {}};
  }

  // A call a second sending cannot harm: sent again once after resuming.
  template <class F>
  auto resending(F&& attempt) -> decltype(attempt()) {
    auto result = attempt();
    if (result || !may_resume(result.error())) return result;
    if (std::optional<Error> gave_up = resume(result.error())) return *gave_up;
    return attempt();
  }
  // Any other call: its error stands, but the client resumes so that the next call works.
  template <class F>
  auto resuming(F&& attempt) -> decltype(attempt()) {
    auto result = attempt();
    if (!result && may_resume(result.error())) {
      Error original = result.error();
      if (std::optional<Error> gave_up = resume(original)) return *gave_up;
      original.message += " (the client has connected again; this call was not sent again)";
      return original;
    }
    return result;
  }

  void keep_event(const p::Event& e) {
    events.push_back(e);
    if (events.size() > Client::kEventBacklog) events.pop_front();
  }

  // Every failure but a daemon's error reply leaves the stream at an unknown position: close it.
  Error fail(Error e) {
    stream.close();
    fds.clear();
    lost_renders.insert(outstanding.begin(), outstanding.end());
    outstanding.clear();
    arrived.clear();
    return e;
  }

  template <class Request>
  Expected<Answer> call(const Request& request) {
    Expected<uint64_t> id = send(request);
    if (!id) return id.error();
    return read_answer(id.value(), Clock::now() + options.request_timeout);
  }

  // Sends `request` and returns its request id without waiting for the answer.
  template <class Request>
  Expected<uint64_t> send(const Request& request) {
    if (!stream.valid()) return Error{.kind = ErrorKind::Closed, .message = "the connection is closed"};
    const uint64_t id = next_request_id++;
    std::vector<uint8_t> bytes;
    try {
      bytes = p::encode(request, id);
    } catch (const std::length_error&) {
      return Error{
          .kind = ErrorKind::Usage,
          .message = std::string(p::message_type_name(p::message_type_of<Request>())) + " is too large for one frame"};
    }
    // A frame over the daemon's limit is a framing error there, which would close the connection:
    // refuse it here instead, where the caller can still do something else.
    const uint64_t max_frame = hello ? hello->limits.max_frame_bytes : p::Limits{}.max_frame_bytes;
    if (bytes.size() > max_frame) {
      return Error{.kind = ErrorKind::Usage,
                   .code = p::ErrorCode::FrameTooLarge,
                   .message = std::string(p::message_type_name(p::message_type_of<Request>())) + " of " +
                              std::to_string(bytes.size()) + " bytes exceeds the daemon's max_frame_bytes " +
                              std::to_string(max_frame)};
    }
    const Clock::time_point deadline = Clock::now() + options.request_timeout;
    if (Expected<Done> sent = stream.send_all(bytes, deadline); !sent) return fail(sent.error());
    return id;
  }

  // Reads until the answer to `id` arrives (id 0: until an event arrives, or the deadline passes,
  // which is then no failure: `timed_out` says so and the stream is still at a frame boundary).
  Expected<Answer> read_answer(uint64_t id, Clock::time_point deadline, bool* timed_out = nullptr) {
    for (;;) {
      p::ReadStep step = reader.next();
      if (auto* frame = std::get_if<p::Frame>(&step)) {
        UniqueFd fd;
        if (frame->header.fd_attached()) {
          if (fds.empty()) return fail(protocol_error("a frame flagged FD_ATTACHED came without a file descriptor"));
          fd = std::move(fds.front());
          fds.pop_front();
        }
        // frame and uv_buffer are laid out by the version hello chose (SPEC.md §8).
        p::DecodeResult<p::Reply> reply =
            p::decode_reply(*frame, options.limits, hello ? hello->version : p::kMinProtocolVersion);
        if (!reply) {
          return fail(protocol_error("bad " + std::string(p::message_type_name(frame->header.message_type())) +
                                         " from the daemon: " + reply.error().detail,
                                     reply.error().code));
        }
        // An fd must belong to a frame whose first byte came with it: one with no frame left to
        // claim it means a broken peer (SPEC.md §6).
        if (!reader.mid_frame() && reader.frames_ready() == 0 && !fds.empty()) {
          return fail(protocol_error("the daemon passed a file descriptor with no frame to carry it"));
        }
        if (auto* event = std::get_if<p::Event>(&reply.value())) {
          keep_event(*event);
          if (id == 0) return Answer{std::move(reply).value(), std::move(fd)};
          continue;
        }
        if (frame->header.request_id == 0) {
          // A framing error the daemon found in our stream: it closes the connection after this.
          if (auto* e = std::get_if<p::ErrorReply>(&reply.value())) return fail(daemon_error(*e));
          return fail(protocol_error("a reply with request id 0"));
        }
        // An answer to a render sent ahead (send_render) waits for take_frame. Any other answer
        // cannot come from a sound daemon while one call is waiting: skip it (and its fd) rather
        // than hand it to the wrong caller.
        if (frame->header.request_id != id) {
          if (outstanding.count(frame->header.request_id) != 0)
            arrived[frame->header.request_id] = Answer{std::move(reply).value(), std::move(fd)};
          continue;
        }
        return Answer{std::move(reply).value(), std::move(fd)};
      }
      if (auto* broken = std::get_if<p::FramingError>(&step)) {
        return fail(protocol_error("the daemon's byte stream broke: " + broken->detail, broken->code));
      }
      // The reader has no body policy, so it refuses nothing; a refusal would mean a skipped reply.
      if (std::holds_alternative<p::RefusedFrame>(step)) return fail(protocol_error("a reply was refused unread"));
      if (timed_out && Clock::now() >= deadline) {
        *timed_out = true;
        return Error{.kind = ErrorKind::Timeout, .message = "no event"};
      }
      Expected<size_t> n = stream.receive(buffer, fds, deadline);
      if (!n && timed_out && n.error().kind == ErrorKind::Timeout && !reader.mid_frame()) {
        *timed_out = true;
        return n.error();
      }
      if (!n) return fail(n.error());
      reader.feed(std::span<const uint8_t>(buffer.data(), n.value()));
    }
  }

  // A version 2 request on a session that settled on version 1 would only be refused
  // (unknown_message_type): say so without sending it. Before hello the daemon answers it itself
  // (hello_required).
  std::optional<Error> needs_version(uint32_t version, std::string_view what) const {
    if (!hello || hello->version >= version) return std::nullopt;
    return Error{.kind = ErrorKind::Usage,
                 .code = p::ErrorCode::UnknownMessageType,
                 .message = std::string(what) + " needs protocol version " + std::to_string(version) +
                            "; the daemon chose version " + std::to_string(hello->version)};
  }
  std::optional<Error> needs_version_2(std::string_view what) const { return needs_version(2, what); }

  // render and get_uvs in the session's layout (SPEC.md §5.6, §5.8): version 3 always carries the
  // quality, version 4 also the preset (the daemon's settings when the caller set none); older
  // versions cannot carry them.
  template <class Request, class Quality, class Preset>
  std::optional<Error> fit_quality(Request& request, std::string_view what) const {
    const uint32_t version = hello ? hello->version : 0;
    if (version < 3 && request.quality) return needs_version(3, what);
    if (version < 4 && request.preset_quality) return needs_version(4, std::string(what) + " preset");
    if (version >= 3 && !request.quality) request.quality = Quality{};
    if (version >= 4 && !request.preset_quality) request.preset_quality = Preset{};
    return std::nullopt;
  }

  std::optional<Error> fit_render(p::Render& request) const {
    return fit_quality<p::Render, p::RenderQuality, p::RenderPresetQuality>(request, "render with a quality");
  }

  // A reply that carries an image (frame, atlas): its fields, and the image inline or mapped from its
  // memfd. The decoder has checked FD_ATTACHED matches memfd delivery, and read_answer that the fd came.
  template <class Reply, class Result>
  Expected<Result> with_image(Expected<Answer> answer) {
    if (!answer) return answer.error();
    UniqueFd fd = std::move(answer->fd);
    Expected<Reply> reply = expect<Reply>(std::move(answer));
    if (!reply) return reply.error();
    Result out{.info = std::move(reply).value(), .image = {}};
    if (out.info.delivery == p::Delivery::Inline) {
      out.image = FrameImage::from_bytes(std::move(out.info.inline_data));
      out.info.inline_data = {};
      return out;
    }
    Expected<FrameImage> mapped = FrameImage::map_sealed_memfd(fd.release(), out.info.memfd_size);
    if (!mapped) return fail(mapped.error());
    out.image = std::move(mapped).value();
    return out;
  }

  // The reply a call expects, the daemon's error as it came, or a protocol error for anything else.
  template <class T>
  Expected<T> expect(Expected<Answer> answer) {
    if (!answer) return answer.error();
    if (auto* value = std::get_if<T>(&answer->reply)) return std::move(*value);
    if (auto* e = std::get_if<p::ErrorReply>(&answer->reply)) {
      // No common version: the daemon closes after saying so (SPEC.md §8).
      if (e->code == p::ErrorCode::UnsupportedVersion) return fail(daemon_error(*e));
      return daemon_error(*e);
    }
    return fail(protocol_error("expected " + std::string(p::message_type_name(p::message_type_of<T>())) + ", got " +
                               std::string(reply_name(answer->reply))));
  }
};

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;
Client::~Client() = default;

Expected<Client> Client::connect(const Endpoint& endpoint, const ClientOptions& options) {
  Expected<SocketStream> stream = SocketStream::connect(endpoint, options.connect_timeout);
  if (!stream) return stream.error();
  auto impl = std::make_unique<Impl>(std::move(stream).value(), options);
  impl->endpoint = endpoint;
  return Client(std::move(impl));
}

Expected<Client> Client::connect_default(const ClientOptions& options) {
  const std::vector<std::string> paths = default_socket_paths();
  std::string tried;
  for (const std::string& path : paths) {
    Expected<Client> c = connect(Endpoint::unix_socket(path), options);
    if (c || paths.size() == 1) return c;  // one place to look: its own error says it all
    tried += (tried.empty() ? "" : "; ") + c.error().message;
  }
  return Error{.kind = ErrorKind::Connect,
               .message = "no envmapd found (tried the default sockets in order): " + tried};
}

Client Client::adopt(int fd, bool fds_allowed, const ClientOptions& options) {
  return Client(std::make_unique<Impl>(SocketStream::adopt(fd, fds_allowed), options));
}

Expected<p::HelloReply> Client::hello(const std::string& client_name) {
  const p::VersionRange offered = impl_->options.versions;
  const p::Hello request{.min_version = offered.min, .max_version = offered.max, .client_name = client_name};
  Expected<p::HelloReply> reply = impl_->expect<p::HelloReply>(impl_->call(request));
  if (!reply) return reply;
  if (reply->version < offered.min || reply->version > offered.max) {
    return impl_->fail(protocol_error("the daemon chose protocol version " + std::to_string(reply->version) +
                                      ", outside the range this client speaks"));
  }
  impl_->hello = reply.value();
  impl_->hello_name = client_name;
  return reply;
}

Expected<Done> Client::select_scene(const p::SelectScene& scene) {
  return impl_->resending([&]() -> Expected<Done> {
    Expected<p::Ack> ack = impl_->expect<p::Ack>(impl_->call(scene));
    if (!ack) return ack.error();
    return Done{};
  });
}

Expected<p::MeshId> Client::upload_mesh(const p::UploadMesh& mesh) {
  return impl_->resuming([&]() -> Expected<p::MeshId> {
    Expected<p::MeshUploaded> reply = impl_->expect<p::MeshUploaded>(impl_->call(mesh));
    if (!reply) return reply.error();
    return reply->mesh;
  });
}

Expected<Done> Client::release_mesh(p::MeshId mesh) {
  return impl_->resuming([&]() -> Expected<Done> {
    Expected<p::Ack> ack = impl_->expect<p::Ack>(impl_->call(p::ReleaseMesh{.mesh = mesh}));
    if (!ack) return ack.error();
    return Done{};
  });
}

Expected<Done> Client::upload_environment(const p::UploadEnvironment& environment) {
  return impl_->resending([&]() -> Expected<Done> {
    // The layout follows the session's version (SPEC.md §5.5): version 2 carries the exposure (0 when
    // the caller set none), version 1 cannot, nor the HDR formats.
    p::UploadEnvironment request = environment;
    const bool v2 = impl_->hello && impl_->hello->version >= 2;
    const bool hdr = std::any_of(request.images.begin(), request.images.end(), [](const p::EnvironmentImage& image) {
      return image.format == p::ImageFormat::RadianceHdr || image.format == p::ImageFormat::OpenExr;
    });
    if (!v2 && (hdr || request.exposure_stops))
      if (std::optional<Error> refused = impl_->needs_version_2("upload_environment with HDR images or an exposure"))
        return *refused;
    if (v2 && !request.exposure_stops) request.exposure_stops = 0.0f;
    if (!v2) request.exposure_stops.reset();
    Expected<p::Ack> ack = impl_->expect<p::Ack>(impl_->call(request));
    if (!ack) return ack.error();
    return Done{};
  });
}

Expected<Frame> Client::render(const p::Render& render) {
  return impl_->resending([&]() -> Expected<Frame> {
    p::Render request = render;
    if (std::optional<Error> refused = impl_->fit_render(request)) return *refused;
    return impl_->with_image<p::RenderedFrame, Frame>(impl_->call(request));
  });
}

Expected<uint64_t> Client::send_render(const p::Render& render) {
  return impl_->resending([&]() -> Expected<uint64_t> {
    p::Render request = render;
    if (std::optional<Error> refused = impl_->fit_render(request)) return *refused;
    if (impl_->outstanding.size() >= kMaxRendersAhead)
      return Error{.kind = ErrorKind::Usage,
                   .message = "send_render: " + std::to_string(kMaxRendersAhead) +
                              " renders are outstanding already; take_frame one first"};
    Expected<uint64_t> id = impl_->send(request);
    if (id) impl_->outstanding.insert(id.value());
    return id;
  });
}

Expected<Frame> Client::take_frame(uint64_t request_id) {
  if (impl_->lost_renders.erase(request_id) != 0)
    return Error{.kind = ErrorKind::Closed,
                 .message = "take_frame: render " + std::to_string(request_id) +
                            " was lost with the connection to the daemon; send it again"};
  if (impl_->outstanding.count(request_id) == 0)
    return Error{.kind = ErrorKind::Usage,
                 .message = "take_frame: request " + std::to_string(request_id) + " is no outstanding send_render"};
  Expected<Answer> answer = Error{};
  if (auto it = impl_->arrived.find(request_id); it != impl_->arrived.end()) {
    answer = std::move(it->second);
    impl_->arrived.erase(it);
  } else {
    answer = impl_->read_answer(request_id, Clock::now() + impl_->options.request_timeout);
  }
  impl_->outstanding.erase(request_id);
  impl_->lost_renders.erase(request_id);
  return impl_->resuming([&] { return impl_->with_image<p::RenderedFrame, Frame>(std::move(answer)); });
}

Expected<p::UvBufferReply> Client::get_uvs(const p::GetUvs& uvs) {
  return impl_->resending([&]() -> Expected<p::UvBufferReply> {
    p::GetUvs request = uvs;
    if (std::optional<Error> refused =
            impl_->fit_quality<p::GetUvs, p::UvQuality, p::UvPresetQuality>(request, "get_uvs with a quality"))
      return *refused;
    return impl_->expect<p::UvBufferReply>(impl_->call(request));
  });
}

Expected<p::StatsReply> Client::stats() {
  return impl_->resending([&] { return impl_->expect<p::StatsReply>(impl_->call(p::GetStats{})); });
}

Expected<Done> Client::release_frame(uint64_t sequence) {
  return impl_->resuming([&]() -> Expected<Done> {
    if (std::optional<Error> refused = impl_->needs_version_2("release_frame")) return *refused;
    Expected<p::Ack> ack = impl_->expect<p::Ack>(impl_->call(p::ReleaseFrame{.sequence = sequence}));
    if (!ack) return ack.error();
    return Done{};
  });
}

Expected<p::ResourcesReply> Client::resources() {
  return impl_->resending([&]() -> Expected<p::ResourcesReply> {
    if (std::optional<Error> refused = impl_->needs_version_2("get_resources")) return *refused;
    return impl_->expect<p::ResourcesReply>(impl_->call(p::GetResources{}));
  });
}

Expected<Done> Client::keep_mesh(p::MeshId mesh) {
  return impl_->resuming([&]() -> Expected<Done> {
    if (std::optional<Error> refused = impl_->needs_version_2("keep_mesh")) return *refused;
    Expected<p::Ack> ack = impl_->expect<p::Ack>(impl_->call(p::KeepMesh{.mesh = mesh}));
    if (!ack) return ack.error();
    return Done{};
  });
}

Expected<Atlas> Client::get_atlas(const p::GetAtlas& request) {
  return impl_->resending([&]() -> Expected<Atlas> {
    if (std::optional<Error> refused = impl_->needs_version_2("get_atlas")) return *refused;
    return impl_->with_image<p::AtlasReply, Atlas>(impl_->call(request));
  });
}

Expected<Done> Client::subscribe(uint32_t events) {
  return impl_->resending([&]() -> Expected<Done> {
    if (std::optional<Error> refused = impl_->needs_version_2("subscribe")) return *refused;
    Expected<p::Ack> ack = impl_->expect<p::Ack>(impl_->call(p::Subscribe{.events = events}));
    if (!ack) return ack.error();
    impl_->subscribed = events;  // what resuming subscribes to again
    return Done{};
  });
}

std::vector<p::Event> Client::take_events() {
  std::vector<p::Event> out(impl_->events.begin(), impl_->events.end());
  impl_->events.clear();
  return out;
}

Expected<std::optional<p::Event>> Client::wait_event(std::chrono::milliseconds timeout) {
  if (!impl_->events.empty()) {
    p::Event e = impl_->events.front();
    impl_->events.pop_front();
    return std::optional<p::Event>(e);
  }
  if (!impl_->stream.valid()) return Error{.kind = ErrorKind::Closed, .message = "the connection is closed"};
  bool timed_out = false;
  Expected<Answer> answer = impl_->read_answer(0, Clock::now() + timeout, &timed_out);
  if (!answer) {
    if (timed_out) return std::optional<p::Event>{};
    return answer.error();
  }
  impl_->events.pop_back();  // read_answer kept it too
  return std::optional<p::Event>(std::get<p::Event>(answer->reply));
}

Expected<uint64_t> Client::ping(uint64_t payload) {
  return impl_->resending([&]() -> Expected<uint64_t> {
    Expected<p::Pong> pong = impl_->expect<p::Pong>(impl_->call(p::Ping{.payload = payload}));
    if (!pong) return pong.error();
    return pong->payload;
  });
}

bool Client::is_open() const { return impl_ && impl_->stream.valid(); }
bool Client::fds_allowed() const { return impl_ && impl_->stream.fds_allowed(); }
const p::HelloReply* Client::hello_reply() const { return impl_ && impl_->hello ? &*impl_->hello : nullptr; }
uint32_t Client::protocol_version() const { return impl_ && impl_->hello ? impl_->hello->version : 0; }
void Client::close() {
  if (impl_) impl_->fail(Error{});
}

}  // namespace envmapd
