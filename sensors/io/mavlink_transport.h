// Where a MAVLink link runs, written as MAVProxy and MAVSDK users write it:
//
//   udpin:127.0.0.1:14550    listen on a UDP port; replies go to the last sender
//   udpout:127.0.0.1:14550   send to a UDP port (and read its replies); "udp:" is udpin
//   tcp:127.0.0.1:5760       connect to a TCP server (ArduPilot SITL's first port)
//   tcpin:127.0.0.1:5760     listen for one TCP client at a time
//   /dev/ttyACM0:921600      a serial port at a baud rate (termios, raw 8N1); serial:/dev/ttyS1:57600 too
//
// Reads wait at most a timeout and never block the caller longer; writes never block (a
// peer that does not keep up loses bytes, counted in dropped()).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace skyfix::mavlink {

struct Endpoint {
  enum class Kind { kUdpIn, kUdpOut, kTcp, kTcpIn, kSerial };
  Kind kind = Kind::kUdpIn;
  std::string host = "127.0.0.1";
  int port = 14550;
  std::string device;  // serial
  int baud = 57600;
};

// Throws Error naming the URL and the accepted forms.
Endpoint parse_endpoint(const std::string& url);

class Transport {
 public:
  virtual ~Transport() = default;
  // Appends what arrives within timeout_ms to `out` (nothing on a timeout). For datagram
  // transports, one datagram per call. False when the link has closed (a TCP peer hung up, a
  // serial device went away).
  virtual bool read(std::string& out, int timeout_ms) = 0;
  virtual void write(const std::string& bytes) = 0;
  // One datagram per read: a packet never continues into the next read.
  virtual bool datagrams() const = 0;
  // "udpin 127.0.0.1:14550", for the log.
  virtual std::string describe() const = 0;
  std::uint64_t dropped() const { return dropped_; }

 protected:
  std::uint64_t dropped_ = 0;
};

// Opens (binds, connects, opens the device). Throws Error naming the endpoint and what failed.
std::unique_ptr<Transport> open_transport(const Endpoint& e);

}  // namespace skyfix::mavlink
