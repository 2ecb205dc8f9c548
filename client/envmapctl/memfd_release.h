// Releasing a memfd image once it is written out (SPEC.md §6.1), as every client should: map, use,
// unmap, close, release. render's frames and atlas's atlas are released alike, so one function does it.
#pragma once

#include <cstdint>

#include "envmapd/client.h"

namespace envmapctl {

// For a memfd image on a version 2 (or later) session: unmaps `image` (the fd was closed when it was
// mapped), then tells the daemon to stop counting frame `sequence` in flight. The image is written by
// then, so a daemon that will not take the release costs nothing but a warning on stderr. An inline
// image, or a version 1 session (which counts no memfd frames), is left as it is.
void release_written_image(envmapd::Client& client, envmap::protocol::Delivery delivery, uint64_t sequence,
                           envmapd::FrameImage& image);

}  // namespace envmapctl
