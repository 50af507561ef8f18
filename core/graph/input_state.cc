#include "skyfix/core/graph/input_state.h"

#include <algorithm>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

InputState::InputState(const NodeContract& contract, const std::vector<bool>& connected, Timestamp sync_tolerance)
    : sync_tolerance_(sync_tolerance) {
  ports_.resize(contract.inputs.size());
  for (std::size_t i = 0; i < ports_.size(); ++i) {
    ports_[i].policy = contract.inputs[i].policy;
    ports_[i].connected = connected[i];
    ports_[i].lossless = contract.inputs[i].lossless;
    // An unconnected port has ended before it began.
    if (!connected[i]) ports_[i].bound = kTimestampDone;
    if (connected[i] && is_trigger(ports_[i].policy)) {
      triggers_.push_back(i);
      has_sync_ |= ports_[i].policy == InputPolicy::kSync;
    }
  }
}

void InputState::push(std::size_t port, Packet p) {
  auto& q = ports_[port];
  const Timestamp t = p.timestamp();
  q.queue.push_back(std::move(p));
  ++q.counters.received;
  q.counters.high_water = std::max(q.counters.high_water, q.queue.size());
  if (t >= q.bound) q.bound = t == kTimestampDone ? t : t + 1;
}

bool InputState::raise_bound(std::size_t port, Timestamp bound) {
  auto& q = ports_[port];
  if (bound <= q.bound) return false;
  q.bound = bound;
  return true;
}

void InputState::drop_oldest(std::size_t port) {
  auto& q = ports_[port];
  if (q.queue.empty()) return;
  q.queue.pop_front();
  ++q.counters.dropped_queue_full;
}

std::size_t InputState::make_room(std::size_t port, std::size_t capacity) {
  auto& q = ports_[port];
  if (q.lossless || q.queue.size() < capacity) return 0;
  if (q.policy == InputPolicy::kLatest || q.policy == InputPolicy::kInterpolate) return prune_samples(q, capacity);
  std::size_t lost = 0;
  while (q.queue.size() >= capacity && !q.queue.empty()) {
    drop_oldest(port);
    ++lost;
  }
  return lost;
}

std::size_t InputState::prune_samples(Port& p, std::size_t capacity) {
  // The times a trigger can still ask for: every queued trigger packet, and from `future` on.
  std::vector<Timestamp> asks;
  Timestamp future = kTimestampDone;
  for (std::size_t i : triggers_) {
    for (const auto& k : ports_[i].queue) asks.push_back(k.timestamp());
    future = std::min(future, ports_[i].bound);
  }
  asks.push_back(future);
  std::sort(asks.begin(), asks.end());
  auto& q = p.queue;
  std::vector<char> keep(q.size(), 0);
  std::size_t j = 0;  // first sample after the ask
  for (Timestamp t : asks) {
    while (j < q.size() && q[j].timestamp() <= t) ++j;
    if (j > 0) keep[j - 1] = 1;                                             // the newest at or before t
    if (j < q.size() && p.policy == InputPolicy::kInterpolate) keep[j] = 1;  // the one after
  }
  for (std::size_t k = 0; k < q.size(); ++k)
    if (q[k].timestamp() > future) keep[k] = 1;
  std::deque<Packet> kept;
  for (std::size_t k = 0; k < q.size(); ++k)
    if (keep[k]) kept.push_back(std::move(q[k]));
  q.swap(kept);
  if (q.size() < capacity) return 0;
  // Still full: thin the future evenly, sparing the samples around pending triggers. The
  // sample whose neighbours are closest goes (the oldest of equals), so a consumer that lags
  // far behind still finds samples spread over the whole span it will ask for, at a lower
  // rate, instead of a gap where the oldest were dropped (in the realtime executor, a lagging
  // odometry would otherwise find no attitude for the frames it has yet to see).
  std::size_t victim = q.size();
  Timestamp best_gap = kTimestampDone;
  for (std::size_t k = 1; k + 1 < q.size(); ++k) {
    const Timestamp t = q[k].timestamp();
    if (t <= future) continue;
    bool near_ask = false;
    for (Timestamp a : asks)
      if (a != future && ((q[k - 1].timestamp() <= a && t > a) || t == a)) near_ask = true;
    if (near_ask) continue;
    const Timestamp gap = q[k + 1].timestamp() - q[k - 1].timestamp();
    if (gap < best_gap) {
      best_gap = gap;
      victim = k;
    }
  }
  if (victim == q.size()) return 0;
  q.erase(q.begin() + static_cast<std::ptrdiff_t>(victim));
  ++p.counters.dropped_queue_full;
  return 1;
}

Timestamp InputState::output_bound() const {
  Timestamp b = kTimestampDone;
  for (std::size_t i : triggers_) {
    const auto& q = ports_[i];
    b = std::min(b, q.queue.empty() ? q.bound : q.queue.front().timestamp());
  }
  return b;
}

Packet InputState::sample_latest(Port& p, Timestamp t) {
  // Keep the newest packet at or before t (a later trigger may still want it) and what follows.
  auto& q = p.queue;
  std::size_t k = 0;
  while (k + 1 < q.size() && q[k + 1].timestamp() <= t) ++k;
  if (k > 0) q.erase(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(k));
  if (q.empty() || q.front().timestamp() > t) return {};
  return q.front();
}

Packet InputState::sample_interpolated(Port& p, Timestamp t) {
  Packet before = sample_latest(p, t);  // prunes older samples too
  if (before && before.timestamp() == t) return before;
  const auto& q = p.queue;
  const std::size_t after_idx = before ? 1 : 0;
  if (!before || after_idx >= q.size()) {
    ++p.counters.interpolate_missing;
    return {};
  }
  const Packet& after = q[after_idx];
  const MessageType* type = before.type();
  if (!type || !type->interpolate)
    throw Error("cannot interpolate packets of type " + before.type_name() + " (not a continuous signal)");
  if (after.type() != type) throw Error("interpolate input mixes " + before.type_name() + " and " + after.type_name());
  const double alpha = double(t - before.timestamp()) / double(after.timestamp() - before.timestamp());
  return Packet(t, type, type->interpolate(before.data(), after.data(), alpha));
}

InputState::Status InputState::next(std::vector<Packet>& slots, Timestamp& t, std::size_t& trigger) {
  while (true) {
    // The earliest queued trigger packet (ties: lowest port index).
    Timestamp tmin = kTimestampDone;
    std::size_t tport = 0;
    bool found = false;
    for (std::size_t i : triggers_) {
      const auto& q = ports_[i].queue;
      if (!q.empty() && q.front().timestamp() < tmin) {
        tmin = q.front().timestamp();
        tport = i;
        found = true;
      }
    }
    if (!found) {
      for (std::size_t i : triggers_)
        if (ports_[i].bound != kTimestampDone) return Status::kWait;
      return Status::kDone;
    }
    // Settled: nothing earlier than or equal to tmin can still arrive on any trigger port, and
    // nothing within the sync window [tmin, tmin + tolerance] on a sync port.
    for (std::size_t i : triggers_) {
      const auto& p = ports_[i];
      const Timestamp until = p.policy == InputPolicy::kSync ? window_end(tmin) : tmin;
      if (p.queue.empty() && p.bound <= until) return Status::kWait;
    }
    for (auto& p : ports_) {
      if (!p.connected) continue;
      if (p.policy == InputPolicy::kLatest && p.bound <= tmin) return Status::kWait;
      if (p.policy == InputPolicy::kInterpolate && p.bound != kTimestampDone &&
          (p.queue.empty() || p.queue.back().timestamp() < tmin))
        return Status::kWait;
    }

    slots.assign(ports_.size(), Packet{});
    if (ports_[tport].policy == InputPolicy::kAny) {
      slots[tport] = std::move(ports_[tport].queue.front());
      ports_[tport].queue.pop_front();
    } else {
      // Every sync port's front is at or after tmin, so it is that port's packet nearest tmin.
      bool complete = true;
      for (std::size_t i : triggers_) {
        const auto& p = ports_[i];
        if (p.policy == InputPolicy::kSync && (p.queue.empty() || p.queue.front().timestamp() > window_end(tmin)))
          complete = false;
      }
      if (!complete) {
        // Only the packets at tmin can never be completed; later ones in the window may still
        // pair with a packet to come.
        for (std::size_t i : triggers_) {
          auto& p = ports_[i];
          if (p.policy == InputPolicy::kSync && !p.queue.empty() && p.queue.front().timestamp() == tmin) {
            p.queue.pop_front();
            ++p.counters.dropped_sync_incomplete;
          }
        }
        continue;
      }
      for (std::size_t i : triggers_) {
        auto& p = ports_[i];
        if (p.policy != InputPolicy::kSync) continue;
        slots[i] = std::move(p.queue.front());
        p.queue.pop_front();
      }
    }
    for (std::size_t i = 0; i < ports_.size(); ++i) {
      auto& p = ports_[i];
      if (!p.connected) continue;
      if (p.policy == InputPolicy::kLatest) slots[i] = sample_latest(p, tmin);
      else if (p.policy == InputPolicy::kInterpolate) slots[i] = sample_interpolated(p, tmin);
    }
    t = tmin;
    trigger = tport;
    return Status::kReady;
  }
}

}  // namespace skyfix
