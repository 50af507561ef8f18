#include "skyfix/sensors/io/udp.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {
sockaddr_in address(const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw Error("'" + host + "' is not an IPv4 address (write it as 127.0.0.1)");
  return a;
}
int open_socket() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw Error(std::string("cannot create a UDP socket: ") + std::strerror(errno));
  return fd;
}
}  // namespace

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpSocket::bind(const std::string& host, int port, int receive_buffer_bytes) {
  fd_ = open_socket();
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  const sockaddr_in a = address(host, port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
    throw Error("cannot bind UDP " + host + ":" + std::to_string(port) + ": " + std::strerror(errno) +
                " (is another receiver using that port?)");
}

void UdpSocket::connect(const std::string& host, int port) {
  fd_ = open_socket();
  const sockaddr_in a = address(host, port);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
    throw Error("cannot address UDP " + host + ":" + std::to_string(port) + ": " + std::strerror(errno));
}

void UdpSocket::send(const std::string& datagram) {
  if (datagram.size() > 65000) throw Error("message of " + std::to_string(datagram.size()) + " bytes is too large for one UDP datagram");
  // A receiver that is not (yet) listening makes loopback sends fail with ECONNREFUSED: the
  // datagram is lost, as it would be on a radio link; that is not an error of the sender.
  if (::send(fd_, datagram.data(), datagram.size(), 0) < 0 && errno != ECONNREFUSED)
    throw Error(std::string("UDP send failed: ") + std::strerror(errno));
}

std::optional<std::string> UdpSocket::receive(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r <= 0) return std::nullopt;
  std::string buf(65536, '\0');
  sockaddr_in from{};
  socklen_t from_len = sizeof from;
  const ssize_t n = ::recvfrom(fd_, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &from_len);
  if (n < 0) return std::nullopt;
  if (from_len == sizeof from && from.sin_family == AF_INET)
    peer_.store(static_cast<std::uint64_t>(from.sin_addr.s_addr) << 16 | from.sin_port, std::memory_order_relaxed);
  buf.resize(static_cast<std::size_t>(n));
  return buf;
}

bool UdpSocket::reply(const std::string& datagram) {
  const std::uint64_t peer = peer_.load(std::memory_order_relaxed);
  if (peer == 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = static_cast<std::uint32_t>(peer >> 16);
  a.sin_port = static_cast<std::uint16_t>(peer & 0xFFFF);
  if (::sendto(fd_, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a) < 0 &&
      errno != ECONNREFUSED)
    throw Error(std::string("UDP send failed: ") + std::strerror(errno));
  return true;
}

int UdpSocket::port() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

}  // namespace skyfix
