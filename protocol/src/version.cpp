#include "protocol/version.h"

#include <algorithm>

namespace envmap::protocol {

std::optional<uint32_t> negotiate_version(VersionRange client, VersionRange server) {
  if (client.min > client.max || server.min > server.max) return std::nullopt;
  const uint32_t low = std::max(client.min, server.min);
  const uint32_t high = std::min(client.max, server.max);
  if (low > high) return std::nullopt;
  return high;  // the newest both speak
}

}  // namespace envmap::protocol
