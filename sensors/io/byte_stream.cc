#include "skyfix/sensors/io/byte_stream.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/udp.h"

namespace skyfix {
namespace {

std::string err() { return std::strerror(errno); }

class FileStream final : public ByteStream {
 public:
  explicit FileStream(const std::filesystem::path& p) : path_(p) {
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    out_.open(p, std::ios::binary);
    if (!out_) throw Error("cannot write '" + p.string() + "'");
  }
  void write(const std::string& b) override {
    out_ << b;
    out_.flush();  // a consumer may tail the file
  }
  std::string describe() const override { return "file " + path_.string(); }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

class UdpStream final : public ByteStream {
 public:
  UdpStream(const std::string& host, int port) : where_(host + ":" + std::to_string(port)) { s_.connect(host, port); }
  void write(const std::string& b) override {
    try {
      s_.send(b);
    } catch (const Error&) {
      ++dropped_;  // nobody listening yet (ECONNREFUSED on loopback)
    }
  }
  std::string describe() const override { return "udp " + where_; }

 private:
  UdpSocket s_;
  std::string where_;
};

class TcpServerStream final : public ByteStream {
 public:
  TcpServerStream(const std::string& host, int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw Error("tcp: socket: " + err());
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) throw Error("tcp: bad listen address '" + host + "'");
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0 || ::listen(fd_, 8) < 0)
      throw Error("tcp: cannot listen on " + host + ":" + std::to_string(port) + ": " + err());
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    where_ = host + ":" + std::to_string(ntohs(a.sin_port));
  }
  ~TcpServerStream() override {
    for (int c : clients_) ::close(c);
    if (fd_ >= 0) ::close(fd_);
  }
  void write(const std::string& b) override {
    for (int c; (c = ::accept4(fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC)) >= 0;) clients_.push_back(c);
    for (std::size_t i = 0; i < clients_.size();) {
      const ssize_t n = ::send(clients_[i], b.data(), b.size(), MSG_NOSIGNAL);
      if (n == static_cast<ssize_t>(b.size())) {
        ++i;
      } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        ++dropped_, ++i;
      } else {
        ::close(clients_[i]);
        clients_.erase(clients_.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
  }
  std::string describe() const override { return "tcp server " + where_; }

 private:
  int fd_ = -1;
  std::vector<int> clients_;
  std::string where_;
};

class PtyStream final : public ByteStream {
 public:
  explicit PtyStream(const std::filesystem::path& link) : link_(link) {
    fd_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0 || ::grantpt(fd_) < 0 || ::unlockpt(fd_) < 0) throw Error("pty: cannot open a pseudo-terminal: " + err());
    slave_ = ::ptsname(fd_);
    termios t{};
    if (::tcgetattr(fd_, &t) == 0) {
      ::cfmakeraw(&t);
      ::tcsetattr(fd_, TCSANOW, &t);
    }
    if (!link_.empty()) {
      std::error_code ec;
      std::filesystem::remove(link_, ec);
      std::filesystem::create_symlink(slave_, link_, ec);
      if (ec) throw Error("pty: cannot link " + link_.string() + " -> " + slave_ + ": " + ec.message());
    }
  }
  ~PtyStream() override {
    if (!link_.empty()) {
      std::error_code ec;
      std::filesystem::remove(link_, ec);
    }
    if (fd_ >= 0) ::close(fd_);
  }
  void write(const std::string& b) override {
    if (::write(fd_, b.data(), b.size()) != static_cast<ssize_t>(b.size())) ++dropped_;
  }
  std::string describe() const override { return "pty " + slave_ + (link_.empty() ? "" : " (" + link_.string() + ")"); }

 private:
  int fd_ = -1;
  std::string slave_;
  std::filesystem::path link_;
};

}  // namespace

std::unique_ptr<ByteStream> open_byte_stream(const ByteStreamOptions& o) {
  if (o.kind == "file") {
    if (o.path.empty()) throw Error("destination \"file\" needs a path");
    return std::make_unique<FileStream>(o.path);
  }
  if (o.kind == "udp") return std::make_unique<UdpStream>(o.host, o.port);
  if (o.kind == "tcp") return std::make_unique<TcpServerStream>(o.host, o.port);
  if (o.kind == "pty") return std::make_unique<PtyStream>(o.path);
  throw Error("unknown destination '" + o.kind + "' (file, udp, tcp, pty)");
}

}  // namespace skyfix
