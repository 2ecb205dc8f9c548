#include "memfd_release.h"

#include <cstdio>

namespace envmapctl {

void release_written_image(envmapd::Client& client, envmap::protocol::Delivery delivery, uint64_t sequence,
                           envmapd::FrameImage& image) {
  if (delivery != envmap::protocol::Delivery::Memfd || client.protocol_version() < 2) return;
  image = envmapd::FrameImage{};
  if (envmapd::Expected<envmapd::Done> released = client.release_frame(sequence); !released)
    std::fprintf(stderr, "envmapctl: warning: release_frame: %s\n", released.error().describe().c_str());
}

}  // namespace envmapctl
