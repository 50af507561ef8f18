// A UDP socket for links between graphs (loopback in tests, a radio link on vehicles).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <atomic>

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
  // Waits up to timeout_ms for one datagram; nullopt on timeout. Remembers who sent it.
  std::optional<std::string> receive(int timeout_ms);
  // Sends one datagram to the sender of the last datagram received (a bound socket answering
  // its peer, as MAVLink's udpin does); false when nothing has been received yet. Safe from
  // another thread than the one receiving.
  bool reply(const std::string& datagram);
  int port() const;

 private:
  int fd_ = -1;
  // The last sender: address << 16 | port (network order), 0 for none; written by receive(),
  // read by reply() on another thread.
  std::atomic<std::uint64_t> peer_{0};
};

}  // namespace skyfix
