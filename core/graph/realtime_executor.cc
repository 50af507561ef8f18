// The realtime executor: one thread per source, a worker pool for the other nodes.
//
// Scheduling state (queues, bounds, ready list) sits behind one mutex; node code runs
// outside it. A node is never run by two workers at once: a worker takes it off the ready
// list, forms up to kBatch ready sets under the lock, processes them unlocked, then routes
// the outputs and publishes the node's bound under the lock again.
//
// Sources produce their next batch ahead of time, so their bound is known while they sleep
// until the batch is due (wall clock x speed). Feedback (back edges) is handed to a node
// before its next step: a source's next produce(), a worker's next batch; in a live loop a
// source's batch is made ahead, so feedback takes effect one batch later than in replay. Drop policies, when a queue is at queue_size:
//   drop_oldest  the oldest packet of that queue is discarded and counted; sampled inputs
//                (latest, interpolate) first shed the samples no trigger can use, and
//                lossless inputs never drop (InputState::make_room);
//   block        sources wait while any busy node has a full queue (nodes never block, so
//                the pool cannot deadlock; a queue whose node waits on another input may
//                grow past queue_size rather than stall the graph).
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <thread>

#include "skyfix/core/base/log.h"
#include "skyfix/core/graph/runtime.h"

namespace skyfix::detail {

namespace {
constexpr int kBatch = 16;
using Clock = std::chrono::steady_clock;
}  // namespace

RunStats run_realtime(Runtime& rt, const ExecutorOptions& opt) {
  auto& nodes = rt.nodes();
  const std::size_t count = nodes.size();
  const auto wall0 = Clock::now();
  const bool block = opt.drop_policy == "block";
  const std::size_t capacity = static_cast<std::size_t>(opt.queue_size);

  std::mutex m;
  std::condition_variable cv_work, cv_space, cv_done;
  std::deque<int> ready;
  std::vector<char> queued(count, 0), running(count, 0), rerun(count, 0);
  std::size_t closed = 0;
  std::exception_ptr failure;
  bool abort = false;

  // Health and the watchdog: a monitor thread reports and watches while the run goes on.
  RtNode* monitor = rt.monitor();
  const bool watch = monitor || opt.watchdog_s > 0;
  std::size_t sources = 0, sources_closed = 0;
  for (const auto& n : nodes) sources += n.is_source ? 1 : 0;

  // All of these run with `m` held.
  auto mark = [&](int i) {
    if (nodes[i].is_source || nodes[i].is_monitor || nodes[i].closed) return;
    if (running[i]) {
      rerun[i] = 1;
    } else if (!queued[i]) {
      queued[i] = 1;
      if (watch) nodes[i].waiting_since = Clock::now();
      ready.push_back(i);
      cv_work.notify_one();
    }
  };
  auto push = [&](int c, int port, const Packet& p) {
    auto& in = nodes[c].inputs;
    if (!block && in.make_room(port, capacity) > 0 && in.counters(port).dropped_queue_full == 1)
      SKYFIX_LOG_WARN("node '{}': input '{}' is full ({} packets): dropping the oldest (counted in --stats)",
                      nodes[c].info->spec.name, nodes[c].info->contract().inputs[port].name, capacity);
    in.push(port, p);
    mark(c);
  };
  auto publish_bound = [&](RtNode& n, Timestamp b) { rt.publish_bound(n, b, mark); };
  auto mark_closed = [&](RtNode& n) {
    n.closed = true;
    if (n.is_source) ++sources_closed;
    rt.closed(n);
    publish_bound(n, kTimestampDone);
    if (++closed == count) {
      cv_work.notify_all();
      cv_done.notify_all();
    }
  };
  auto congested = [&] {
    for (std::size_t i = 0; i < count; ++i) {
      if (nodes[i].closed || !(running[i] || queued[i])) continue;
      for (std::size_t p = 0; p < nodes[i].inputs.size(); ++p)
        if (nodes[i].inputs.queued(p) >= capacity) return true;
    }
    return false;
  };
  auto fail = [&](std::exception_ptr e) {
    if (!failure) failure = e;
    abort = true;
    cv_work.notify_all();
    cv_space.notify_all();
    cv_done.notify_all();
  };

  auto worker = [&](int thread) {
    std::unique_lock<std::mutex> lock(m);
    struct Set {
      Timestamp t;
      std::size_t trigger;
      std::vector<Packet> slots;
      std::vector<std::pair<std::size_t, Packet>> emitted;
    };
    std::vector<Set> batch;
    while (true) {
      cv_work.wait(lock, [&] { return abort || closed == count || !ready.empty(); });
      if (abort || closed == count) return;
      const int i = ready.front();
      ready.pop_front();
      queued[i] = 0;
      RtNode& n = nodes[i];
      if (n.closed) continue;
      running[i] = 1;
      rerun[i] = 0;
      if (watch) n.waiting_since = Clock::now();
      batch.clear();
      const auto mail = rt.take_mail(n);
      bool done = false;
      try {
        while (static_cast<int>(batch.size()) < kBatch) {
          Set s;
          const auto status = n.inputs.next(s.slots, s.t, s.trigger);
          if (status == InputState::Status::kReady) batch.push_back(std::move(s));
          else {
            done = status == InputState::Status::kDone;
            break;
          }
        }
      } catch (...) {
        fail(std::current_exception());
        return;
      }
      const bool full_batch = static_cast<int>(batch.size()) == kBatch;
      lock.unlock();
      std::vector<std::pair<std::size_t, Packet>> close_emitted;
      try {
        rt.deliver_feedback(n, mail, thread);
        for (auto& s : batch) {
          n.slots = std::move(s.slots);
          n.in->reset(s.t, s.trigger);
          try {
            rt.timed(n, thread, [&] { n.node->process(*n.in, *n.out); });
          } catch (const std::exception& e) {
            rt.rethrow(n, "process", e);
          }
          s.emitted.swap(n.out->pending());
        }
        if (done) {
          try {
            rt.timed(n, thread, [&] { n.node->close(*n.out); }, false);
          } catch (const std::exception& e) {
            rt.rethrow(n, "close", e);
          }
          close_emitted.swap(n.out->pending());
        }
      } catch (...) {
        lock.lock();
        fail(std::current_exception());
        return;
      }
      lock.lock();
      try {
        for (auto& s : batch) {
          n.out->pending().swap(s.emitted);
          rt.route(n, s.t, push);
        }
        if (done) {
          n.out->pending().swap(close_emitted);
          rt.route(n, kTimestampMin, push);
          mark_closed(n);
        } else {
          publish_bound(n, n.inputs.output_bound());
        }
      } catch (...) {
        fail(std::current_exception());
        return;
      }
      running[i] = 0;
      n.waiting_since = {};
      if (!n.closed && (rerun[i] || full_batch)) mark(i);
      cv_space.notify_all();
    }
  };

  // clock "run": sources produce their first batch before any thread starts, which fixes
  // sensor time zero. clock "utc": a batch is due when the system clock reads its timestamp,
  // and each source makes its first batch on its own thread (a link may wait for its first
  // datagram without holding the others back).
  const bool utc = opt.clock == "utc";
  if (utc && opt.speed != 1)
    throw Error("[executor] clock = \"utc\" paces sources by the system clock: speed must be 1 (it is " +
                format_number(opt.speed) + ")");
  Timestamp sensor0 = kTimestampDone;
  if (!utc) {
    for (auto& n : nodes)
      if (n.is_source) {
        rt.refill(n);
        sensor0 = std::min(sensor0, n.next_ts);
      }
    std::lock_guard<std::mutex> lock(m);
    for (auto& n : nodes)
      if (n.is_source && n.next_ts != kTimestampDone) publish_bound(n, n.next_ts);
  }
  const auto start = Clock::now();
  const Timestamp utc_at_start = utc_now_ns();
  auto due_at = [&](Timestamp ts) {
    const double since = utc ? double(ts - utc_at_start) : double(ts - sensor0) / opt.speed;
    return start + std::chrono::nanoseconds(static_cast<std::int64_t>(since));
  };

  auto source = [&](RtNode& n) {
    try {
      if (utc) {
        rt.refill(n);
        std::lock_guard<std::mutex> lock(m);
        if (n.next_ts != kTimestampDone) publish_bound(n, n.next_ts);
      }
      while (true) {
        if (n.next_ts == kTimestampDone) {
          try {
            rt.timed(n, 0, [&] { n.node->close(*n.out); }, false);
          } catch (const std::exception& e) {
            rt.rethrow(n, "close", e);
          }
          std::lock_guard<std::mutex> lock(m);
          rt.route(n, kTimestampMin, push);
          mark_closed(n);
          return;
        }
        if (opt.speed > 0) {
          const auto due = due_at(n.next_ts);
          while (Clock::now() < due && !rt.ending()) {
            std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(20)));
            std::lock_guard<std::mutex> lock(m);
            if (abort) return;
          }
        }
        {
          std::unique_lock<std::mutex> lock(m);
          if (block)
            while (!abort && !rt.ending() && congested())
              cv_space.wait_for(lock, std::chrono::milliseconds(20));
          if (abort) return;
          if (rt.ending()) {
            n.lookahead.clear();
            n.source_ended = true;
          } else {
            if (opt.speed > 0) {  // a deadline miss: the batch goes out later than it was due
              const double late_ms = std::chrono::duration<double, std::milli>(Clock::now() - due_at(n.next_ts)).count();
              if (late_ms > RunStats::kLateMs) {
                ++n.late_batches;
                n.max_late_ms = std::max(n.max_late_ms, late_ms);
              }
            }
            n.out->pending().swap(n.lookahead);
            rt.route(n, n.next_ts, push);
          }
        }
        Runtime::Mail mail;
        {
          std::lock_guard<std::mutex> lock(m);
          mail = rt.take_mail(n);
          n.producing = true;  // the watchdog watches produce() from here
          n.waiting_since = Clock::now();
        }
        rt.deliver_feedback(n, mail, 0);
        rt.refill(n);
        std::lock_guard<std::mutex> lock(m);
        n.producing = false;
        if (n.next_ts != kTimestampDone) publish_bound(n, n.next_ts);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(m);
      fail(std::current_exception());
    }
  };

  // The monitor: every 50 ms the watchdog; at each report time (wall clock) a health report;
  // once every source has closed, a last report and the health node's close.
  auto monitor_loop = [&] {
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(rt.monitor_period_s()));
    auto next = Clock::now() + period;
    std::unique_lock<std::mutex> lock(m);
    while (!abort && closed != count) {
      cv_done.wait_for(lock, std::chrono::milliseconds(50));
      if (abort || closed == count) return;
      const auto now = Clock::now();
      try {
        rt.watch_stalls(now, [&](int i) { return running[i] != 0; });
        if (monitor && !monitor->closed) {
          const bool end = sources_closed == sources;
          if (end || now >= next) {
            rt.emit_health(push);
            next += period;
            if (next < now) next = now + period;
            if (end) mark_closed(*monitor);
          }
        }
      } catch (...) {
        fail(std::current_exception());
        return;
      }
    }
  };

  std::vector<std::thread> threads;
  for (int w = 0; w < opt.threads; ++w) threads.emplace_back(worker, w + 1);
  if (watch) threads.emplace_back(monitor_loop);
  for (auto& n : nodes)
    if (n.is_source) threads.emplace_back(source, std::ref(n));
  {
    std::unique_lock<std::mutex> lock(m);
    cv_done.wait(lock, [&] { return abort || closed == count; });
    abort = true;  // release the workers
    cv_work.notify_all();
    cv_space.notify_all();
  }
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  RunStats stats = rt.finish(wall, rt.stop_requested());
  stats.realtime = true;
  return stats;
}

}  // namespace skyfix::detail
