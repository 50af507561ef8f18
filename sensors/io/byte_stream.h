// Where a text stream goes: a file, UDP datagrams, clients of a TCP server, or a
// pseudo-terminal that a serial-port consumer (gpsd, an autopilot's GPS driver) opens.
//
//   auto out = open_byte_stream({"udp", "", "127.0.0.1", 10110});
//   out->write("$GPGGA,...*hh\r\n");
//
// Writes never block the graph: a TCP client or pty reader that does not keep up loses data
// (counted in dropped()), a closed TCP client is forgotten, new clients are accepted on each
// write.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace skyfix {

struct ByteStreamOptions {
  std::string kind = "file";       // file, udp, tcp, pty
  std::filesystem::path path;      // file: the file; pty: a symlink to the slave (optional)
  std::string host = "127.0.0.1";  // udp: destination; tcp: address to listen on
  int port = 10110;                // udp: destination port; tcp: listening port (0: any, see describe())
};

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  virtual void write(const std::string& bytes) = 0;
  // Where it goes, for the log: "file out.nmea", "pty /dev/pts/3", "tcp 127.0.0.1:10110".
  virtual std::string describe() const = 0;
  std::uint64_t dropped() const { return dropped_; }

 protected:
  std::uint64_t dropped_ = 0;
};

// Throws Error naming the destination and what failed.
std::unique_ptr<ByteStream> open_byte_stream(const ByteStreamOptions& o);

}  // namespace skyfix
