#include <algorithm>

#include "protocol/frame.h"
#include "wire_reader.h"
#include "wire_writer.h"

namespace envmap::protocol {

void append_header(const FrameHeader& header, std::vector<uint8_t>& out) {
  out.insert(out.end(), kMagic.begin(), kMagic.end());
  // The two u16 fields share one little-endian u32 word: version in the low half.
  detail::WireWriter w(out);
  w.u32(uint32_t{header.version} | uint32_t{header.type} << 16);
  w.u32(header.flags);
  w.u32(header.body_length);
  w.u64(header.request_id);
}

std::optional<FrameHeader> read_header(std::span<const uint8_t> bytes) {
  if (bytes.size() < kHeaderSize) return std::nullopt;
  detail::WireReader r(bytes.subspan(4, kHeaderSize - 4), "header");
  FrameHeader h;
  const uint32_t version_and_type = r.u32();
  h.version = static_cast<uint16_t>(version_and_type & 0xFFFF);
  h.type = static_cast<uint16_t>(version_and_type >> 16);
  h.flags = r.u32();
  h.body_length = r.u32();
  h.request_id = r.u64();
  return h;
}

}  // namespace envmap::protocol
