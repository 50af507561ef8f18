// InputState: the input queues of one node and the rule that decides when it may run.
//
// Every input port has a queue and a timestamp *bound*: the promise that no packet earlier
// than the bound will arrive on that port. Bounds advance when packets arrive (a stream's
// timestamps strictly increase) and when the upstream node reports progress without emitting
// (a source's next timestamp, a filter that dropped its input, a stream that ended). Because
// the engine advances bounds itself, a silent node never stalls its consumers.
//
// next() forms the next input set, in timestamp order, when it is certain to be complete:
//   - the trigger (the earliest packet on an `any` or `sync` port) is settled when every
//     trigger port's bound has passed it, so nothing earlier can still arrive; with a sync
//     tolerance, when every sync port's bound has passed the end of the window after it, and
//     the set is each sync port's first packet in that window, stamped with the trigger's time;
//   - `latest` ports must have their bound past the trigger;
//   - `interpolate` ports need a sample at or after the trigger, or an ended stream.
// Both executors use this class; the realtime executor calls it under its lock.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "skyfix/core/graph/contract.h"
#include "skyfix/core/msg/packet.h"

namespace skyfix {

struct PortCounters {
  std::uint64_t received = 0;
  std::uint64_t dropped_queue_full = 0;   // realtime drop_oldest
  std::uint64_t dropped_sync_incomplete = 0;  // sync timestamp missing on another port
  std::uint64_t interpolate_missing = 0;  // no sample on one side of the trigger
  std::size_t high_water = 0;             // the most packets this queue ever held
};

class InputState {
 public:
  enum class Status { kReady, kWait, kDone };

  InputState() = default;
  // sync_tolerance: sync ports pair packets up to this far apart (ns; 0: equal timestamps).
  InputState(const NodeContract& contract, const std::vector<bool>& connected, Timestamp sync_tolerance = 0);

  // Queues p on `port` (p.timestamp() must be >= the port's bound) and raises the bound past it.
  void push(std::size_t port, Packet p);
  // Raises the bound of `port` (never lowers it). Returns true when it moved.
  bool raise_bound(std::size_t port, Timestamp bound);

  // Fills `slots` (one per input port) and sets `t`/`trigger` when a set is ready.
  Status next(std::vector<Packet>& slots, Timestamp& t, std::size_t& trigger);

  // No trigger set earlier than this can ever become ready.
  Timestamp output_bound() const;

  std::size_t queued(std::size_t port) const { return ports_[port].queue.size(); }
  // Removes the oldest packet of `port` (drop_oldest policy); counts it.
  void drop_oldest(std::size_t port);
  // Makes room on `port` for one more packet under a bound of `capacity` (the realtime
  // executor's drop_oldest policy), and returns how many packets were lost:
  //   - a lossless port keeps everything (it may grow past capacity);
  //   - a sampled port (latest, interpolate) first discards the samples no trigger can still
  //     use: only the samples either side of each pending trigger time, and those from the
  //     trigger ports' bound on, are needed. If it is still full, the oldest sample after the
  //     bound that no pending trigger needs is dropped; pending triggers keep their exact values;
  //   - any other port drops its oldest packet.
  std::size_t make_room(std::size_t port, std::size_t capacity);
  const PortCounters& counters(std::size_t port) const { return ports_[port].counters; }
  std::size_t size() const { return ports_.size(); }

 private:
  struct Port {
    std::deque<Packet> queue;
    Timestamp bound = kTimestampMin;
    InputPolicy policy = InputPolicy::kAny;
    bool connected = false;
    bool lossless = false;
    PortCounters counters;
  };
  Packet sample_latest(Port& p, Timestamp t);
  Packet sample_interpolated(Port& p, Timestamp t);
  std::size_t prune_samples(Port& p, std::size_t capacity);

  std::vector<Port> ports_;
  Timestamp window_end(Timestamp t) const { return t + sync_tolerance_; }

  std::vector<std::size_t> triggers_;  // connected any/sync ports
  bool has_sync_ = false;
  Timestamp sync_tolerance_ = 0;
};

}  // namespace skyfix
