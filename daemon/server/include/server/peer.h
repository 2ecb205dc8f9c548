// Who is on the other end of a connection, for the per-peer limits: the uid of a Unix-socket peer
// (SO_PEERCRED, set by the kernel and unforgeable), or "a TCP peer" for every TCP connection (TCP is
// loopback-only unless configured otherwise, and carries no credentials worth trusting).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>

namespace envmap::server {

using ClientId = uint64_t;

struct PeerKey {
  bool tcp = false;
  uid_t uid = 0;  // Unix peers
  friend bool operator==(const PeerKey&, const PeerKey&) = default;
};

// SO_PEERCRED of a Unix socket; a TCP (or credential-less) socket is the TCP peer.
PeerKey peer_of(int socket_fd, bool unix_socket);
std::string describe(const PeerKey& peer);  // "uid 1000", "tcp"

}  // namespace envmap::server
