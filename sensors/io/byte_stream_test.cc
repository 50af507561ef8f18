// Byte stream destinations: a pty a serial reader opens, a TCP server its clients read.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "skyfix/sensors/io/byte_stream.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

std::string read_some(int fd, std::size_t want) {
  std::string got;
  char buf[256];
  for (int i = 0; i < 50 && got.size() < want; ++i) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n > 0) got.append(buf, static_cast<std::size_t>(n));
  }
  return got;
}

TEST(ByteStream, PtyIsReadableThroughItsLink) {
  testing::TempDir tmp("pty");
  auto s = open_byte_stream({"pty", tmp / "gps0", "", 0});
  EXPECT_NE(s->describe().find("/dev/pts/"), std::string::npos);
  const int fd = ::open((tmp / "gps0").c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  s->write("$GPGGA,test*00\r\n");
  EXPECT_EQ(read_some(fd, 16), "$GPGGA,test*00\r\n");
  ::close(fd);
}

TEST(ByteStream, TcpServerSendsToEveryClient) {
  auto s = open_byte_stream({"tcp", "", "127.0.0.1", 0});
  const std::string d = s->describe();
  const int port = std::stoi(d.substr(d.rfind(':') + 1));
  int c[2];
  for (int& fd : c) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  }
  ::usleep(50000);
  s->write("hello\n");
  for (int fd : c) {
    EXPECT_EQ(read_some(fd, 6), "hello\n");
    ::close(fd);
  }
  s->write("nobody\n");  // both gone: forgotten without an error
  SUCCEED();
}

TEST(ByteStream, UnknownDestinationNamesTheChoices) {
  try {
    open_byte_stream({"serial", "", "", 0});
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("file, udp, tcp, pty"), std::string::npos);
  }
}

}  // namespace
}  // namespace skyfix
