// A UDP socket for links between graphs (loopback in tests, a radio link on vehicles).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace skyfix {

class UdpSocket {
 public:
  UdpSocket() = default;
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Receiving side: binds host:port (port 0: any free port, see port()). Throws Error.
  void bind(const std::string& host, int port, int receive_buffer_bytes = 4 << 20);
  // Sending side: fixes the destination. Throws Error on a bad address.
  void connect(const std::string& host, int port);
  // Sends one datagram; throws Error when the datagram is too large or the send fails.
  void send(const std::string& datagram);
  // Waits up to timeout_ms for one datagram; nullopt on timeout.
  std::optional<std::string> receive(int timeout_ms);
  int port() const;

 private:
  int fd_ = -1;
};

}  // namespace skyfix
