#include "server/listener.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <cstring>
#include <fstream>

#include "server_test_support.h"

namespace envmap::server {
namespace {

using testing::TempDir;

UniqueFd connect_unix(const std::string& path) {
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) fd.reset();
  return fd;
}

mode_t file_mode(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return 0;
  return st.st_mode & 07777;
}

TEST(UnixListener, SetsTheModeExplicitlyAndRemovesItsFile) {
  TempDir dir;
  const std::string path = dir.file("d.sock");
  {
    const mode_t old = ::umask(0);  // a permissive umask must not leak into the socket's mode
    Result<UnixListener> l = UnixListener::listen({.path = path, .mode = 0600});
    ::umask(old);
    ASSERT_TRUE(l) << l.error().message;
    EXPECT_EQ(file_mode(path), 0600u);
    UniqueFd c = connect_unix(path);
    EXPECT_TRUE(c.valid());
    Result<UniqueFd> accepted = accept_connection(l->fd());
    ASSERT_TRUE(accepted);
    EXPECT_TRUE(accepted->valid());
    Result<UniqueFd> none = accept_connection(l->fd());  // nothing pending: no error, no fd
    ASSERT_TRUE(none);
    EXPECT_FALSE(none->valid());
  }
  EXPECT_EQ(file_mode(path), 0u) << "the listener's destructor unlinks its socket";
}

TEST(UnixListener, ReplacesAStaleSocketButNotALiveOne) {
  TempDir dir;
  const std::string path = dir.file("d.sock");
  {
    // A stale socket: bound, then its owner died without unlinking.
    UniqueFd dead(::socket(AF_UNIX, SOCK_STREAM, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    ASSERT_EQ(::bind(dead.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  }
  Result<UnixListener> first = UnixListener::listen({.path = path});
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_EQ(file_mode(path), 0660u);
  Result<UnixListener> second = UnixListener::listen({.path = path});
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("in use"), std::string::npos) << second.error().message;
  EXPECT_TRUE(connect_unix(path).valid()) << "the live listener's file is untouched";
}

TEST(UnixListener, RefusesToReplaceSomethingThatIsNotASocket) {
  TempDir dir;
  const std::string path = dir.file("not-a-socket");
  std::ofstream(path) << "precious";
  Result<UnixListener> l = UnixListener::listen({.path = path});
  ASSERT_FALSE(l);
  std::ifstream in(path);
  std::string content;
  in >> content;
  EXPECT_EQ(content, "precious");
}

TEST(UnixListener, RefusesAPathTooLongForSockaddr) {
  Result<UnixListener> l = UnixListener::listen({.path = "/tmp/" + std::string(200, 'x')});
  ASSERT_FALSE(l);
}

TEST(TcpAddress, ParsesHostPortAndBracketedV6) {
  Result<TcpListenOptions> a = parse_tcp_address("127.0.0.1:7001");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 7001);
  Result<TcpListenOptions> b = parse_tcp_address("[::1]:80");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->host, "::1");
  Result<TcpListenOptions> c = parse_tcp_address(":0");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->host, "127.0.0.1");
  EXPECT_FALSE(parse_tcp_address("nohost"));
  EXPECT_FALSE(parse_tcp_address("1.2.3.4:70000"));
  EXPECT_FALSE(parse_tcp_address("1.2.3.4:12x"));
}

TEST(TcpListener, BindsLoopbackAndRefusesOtherAddressesUnlessAllowed) {
  Result<UniqueFd> lo = listen_tcp({.host = "127.0.0.1", .port = 0});
  ASSERT_TRUE(lo) << lo.error().message;
  Result<uint16_t> port = bound_port(lo->get());
  ASSERT_TRUE(port);
  EXPECT_GT(port.value(), 0);
  Result<UniqueFd> any = listen_tcp({.host = "0.0.0.0", .port = 0});
  ASSERT_FALSE(any);
  EXPECT_NE(any.error().message.find("loopback"), std::string::npos);
  Result<UniqueFd> allowed = listen_tcp({.host = "0.0.0.0", .port = 0, .allow_non_loopback = true});
  EXPECT_TRUE(allowed) << allowed.error().message;
  EXPECT_FALSE(listen_tcp({.host = "example.invalid", .port = 0}));  // names are not resolved
}

}  // namespace
}  // namespace envmap::server
