// Replacing a file so that a crash or a power cut at any instant leaves either the old file or the
// new one, never a mix: the bytes go to `<name>.tmp` in the same directory, which is fsync'ed, then
// renamed over `<name>` (rename is atomic within a file system), then the directory is fsync'ed so
// that the rename itself is on disk. A failure at any step (ENOSPC on a full disk, EROFS, EACCES)
// removes the temporary file and leaves `<name>` as it was; the error names the step and errno.
//
// The hook is for the fault tests: it is called after each step, so a test can kill the process
// exactly between two of them (after the rename, before the directory's fsync, for instance).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"

namespace envmap::server {

enum class AtomicWriteStep : uint8_t { Opened, Written, Synced, Renamed, DirectorySynced };

using AtomicWriteHook = std::function<void(AtomicWriteStep)>;

// `directory`/`name`, replaced by `bytes` as described above.
Status write_file_atomically(const std::string& directory, const std::string& name, std::span<const uint8_t> bytes,
                             const AtomicWriteHook& hook = {});

// The whole of `path`, at most `max_bytes` of it (a larger file is an error, not a partial read);
// nothing when it does not exist.
Result<std::optional<std::vector<uint8_t>>> read_whole_file(const std::string& path, uint64_t max_bytes);

}  // namespace envmap::server
