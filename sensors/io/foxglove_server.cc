#include "skyfix/sensors/io/foxglove_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <openssl/evp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <deque>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/json_writer.h"
#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"

namespace skyfix {

namespace {
constexpr std::size_t kMaxHandshake = 16 << 10;    // bytes of HTTP request
constexpr std::size_t kMaxClientMessage = 1 << 20;  // bytes of one message from a client
constexpr const char* kSubprotocol = "foxglove.websocket.v1";

std::string websocket_accept(const std::string& key) {
  const std::string in = key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(in.data(), in.size(), digest, &n, EVP_sha1(), nullptr);
  return base64_encode(std::string_view(reinterpret_cast<const char*>(digest), n));
}

bool is_loopback(const std::string& host) { return host == "127.0.0.1" || host == "localhost" || host.rfind("127.", 0) == 0; }

void put_le(std::string& s, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}
}  // namespace

struct FoxgloveServer::Client {
  int fd = -1;
  std::string peer;
  bool open = false;        // handshake done
  std::string in;           // bytes read, not yet parsed
  std::string message;      // a fragmented message's parts so far
  int message_opcode = 0;
  std::deque<std::string> out;  // frames waiting to be sent
  std::size_t out_bytes = 0, out_offset = 0;  // bytes queued; sent of out.front()
  std::map<std::uint32_t, int> subscriptions;  // subscription id -> channel
  bool closing = false;     // a close frame was sent: close once it is out
};

FoxgloveServer::FoxgloveServer(const FoxgloveServerOptions& o) : o_(o) {
  if (!is_loopback(o.host) && !o.allow_remote)
    throw Error("foxglove_server: host '" + o.host +
                "' is not a loopback address; the server would be reachable from the network. Set allow_remote = "
                "true to serve it there (there is no authentication), or use 127.0.0.1");
  const std::string host = o.host == "localhost" ? "127.0.0.1" : o.host;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(o.port));
  if (::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw Error("foxglove_server: host '" + o.host + "' is not an IPv4 address (e.g. 127.0.0.1, or 0.0.0.0 for all)");
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (listen_fd_ < 0 || ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0 || ::listen(listen_fd_, 16) < 0) {
    const std::string why = std::strerror(errno);
    if (listen_fd_ >= 0) ::close(listen_fd_);
    throw Error("foxglove_server: cannot listen on " + o.host + ":" + std::to_string(o.port) + ": " + why +
                " (another server on that port? choose another with port = N, or 0 for any)");
  }
  socklen_t len = sizeof a;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  thread_ = std::thread([this] { loop(); });
  SKYFIX_LOG_INFO("foxglove_server: ws://{}:{} (Foxglove: Open connection, Foxglove WebSocket)", o.host, port_);
}

FoxgloveServer::~FoxgloveServer() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
  for (auto& c : clients_) ::close(c->fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void FoxgloveServer::wake() {
  const std::uint64_t one = 1;
  if (wake_fd_ >= 0) (void)!::write(wake_fd_, &one, sizeof one);
}

std::size_t FoxgloveServer::clients() const {
  std::lock_guard<std::mutex> lock(m_);
  std::size_t n = 0;
  for (const auto& c : clients_) n += c->open ? 1 : 0;
  return n;
}

std::string FoxgloveServer::advertise_json(const std::vector<std::pair<int, const Channel*>>& channels) const {
  JsonWriter j;
  j.begin_object().field("op", "advertise").key("channels").begin_array();
  for (const auto& [id, c] : channels)
    j.begin_object()
        .field("id", id)
        .field("topic", c->topic)
        .field("encoding", "json")
        .field("schemaName", c->schema_name)
        .field("schema", c->schema)
        .field("schemaEncoding", "jsonschema")
        .end_object();
  return j.end_array().end_object().take();
}

void FoxgloveServer::advertise(int id, const std::string& topic, const std::string& schema_name, const std::string& schema) {
  {
    std::lock_guard<std::mutex> lock(m_);
    auto& c = channels_[id];
    c = {topic, schema_name, schema};
    const std::string msg = advertise_json({{id, &c}});
    for (auto& cl : clients_)
      if (cl->open && !cl->closing) send_frame(*cl, 1, msg);
  }
  wake();
}

void FoxgloveServer::publish(int channel, Timestamp t, const std::string& json) {
  bool any = false;
  {
    std::lock_guard<std::mutex> lock(m_);
    for (auto& c : clients_) {
      if (!c->open || c->closing) continue;
      for (const auto& [sub, ch] : c->subscriptions) {
        if (ch != channel) continue;
        std::string payload;
        payload.reserve(13 + json.size());
        payload += '\x01';
        put_le(payload, sub, 4);
        put_le(payload, static_cast<std::uint64_t>(std::max<Timestamp>(0, t)), 8);
        payload += json;
        // A client that does not keep up loses its oldest messages, never the newest.
        // (The front may be half sent, and text frames are the protocol's own: only whole
        // message frames after the front go.)
        for (std::size_t k = 1; k < c->out.size() && c->out_bytes + payload.size() > o_.client_queue_bytes;) {
          if (static_cast<unsigned char>(c->out[k][0]) != 0x82) {
            ++k;
            continue;
          }
          c->out_bytes -= c->out[k].size();
          c->out.erase(c->out.begin() + static_cast<std::ptrdiff_t>(k));
          ++dropped_;
        }
        send_frame(*c, 2, payload);
        any = true;
      }
    }
  }
  if (any) wake();
}

void FoxgloveServer::send_frame(Client& c, int opcode, const std::string& payload) {
  std::string f;
  f.reserve(payload.size() + 10);
  f += static_cast<char>(0x80 | opcode);
  if (payload.size() < 126) {
    f += static_cast<char>(payload.size());
  } else if (payload.size() < 65536) {
    f += static_cast<char>(126);
    f += static_cast<char>(payload.size() >> 8);
    f += static_cast<char>(payload.size() & 0xff);
  } else {
    f += static_cast<char>(127);
    for (int i = 7; i >= 0; --i) f += static_cast<char>((static_cast<std::uint64_t>(payload.size()) >> (8 * i)) & 0xff);
  }
  f += payload;
  c.out_bytes += f.size();
  c.out.push_back(std::move(f));
}

void FoxgloveServer::send_status(Client& c, int level, const std::string& message) {
  JsonWriter j;
  j.begin_object().field("op", "status").field("level", level).field("message", message).end_object();
  send_frame(c, 1, j.str());
}

void FoxgloveServer::accept_client() {
  while (true) {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    auto c = std::make_unique<Client>();
    c->fd = fd;
    char ip[INET_ADDRSTRLEN] = "?";
    ::inet_ntop(AF_INET, &a.sin_addr, ip, sizeof ip);
    c->peer = std::string(ip) + ":" + std::to_string(ntohs(a.sin_port));
    std::lock_guard<std::mutex> lock(m_);
    clients_.push_back(std::move(c));
  }
}

bool FoxgloveServer::handshake(Client& c) {
  const auto end = c.in.find("\r\n\r\n");
  if (end == std::string::npos) return c.in.size() <= kMaxHandshake;
  const std::vector<std::string> lines = split(c.in.substr(0, end), '\n');
  c.in.erase(0, end + 4);
  std::map<std::string, std::string> headers;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto colon = lines[i].find(':');
    if (colon != std::string::npos) headers[to_lower(trim(lines[i].substr(0, colon)))] = trim(lines[i].substr(colon + 1));
  }
  const bool get = !lines.empty() && lines[0].rfind("GET ", 0) == 0;
  const std::string key = headers["sec-websocket-key"];
  if (!get || to_lower(headers["upgrade"]) != "websocket" || key.empty()) {
    const std::string body = "this is a Foxglove WebSocket server (" + std::string(kSubprotocol) +
                             "): connect with Foxglove, Open connection, Foxglove WebSocket\n";
    c.out.push_back("HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain\r\nContent-Length: " +
                    std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body);
    c.closing = true;
    ++refused_;
    return true;
  }
  std::string response = "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: " +
                         websocket_accept(key) + "\r\n";
  const std::string protocols = headers["sec-websocket-protocol"];
  if (protocols.find(kSubprotocol) != std::string::npos) response += "Sec-WebSocket-Protocol: " + std::string(kSubprotocol) + "\r\n";
  c.out.push_back(response + "\r\n");
  c.open = true;
  JsonWriter info;
  info.begin_object()
      .field("op", "serverInfo")
      .field("name", o_.name)
      .key("capabilities").begin_array().end_array()
      .key("supportedEncodings").begin_array().end_array()
      .key("metadata").begin_object().end_object()
      .field("sessionId", std::to_string(::getpid()) + "-" + std::to_string(port_))
      .end_object();
  send_frame(c, 1, info.str());
  std::vector<std::pair<int, const Channel*>> all;
  for (const auto& [id, ch] : channels_) all.push_back({id, &ch});
  send_frame(c, 1, advertise_json(all));
  SKYFIX_LOG_INFO("foxglove_server: client {} connected", c.peer);
  return true;
}

void FoxgloveServer::on_text(Client& c, const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    send_status(c, 2, "not a JSON operation: expected {\"op\": ...}");
    return;
  }
  const std::string op = j["op"].get<std::string>();
  if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
    for (const auto& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
          !s["channelId"].is_number_integer()) {
        send_status(c, 2, "subscribe: each subscription needs an unsigned id and a channelId");
        continue;
      }
      const int ch = s["channelId"].get<int>();
      if (!channels_.count(ch)) {
        send_status(c, 1, "subscribe: no channel " + std::to_string(ch));
        continue;
      }
      c.subscriptions[s["id"].get<std::uint32_t>()] = ch;
    }
  } else if (op == "unsubscribe" && j.contains("subscriptionIds") && j["subscriptionIds"].is_array()) {
    for (const auto& id : j["subscriptionIds"])
      if (id.is_number_unsigned()) c.subscriptions.erase(id.get<std::uint32_t>());
  } else {
    send_status(c, 1, "operation '" + op + "' is not supported by this server (it offers subscribe and unsubscribe)");
  }
}

bool FoxgloveServer::frames(Client& c) {
  while (c.in.size() >= 2) {
    const auto b0 = static_cast<unsigned char>(c.in[0]), b1 = static_cast<unsigned char>(c.in[1]);
    const bool fin = b0 & 0x80, masked = b1 & 0x80;
    const int opcode = b0 & 0x0f;
    std::uint64_t len = b1 & 0x7f;
    std::size_t at = 2;
    if (len == 126 || len == 127) {
      const std::size_t n = len == 126 ? 2 : 8;
      if (c.in.size() < at + n) return true;
      len = 0;
      for (std::size_t i = 0; i < n; ++i) len = len << 8 | static_cast<unsigned char>(c.in[at + i]);
      at += n;
    }
    if (!masked || (b0 & 0x70) || len > kMaxClientMessage || c.message.size() + len > kMaxClientMessage) {
      ++refused_;
      SKYFIX_LOG_WARN("foxglove_server: client {} sent {} frame; disconnected", c.peer,
                      !masked ? "an unmasked" : (b0 & 0x70) ? "a reserved-bit" : "a too large");
      return false;
    }
    if (c.in.size() < at + 4 + len) return true;
    const char* mask = c.in.data() + at;
    std::string payload = c.in.substr(at + 4, len);
    for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<char>(payload[i] ^ mask[i % 4]);
    c.in.erase(0, at + 4 + len);
    if (opcode == 8) {  // close: answer and go
      send_frame(c, 8, payload.substr(0, 2));
      c.closing = true;
      return true;
    }
    if (opcode == 9) {
      send_frame(c, 10, payload);
      continue;
    }
    if (opcode == 10) continue;
    if (opcode == 0 && c.message_opcode == 0) {
      ++refused_;
      return false;  // a continuation of nothing
    }
    if (opcode != 0) {
      if (opcode != 1 && opcode != 2) {
        ++refused_;
        return false;
      }
      c.message_opcode = opcode;
      c.message.clear();
    }
    c.message += payload;
    if (!fin) continue;
    if (c.message_opcode == 1) on_text(c, c.message);
    else send_status(c, 1, "binary client messages (publishing, service calls) are not supported by this server");
    c.message.clear();
    c.message_opcode = 0;
  }
  return true;
}

bool FoxgloveServer::read_client(Client& c) {
  char buf[65536];
  while (true) {
    const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
    if (n == 0) return false;
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      if (errno == EINTR) continue;
      return false;
    }
    c.in.append(buf, static_cast<std::size_t>(n));
    if (c.in.size() > kMaxHandshake + 2 * kMaxClientMessage) return false;
  }
  std::lock_guard<std::mutex> lock(m_);
  if (!c.open && !c.closing && !handshake(c)) {
    ++refused_;
    return false;
  }
  return !c.open || c.closing || frames(c);
}

void FoxgloveServer::loop() {
  std::vector<pollfd> fds;
  while (!stop_) {
    fds.clear();
    fds.push_back({listen_fd_, POLLIN, 0});
    fds.push_back({wake_fd_, POLLIN, 0});
    {
      std::lock_guard<std::mutex> lock(m_);
      for (auto& c : clients_) fds.push_back({c->fd, static_cast<short>(POLLIN | (c->out.empty() ? 0 : POLLOUT)), 0});
    }
    if (::poll(fds.data(), fds.size(), 200) < 0 && errno != EINTR) break;
    if (fds[1].revents & POLLIN) {
      std::uint64_t v;
      (void)!::read(wake_fd_, &v, sizeof v);
    }
    if (fds[0].revents & POLLIN) accept_client();
    std::vector<Client*> gone;
    for (std::size_t k = 2; k < fds.size(); ++k) {
      Client* c = nullptr;
      {
        std::lock_guard<std::mutex> lock(m_);
        for (auto& cl : clients_)
          if (cl->fd == fds[k].fd) c = cl.get();
      }
      if (!c) continue;
      if ((fds[k].revents & (POLLIN | POLLHUP | POLLERR)) && !read_client(*c)) {
        gone.push_back(c);
        continue;
      }
    }
    // Send what is queued, as far as each socket takes it.
    std::lock_guard<std::mutex> lock(m_);
    for (auto& c : clients_) {
      if (std::find(gone.begin(), gone.end(), c.get()) != gone.end()) continue;
      while (!c->out.empty()) {
        const std::string& f = c->out.front();
        const ssize_t n = ::send(c->fd, f.data() + c->out_offset, f.size() - c->out_offset, MSG_NOSIGNAL);
        if (n < 0) {
          if (errno != EAGAIN && errno != EWOULDBLOCK) gone.push_back(c.get());
          break;
        }
        c->out_offset += static_cast<std::size_t>(n);
        if (c->out_offset < f.size()) break;
        c->out_bytes -= f.size();
        c->out_offset = 0;
        c->out.pop_front();
      }
      if (c->closing && c->out.empty()) gone.push_back(c.get());
    }
    for (Client* g : gone) {
      for (auto it = clients_.begin(); it != clients_.end(); ++it)
        if (it->get() == g) {
          if (g->open) SKYFIX_LOG_INFO("foxglove_server: client {} disconnected", g->peer);
          ::close(g->fd);
          clients_.erase(it);
          break;
        }
    }
  }
}

}  // namespace skyfix
