#include "protocol/frame_reader.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace envmap::protocol {

namespace {

// The first reservation for a body: enough for every small message at once, small enough that a
// header announcing a huge body costs little until its bytes arrive.
constexpr size_t kInitialBodyReserve = 64 * 1024;

std::string hex_bytes(std::span<const uint8_t> bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  for (uint8_t b : bytes) {
    if (!s.empty()) s += ' ';
    s += kHex[b >> 4];
    s += kHex[b & 0xF];
  }
  return s;
}

uint32_t le32(const uint8_t* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}

// What a ready entry holds: a frame its header and body, a refused frame its header only.
size_t held_bytes(const std::variant<Frame, RefusedFrame>& entry) {
  if (const Frame* frame = std::get_if<Frame>(&entry)) return kHeaderSize + frame->body.size();
  return kHeaderSize;
}

}  // namespace

FrameReader::FrameReader(const Limits& limits) : limits_(limits) {}

size_t FrameReader::buffered_bytes() const { return ready_bytes_ + header_filled_ + body_.size(); }

// Checks the header fields whose bytes have arrived, so garbage is refused at its first bad byte.
std::optional<FramingError> FrameReader::check_header_prefix() const {
  const std::string where = " at stream offset " + std::to_string(stream_offset_);
  const size_t magic_seen = std::min<size_t>(header_filled_, kMagic.size());
  if (!std::equal(header_bytes_.begin(), header_bytes_.begin() + static_cast<std::ptrdiff_t>(magic_seen),
                  kMagic.begin()))
    return FramingError{ErrorCode::BadMagic,
                        "bad magic " + hex_bytes(std::span(header_bytes_.data(), magic_seen)) + where};
  if (header_filled_ >= 6) {
    const uint16_t version = static_cast<uint16_t>(header_bytes_[4] | header_bytes_[5] << 8);
    if (version != kFrameVersion)
      return FramingError{ErrorCode::UnsupportedFrameVersion,
                          "framing version " + std::to_string(version) + " (this side speaks 1)" + where};
  }
  if (header_filled_ >= 16) {
    const uint32_t body_length = le32(header_bytes_.data() + 12);
    if (body_length % kBodyAlignment != 0)
      return FramingError{ErrorCode::MisalignedBodyLength,
                          "body_length " + std::to_string(body_length) + " is not a multiple of 8" + where};
    const uint64_t frame_size = uint64_t{kHeaderSize} + body_length;
    if (frame_size > limits_.max_frame_bytes)
      return FramingError{ErrorCode::FrameTooLarge, "frame of " + std::to_string(frame_size) +
                                                        " bytes exceeds max_frame_bytes " +
                                                        std::to_string(limits_.max_frame_bytes) + where};
  }
  return std::nullopt;
}

void FrameReader::finish_frame() {
  if (refusal_)
    ready_.push_back(RefusedFrame{header_, *std::move(refusal_)});
  else
    ready_.push_back(Frame{header_, std::move(body_)});
  ready_bytes_ += held_bytes(ready_.back());
  stream_offset_ += kHeaderSize + header_.body_length;
  header_filled_ = 0;
  body_ = {};
  body_received_ = 0;
  refusal_.reset();
}

void FrameReader::feed(std::span<const uint8_t> bytes) {
  size_t pos = 0;
  while (!error_ && pos < bytes.size()) {
    if (header_filled_ < kHeaderSize) {
      const size_t n = std::min(kHeaderSize - header_filled_, bytes.size() - pos);
      std::memcpy(header_bytes_.data() + header_filled_, bytes.data() + pos, n);
      header_filled_ += n;
      pos += n;
      if ((error_ = check_header_prefix())) return;
      if (header_filled_ < kHeaderSize) return;  // all input used
      header_ = *read_header(header_bytes_);
      if (policy_) refusal_ = policy_(header_);
      if (!refusal_) body_.reserve(std::min<size_t>(header_.body_length, kInitialBodyReserve));
    } else {
      const size_t n =
          static_cast<size_t>(std::min<uint64_t>(header_.body_length - body_received_, bytes.size() - pos));
      // A refused body is only counted: the receiver's memory stays what it was.
      if (!refusal_)
        body_.insert(body_.end(), bytes.begin() + static_cast<std::ptrdiff_t>(pos),
                     bytes.begin() + static_cast<std::ptrdiff_t>(pos + n));
      body_received_ += n;
      pos += n;
    }
    if (body_received_ == header_.body_length) finish_frame();
  }
}

ReadStep FrameReader::next() {
  if (!ready_.empty()) {
    std::variant<Frame, RefusedFrame> entry = std::move(ready_.front());
    ready_.pop_front();
    ready_bytes_ -= held_bytes(entry);
    return std::visit([](auto&& step) -> ReadStep { return std::forward<decltype(step)>(step); }, std::move(entry));
  }
  if (error_) return *error_;
  return NeedMoreBytes{};
}

}  // namespace envmap::protocol
