// Sealed memory files: the zero-copy delivery of large frames. The daemon writes a frame into a memfd,
// seals it against any change (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE, then F_SEAL_SEAL so the
// seals themselves are final) and passes it with SCM_RIGHTS; the client maps it read-only and can
// trust that the size it checked stays true and that nobody rewrites the pixels under it.
#pragma once

#include <cstdint>
#include <span>

#include "geometry/result.h"
#include "server/unique_fd.h"

namespace envmap::server {

inline constexpr unsigned kFrameSeals = 0x0002u | 0x0004u | 0x0008u | 0x0001u;  // SHRINK|GROW|WRITE|SEAL

// A close-on-exec memfd holding `bytes`, sealed as above. `name` shows in /proc/PID/fd.
Result<UniqueFd> make_sealed_memfd(const char* name, std::span<const uint8_t> bytes);

// The seals on `fd` (F_GET_SEALS), or -1.
int memfd_seals(int fd);

}  // namespace envmap::server
