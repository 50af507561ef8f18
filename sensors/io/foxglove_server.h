// A Foxglove WebSocket server (the "foxglove.websocket.v1" subprotocol,
// https://github.com/foxglove/ws-protocol), written here from the protocol's specification and
// RFC 6455: Foxglove connects to a running pipeline and subscribes to its topics.
//
//   FoxgloveServer s({});                    // 127.0.0.1:8765; a remote address needs allow_remote
//   s.advertise(0, "/map/fix/fix", "foxglove.LocationFix", schema);
//   s.publish(0, t_ns, json);                // to every client subscribed to channel 0
//
// One thread serves every client with poll(). Publishing never blocks: a client that does not
// keep up loses its oldest messages (counted in dropped()). A client that sends garbage gets a
// status message (bad JSON, an unknown operation or channel) or is disconnected (a broken
// WebSocket frame, an oversized message, a bad handshake); the server and the others go on.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "skyfix/core/base/time.h"

namespace skyfix {

struct FoxgloveServerOptions {
  std::string host = "127.0.0.1";  // the address to listen on; other than loopback needs allow_remote
  int port = 8765;                 // 0: any free port (port() says which)
  bool allow_remote = false;
  std::string name = "skyfix";     // shown by Foxglove
  std::size_t client_queue_bytes = 32u << 20;  // per client, waiting to be sent
};

class FoxgloveServer {
 public:
  // Binds and starts serving. Throws Error for a non-loopback host without allow_remote, or
  // when the address cannot be bound (with what to do).
  explicit FoxgloveServer(const FoxgloveServerOptions& o);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  int port() const { return port_; }
  // A channel of JSON messages with a JSON Schema: announced to the clients connected now and
  // to every later one.
  void advertise(int id, const std::string& topic, const std::string& schema_name, const std::string& schema);
  void publish(int channel, Timestamp t, const std::string& json);

  std::size_t clients() const;
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t refused() const { return refused_; }  // connections closed for a protocol error

 private:
  struct Client;
  struct Channel {
    std::string topic, schema_name, schema;
  };
  void loop();
  void accept_client();
  bool read_client(Client& c);     // false: close it
  bool handshake(Client& c);       // false: close it
  bool frames(Client& c);          // false: close it
  void on_text(Client& c, const std::string& text);
  void send_frame(Client& c, int opcode, const std::string& payload);
  void send_status(Client& c, int level, const std::string& message);
  std::string advertise_json(const std::vector<std::pair<int, const Channel*>>& channels) const;
  void wake();

  FoxgloveServerOptions o_;
  int listen_fd_ = -1, wake_fd_ = -1, port_ = 0;
  mutable std::mutex m_;
  std::map<int, Channel> channels_;
  std::vector<std::unique_ptr<Client>> clients_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0}, refused_{0};
  std::thread thread_;
};

}  // namespace skyfix
