// libFuzzer target for the framer and the decoder.
//
// The input is a byte stream as a peer might send it. It is fed to a FrameReader in pieces whose
// sizes come from the input itself (so splits across headers and bodies are explored), under the
// default limits and under tight ones. Every frame is decoded as every protocol version reads it (the
// layouts of upload_environment, render, get_uvs, frame, uv_buffer and stats differ); each message
// the decoder accepts must re-encode to exactly the bytes it came from (the encoding is canonical),
// else the fuzzer aborts.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <variant>
#include <vector>

#include "protocol/codec.h"

namespace {

using namespace envmap::protocol;

void check_round_trip(const Frame& frame, const Message& message) {
  std::vector<uint8_t> original;
  append_header(frame.header, original);
  original.insert(original.end(), frame.body.begin(), frame.body.end());
  if (encode(message, frame.header.request_id) != original) std::abort();
}

void run(std::span<const uint8_t> data, const Limits& limits) {
  FrameReader reader(limits);
  // The first byte picks the chunk size, 1..256 bytes.
  const size_t chunk = data.empty() ? 1 : size_t{data[0]} + 1;
  for (size_t pos = 0; pos < data.size(); pos += chunk) {
    reader.feed(data.subspan(pos, std::min(chunk, data.size() - pos)));
    for (;;) {
      ReadStep step = reader.next();
      if (const Frame* frame = std::get_if<Frame>(&step)) {
        for (uint32_t version = kMinProtocolVersion; version <= kMaxProtocolVersion; ++version) {
          DecodeResult<Message> decoded = decode_message(*frame, limits, version);
          if (decoded)
            check_round_trip(*frame, decoded.value());
          else if (is_framing_error(decoded.error().code))
            std::abort();  // the framer owns those
          (void)decode_request(*frame, limits, version);
          (void)decode_reply(*frame, limits, version);
        }
      } else {
        break;
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> input(data, size);
  run(input, Limits{});
  Limits tight;
  tight.max_frame_bytes = kMinFrameBytesLimit;
  tight.max_string_bytes = kMinStringBytesLimit;
  tight.max_image_dimension = 4;
  tight.max_mesh_vertices = 16;
  tight.max_mesh_indices = 48;
  tight.max_scene_triangles = 64;
  tight.max_uv_vertices = 16;
  tight.max_uv_indices = 48;
  run(input, tight);
  return 0;
}
