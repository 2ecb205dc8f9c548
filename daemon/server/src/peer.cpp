#include "server/peer.h"

#include <sys/socket.h>

namespace envmap::server {

PeerKey peer_of(int socket_fd, bool unix_socket) {
  if (!unix_socket) return PeerKey{.tcp = true};
  ucred cred{};
  socklen_t len = sizeof cred;
  if (::getsockopt(socket_fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) return PeerKey{.tcp = true};
  return PeerKey{.tcp = false, .uid = cred.uid};
}

std::string describe(const PeerKey& peer) { return peer.tcp ? "tcp" : "uid " + std::to_string(peer.uid); }

}  // namespace envmap::server
