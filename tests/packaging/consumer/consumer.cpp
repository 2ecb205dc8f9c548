// A program outside the project that uses the installed client library: it must compile against
// the installed headers alone and link against the installed library alone.
#include <envmapd/client.h>
#include <envmapd/endpoint.h>
#include <protocol/messages.h>

#include <cstdio>

int main() {
  const envmapd::Expected<envmapd::Endpoint> tcp = envmapd::Endpoint::parse_tcp("127.0.0.1:7000");
  if (!tcp) return 1;
  envmap::protocol::Render render;  // the protocol's types come with the client's headers
  std::printf("%s %zu %u\n", tcp->describe().c_str(), envmapd::default_socket_paths().size(), render.width);
  return 0;
}
