#include "skyfix/sensors/io/mavlink_transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/udp.h"

namespace skyfix::mavlink {
namespace {

std::string err() { return std::strerror(errno); }

const char* kForms =
    "udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or /dev/ttyX:BAUD (e.g. udpin:127.0.0.1:14550, "
    "/dev/ttyACM0:921600)";

int to_int(const std::string& s, const std::string& url, const char* what) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v <= 0 || v > 10'000'000)
    throw Error("MAVLink link '" + url + "': '" + s + "' is not a " + what + " (the forms: " + kForms + ")");
  return static_cast<int>(v);
}

speed_t baud_constant(int baud, const std::string& url) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
  }
  throw Error("MAVLink link '" + url + "': baud rate " + std::to_string(baud) +
              " is not one termios sets (9600 ... 115200, 230400, 460800, 500000, 921600, 1000000, 1500000, 2000000)");
}

sockaddr_in ipv4(const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw Error("'" + host + "' is not an IPv4 address (write it as 127.0.0.1)");
  return a;
}

// Waits for fd to be readable; true when it is.
bool wait_readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR));
}

// Reads what a stream fd has; false at its end.
bool read_stream(int fd, std::string& out) {
  char buf[4096];
  const ssize_t n = ::read(fd, buf, sizeof buf);
  if (n > 0) {
    out.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  return n < 0 && (errno == EAGAIN || errno == EINTR);
}

// Writes without blocking; returns the bytes not written.
std::size_t write_stream(int fd, const std::string& bytes, bool socket) {
  const ssize_t n = socket ? ::send(fd, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL)
                           : ::write(fd, bytes.data(), bytes.size());
  return n < 0 ? bytes.size() : bytes.size() - static_cast<std::size_t>(n);
}

class UdpTransport final : public Transport {
 public:
  explicit UdpTransport(const Endpoint& e) : in_(e.kind == Endpoint::Kind::kUdpIn) {
    where_ = std::string(in_ ? "udpin " : "udpout ") + e.host + ":" + std::to_string(e.port);
    if (in_) sock_.bind(e.host, e.port);
    else sock_.connect(e.host, e.port);
  }
  bool read(std::string& out, int timeout_ms) override {
    if (auto d = sock_.receive(timeout_ms)) out += *d;
    return true;
  }
  void write(const std::string& bytes) override {
    if (in_) {
      if (!sock_.reply(bytes)) ++dropped_;  // nobody has spoken to us yet
    } else {
      sock_.send(bytes);
    }
  }
  bool datagrams() const override { return true; }
  std::string describe() const override { return where_; }

 private:
  bool in_;
  UdpSocket sock_;
  std::string where_;
};

// A byte stream on one file descriptor (a TCP connection, a serial device), owned.
class StreamFd : public Transport {
 public:
  ~StreamFd() override {
    if (fd_ >= 0) ::close(fd_);
  }
  bool read(std::string& out, int timeout_ms) override {
    if (!wait_readable(fd_, timeout_ms)) return true;
    return read_stream(fd_, out);
  }
  void write(const std::string& bytes) override {
    if (write_stream(fd_, bytes, socket_) > 0) ++dropped_;
  }
  bool datagrams() const override { return false; }
  std::string describe() const override { return where_; }

 protected:
  StreamFd(std::string where, bool socket) : where_(std::move(where)), socket_(socket) {}
  int fd_ = -1;
  std::string where_;

 private:
  bool socket_;
};

class TcpClient final : public StreamFd {
 public:
  explicit TcpClient(const Endpoint& e) : StreamFd("tcp " + e.host + ":" + std::to_string(e.port), true) {
    const sockaddr_in a = ipv4(e.host, e.port);
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) throw Error("MAVLink " + where_ + ": socket: " + err());
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
      throw Error("MAVLink " + where_ + ": cannot connect: " + err() + " (is the autopilot or SITL listening?)");
    const int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
};

class TcpServer final : public Transport {
 public:
  explicit TcpServer(const Endpoint& e) : where_("tcpin " + e.host + ":" + std::to_string(e.port)) {
    const sockaddr_in a = ipv4(e.host, e.port);
    listen_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    const int one = 1;
    ::setsockopt(listen_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (listen_ < 0 || ::bind(listen_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(listen_, 1) != 0)
      throw Error("MAVLink " + where_ + ": cannot listen: " + err() + " (is the port taken?)");
  }
  ~TcpServer() override {
    if (client_ >= 0) ::close(client_);
    ::close(listen_);
  }
  // The client is accepted and let go by the reading thread; a writer on another thread sees it
  // through the atomic (Link serializes the writers).
  bool read(std::string& out, int timeout_ms) override {
    const int c = client_.load();
    if (c < 0) {
      if (wait_readable(listen_, timeout_ms)) client_.store(::accept(listen_, nullptr, nullptr));
      return true;
    }
    if (!wait_readable(c, timeout_ms)) return true;
    if (!read_stream(c, out)) {  // the client left: wait for the next one
      client_.store(-1);
      ::close(c);
    }
    return true;
  }
  void write(const std::string& bytes) override {
    const int c = client_.load();
    if (c < 0 || write_stream(c, bytes, true) > 0) ++dropped_;
  }
  bool datagrams() const override { return false; }
  std::string describe() const override { return where_; }

 private:
  int listen_ = -1;
  std::atomic<int> client_{-1};
  std::string where_;
};

class SerialPort final : public StreamFd {
 public:
  SerialPort(const Endpoint& e, const std::string& url)
      : StreamFd("serial " + e.device + " at " + std::to_string(e.baud) + " baud", false) {
    const speed_t speed = baud_constant(e.baud, url);
    fd_ = ::open(e.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd_ < 0) throw Error("MAVLink serial " + e.device + ": cannot open: " + err() + " (is it plugged in, and are you in group dialout?)");
    termios t{};
    if (::tcgetattr(fd_, &t) != 0) throw Error("MAVLink serial " + e.device + ": not a terminal device: " + err());
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB);
    ::cfsetispeed(&t, speed);
    ::cfsetospeed(&t, speed);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (::tcsetattr(fd_, TCSANOW, &t) != 0)
      throw Error("MAVLink serial " + e.device + ": cannot set " + std::to_string(e.baud) + " baud raw 8N1: " + err());
  }
};

}  // namespace

Endpoint parse_endpoint(const std::string& url) {
  Endpoint e;
  std::string rest = url;
  auto take_prefix = [&rest](const char* p) {
    const std::size_t n = std::strlen(p);
    if (rest.compare(0, n, p) != 0) return false;
    rest = rest.substr(n);
    return true;
  };
  if (take_prefix("serial:") || (!rest.empty() && rest[0] == '/')) {
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string::npos)
      throw Error("MAVLink link '" + url + "': a serial port needs its baud rate, as /dev/ttyACM0:921600");
    e.kind = Endpoint::Kind::kSerial;
    e.device = rest.substr(0, colon);
    e.baud = to_int(rest.substr(colon + 1), url, "baud rate");
    return e;
  }
  if (take_prefix("udpin:") || take_prefix("udp:")) e.kind = Endpoint::Kind::kUdpIn;
  else if (take_prefix("udpout:")) e.kind = Endpoint::Kind::kUdpOut;
  else if (take_prefix("tcpin:")) e.kind = Endpoint::Kind::kTcpIn;
  else if (take_prefix("tcp:")) e.kind = Endpoint::Kind::kTcp;
  else throw Error("MAVLink link '" + url + "' is not one of " + kForms);
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos) throw Error("MAVLink link '" + url + "' needs HOST:PORT (the forms: " + kForms + ")");
  e.host = rest.substr(0, colon);
  if (e.host.empty()) e.host = "0.0.0.0";  // "udpin::14550": every interface
  e.port = to_int(rest.substr(colon + 1), url, "port");
  if (e.port > 65535) throw Error("MAVLink link '" + url + "': port " + std::to_string(e.port) + " is above 65535");
  return e;
}

std::unique_ptr<Transport> open_transport(const Endpoint& e) {
  switch (e.kind) {
    case Endpoint::Kind::kUdpIn:
    case Endpoint::Kind::kUdpOut: return std::make_unique<UdpTransport>(e);
    case Endpoint::Kind::kTcp: return std::make_unique<TcpClient>(e);
    case Endpoint::Kind::kTcpIn: return std::make_unique<TcpServer>(e);
    case Endpoint::Kind::kSerial: return std::make_unique<SerialPort>(e, e.device + ":" + std::to_string(e.baud));
  }
  throw Error("unknown MAVLink endpoint kind");
}

}  // namespace skyfix::mavlink
