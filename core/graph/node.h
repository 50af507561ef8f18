// Node: an instance of a plugin type, running inside a graph.
//
// Lifecycle, in this order, each call made by the executor:
//   construction (configure)  from the validated options struct and a NodeContext;
//   open()                    once, before any packet and before any source starts (every
//                             node of the graph is opened first); acquire files and devices,
//                             and do expensive set-up (map indexes, databases, models) here,
//                             not on the first packet, where a realtime run would queue and
//                             drop live data behind it;
//   produce() | process()     sources: produce() until it returns false; others: process()
//                             once per ready input set, in timestamp order; before each of
//                             these, feedback() for each packet that came on a back edge;
//   close()                   once, after the last input (end of data, or a stop request);
//                             may emit final packets; release resources here.
// Threading: the calls on one node never overlap. The replay executor makes all of them from
// one thread; the realtime executor may use a different pool thread for each call, with a
// happens-before edge between consecutive calls, so a node needs no locks of its own.
//
// Timestamps: every packet a node emits on one output must be later than the previous one
// on that output, and process() must not emit earlier than the timestamp it was given. A
// source's produce() emits packets of one timestamp per call, later than the previous call's.
// Packets that break these rules are dropped and counted (see --stats).
#pragma once

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/graph/bad_input.h"
#include "skyfix/core/graph/contract.h"
#include "skyfix/core/msg/packet.h"

namespace skyfix {

// The inputs of one process() call.
class InputSet {
 public:
  InputSet(const NodeContract* contract, std::vector<Packet>* slots) : contract_(contract), slots_(slots) {}

  Timestamp timestamp() const { return t_; }
  // The port whose packet triggered this call (for `sync` triggers, the first sync port).
  std::size_t trigger_port() const { return trigger_; }

  bool has(std::size_t port) const { return port < slots_->size() && !(*slots_)[port].empty(); }
  bool has(std::string_view port) const { return has(index(port)); }
  const Packet& operator[](std::size_t port) const { return (*slots_)[port]; }
  const Packet& packet(std::string_view port) const { return (*slots_)[index(port)]; }
  template <class T>
  const T& get(std::string_view port) const {
    return packet(port).get<T>();
  }
  template <class T>
  const T& get(std::size_t port) const {
    return (*slots_)[port].get<T>();
  }

  // Executor side.
  void reset(Timestamp t, std::size_t trigger) { t_ = t; trigger_ = trigger; }

 private:
  std::size_t index(std::string_view port) const;

  const NodeContract* contract_;
  std::vector<Packet>* slots_;
  Timestamp t_ = 0;
  std::size_t trigger_ = 0;
};

// Where a node puts what it produces. Emitted packets are delivered after the call returns.
class Outputs {
 public:
  explicit Outputs(const NodeContract* contract) : contract_(contract) {}

  void emit(std::size_t port, Packet p) { pending_.emplace_back(port, std::move(p)); }
  void emit(std::string_view port, Packet p) { emit(index(port), std::move(p)); }
  template <class T>
  void emit(std::string_view port, Timestamp t, T value) {
    emit(index(port), Packet::make(t, std::move(value)));
  }

  // Sources: a promise that nothing earlier than `t` will follow on any output, made by a
  // produce() call that emits nothing (after MediaPipe's SetNextTimestampBound). A live link
  // that stays silent makes it, so that its consumers are not held back; a later packet
  // earlier than the promise is dropped and counted.
  void promise(Timestamp t) { promised_ = std::max(promised_, t); }

  // Executor side.
  std::vector<std::pair<std::size_t, Packet>>& pending() { return pending_; }
  Timestamp take_promise() {
    const Timestamp t = promised_;
    promised_ = kTimestampMin;
    return t;
  }

 private:
  std::size_t index(std::string_view port) const;

  const NodeContract* contract_;
  std::vector<std::pair<std::size_t, Packet>> pending_;
  Timestamp promised_ = kTimestampMin;
};

class NodeRegistry;

// What a node may know about its surroundings.
struct NodeContext {
  // The node that feeds one input port: its name, type and parameters as validated (the
  // defaults of parameters not given are not in `params`).
  struct Upstream {
    std::string port, node, type;
    const ParamMap* params = nullptr;
  };

  std::string name;                       // the node's name in the config
  std::filesystem::path config_dir;       // directory of the config file that declared it
  const std::atomic<bool>* stop = nullptr;  // set when the run is asked to stop (Ctrl-C)
  // The registry the graph was built from, to run another node type in-process (InlineNode),
  // e.g. a raster map's tiles through the frames' feature extractor. May be null.
  const NodeRegistry* registry = nullptr;
  std::vector<Upstream> upstream;         // one per connected input port
  // Where the node reports a record it cannot use (bad_input.h): counted and skipped, or
  // the end of the run, by the node's on_bad_input policy. Keep the pointer; never null.
  std::shared_ptr<BadInputLog> bad_input = std::make_shared<BadInputLog>();

  bool stop_requested() const { return stop && stop->load(std::memory_order_relaxed); }
  // The node feeding `port`, or nullptr when it is unconnected (or unknown: a node built in code).
  const Upstream* upstream_of(std::string_view port) const {
    for (const auto& u : upstream)
      if (u.port == port) return &u;
    return nullptr;
  }
};

class Node {
 public:
  virtual ~Node() = default;
  virtual void open() {}
  // Sources only: emit the next packets (one timestamp); return false at end of data.
  virtual bool produce(Outputs& out) { return false; }
  // Non-sources: handle one ready input set.
  virtual void process(const InputSet& in, Outputs& out) {}
  // A packet on a feedback input (a declared back edge), handed over before the node's next
  // produce() or process() call, in arrival order. Store what it says; do not emit here.
  virtual void feedback(std::size_t port, const Packet& packet) {}
  virtual void close(Outputs& out) {}

  // Recorders only (ContractBuilder::recorder()). After every node has opened, record_port()
  // is called once for each output port of every other node of the graph: return a channel
  // number (>= 0) to be handed that port's packets, or -1. `message` is null when the port's
  // type is decided at run time. record() then gets every packet routed on those ports, after
  // the executor's checks, in routing order (the replay executor's is timestamp order); the
  // realtime executor calls it under its lock, so hand the work to a thread of your own.
  // close() follows every other node's close().
  struct RecordedPort {
    std::string node, node_type, port;
    const MessageType* message = nullptr;
  };
  virtual int record_port(const RecordedPort& port) { return -1; }
  virtual void record(int channel, const Packet& packet) {}
};

}  // namespace skyfix
