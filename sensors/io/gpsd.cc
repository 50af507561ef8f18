#include "skyfix/sensors/io/gpsd.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <variant>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

// The flat members of one JSON object: numbers, strings, booleans. Nested values are skipped.
class FlatJson {
 public:
  using Value = std::variant<double, std::string, bool>;
  explicit FlatJson(std::string_view s) : s_(s) {}

  bool parse(std::map<std::string, Value>& out) {
    ws();
    if (!eat('{')) return false;
    ws();
    if (eat('}')) return true;
    while (true) {
      ws();
      std::string key;
      if (!string(key)) return false;
      ws();
      if (!eat(':')) return false;
      ws();
      if (peek() == '"') {
        std::string v;
        if (!string(v)) return false;
        out[key] = v;
      } else if (peek() == '{' || peek() == '[') {
        if (!skip_nested()) return false;
      } else if (literal("true")) {
        out[key] = true;
      } else if (literal("false")) {
        out[key] = false;
      } else if (literal("null")) {
      } else {
        double v = 0;
        if (!number(v)) return false;
        out[key] = v;
      }
      ws();
      if (eat(',')) continue;
      return eat('}');
    }
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  bool eat(char c) {
    if (peek() != c) return false;
    ++i_;
    return true;
  }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\r' || s_[i_] == '\n')) ++i_;
  }
  bool literal(std::string_view w) {
    if (s_.substr(i_, w.size()) != w) return false;
    i_ += w.size();
    return true;
  }
  bool string(std::string& out) {
    if (!eat('"')) return false;
    while (i_ < s_.size()) {
      const char c = s_[i_++];
      if (c == '"') return true;
      if (c == '\\') {
        if (i_ >= s_.size()) return false;
        const char e = s_[i_++];
        switch (e) {
          case 'n':
            out += '\n';
            break;
          case 't':
            out += '\t';
            break;
          case 'r':
            out += '\r';
            break;
          case 'b':
            out += '\b';
            break;
          case 'f':
            out += '\f';
            break;
          case 'u':  // kept as written: gpsd's reports are ASCII
            if (i_ + 4 > s_.size()) return false;
            out += "\\u";
            out += s_.substr(i_, 4);
            i_ += 4;
            break;
          default:
            out += e;
        }
      } else {
        out += c;
      }
    }
    return false;
  }
  bool number(double& v) {
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) || s_[i_] == '-' || s_[i_] == '+' ||
                              s_[i_] == '.' || s_[i_] == 'e' || s_[i_] == 'E'))
      ++i_;
    if (i_ == start) return false;
    const std::string text(s_.substr(start, i_ - start));
    char* end = nullptr;
    v = std::strtod(text.c_str(), &end);
    return end == text.c_str() + text.size() && std::isfinite(v);
  }
  bool skip_nested() {
    int depth = 0;
    while (i_ < s_.size()) {
      const char c = peek();
      if (c == '"') {
        std::string ignored;
        if (!string(ignored)) return false;
        continue;
      }
      ++i_;
      if (c == '{' || c == '[') ++depth;
      if (c == '}' || c == ']') {
        if (--depth == 0) return true;
        if (depth < 0) return false;
      }
    }
    return false;
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

}  // namespace

std::optional<GpsdTpv> parse_gpsd_tpv(std::string_view line) {
  std::map<std::string, FlatJson::Value> m;
  if (!FlatJson(line).parse(m)) return std::nullopt;
  auto text = [&](const char* k) -> std::string {
    auto it = m.find(k);
    return it != m.end() && std::holds_alternative<std::string>(it->second) ? std::get<std::string>(it->second) : "";
  };
  auto num = [&](const char* k) -> double {
    auto it = m.find(k);
    return it != m.end() && std::holds_alternative<double>(it->second) ? std::get<double>(it->second) : NAN;
  };
  if (text("class") != "TPV") return std::nullopt;
  GpsdTpv t;
  t.device = text("device");
  const double mode = num("mode"), status = num("status");
  t.mode = std::isfinite(mode) && mode >= 0 && mode <= 3 ? static_cast<int>(mode) : 0;
  t.status = std::isfinite(status) && status >= 0 && status < 100 ? static_cast<int>(status) : 0;
  if (auto when = parse_iso8601_utc(text("time"))) t.time = *when;
  t.lat_deg = num("lat");
  t.lon_deg = num("lon");
  t.alt_hae_m = num("altHAE");
  t.alt_msl_m = num("altMSL");
  if (std::isnan(t.alt_msl_m)) t.alt_msl_m = num("alt");
  t.eph_m = num("eph");
  t.epv_m = num("epv");
  t.epx_m = num("epx");
  t.epy_m = num("epy");
  t.speed_mps = num("speed");
  t.track_deg = num("track");
  t.climb_mps = num("climb");
  if (!(std::abs(t.lat_deg) <= 90) || !(std::abs(t.lon_deg) <= 180)) t.lat_deg = t.lon_deg = NAN;
  return t;
}

GpsdClient::GpsdClient(const std::string& host, int port) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res); rc != 0)
    throw Error("gpsd at " + where + ": cannot resolve the host: " + gai_strerror(rc));
  std::string why = "no address";
  for (addrinfo* a = res; a; a = a->ai_next) {
    fd_ = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd_ < 0) continue;
    if (::connect(fd_, a->ai_addr, a->ai_addrlen) == 0) break;
    why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
  }
  freeaddrinfo(res);
  if (fd_ < 0)
    throw Error("gpsd at " + where + ": cannot connect (" + why +
                "); is gpsd running? (gpsd -N -n DEVICE; its default port is 2947)");
  const std::string watch = "?WATCH={\"enable\":true,\"json\":true};\n";
  if (::send(fd_, watch.data(), watch.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(watch.size()))
    throw Error("gpsd at " + where + ": cannot send the WATCH request: " + std::strerror(errno));
}

GpsdClient::~GpsdClient() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::string> GpsdClient::read_line(int timeout_ms) {
  while (true) {
    if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (buffer_.size() > (1u << 20)) buffer_.clear();  // no newline in 1 MiB: not gpsd
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, timeout_ms);
    if (rc == 0) return std::string();
    if (rc < 0) {
      if (errno == EINTR) return std::string();
      throw Error(std::string("gpsd: poll failed: ") + std::strerror(errno));
    }
    char chunk[4096];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n == 0) return std::nullopt;
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) return std::string();
      throw Error(std::string("gpsd: read failed: ") + std::strerror(errno));
    }
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

}  // namespace skyfix
