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
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "skyfix/core/base/log.h"
#include "skyfix/core/graph/runtime.h"

namespace skyfix::detail {

namespace {
constexpr int kBatch = 16;
using Clock = std::chrono::steady_clock;

// One realtime run: the scheduling state every thread shares, and each kind of thread's loop
// (worker, source, monitor). Every method named *_locked, and mark/push/publish_bound/
// mark_closed/congested/fail, runs with `m_` held.
class RealtimeRun {
 public:
  RealtimeRun(Runtime& rt, const ExecutorOptions& opt)
      : rt_(rt), opt_(opt), nodes_(rt.nodes()), count_(nodes_.size()), block_(opt.drop_policy == "block"),
        capacity_(static_cast<std::size_t>(opt.queue_size)), queued_(count_, 0), running_(count_, 0),
        rerun_(count_, 0), monitor_(rt.monitor()), watch_(monitor_ || opt.watchdog_s > 0),
        utc_(opt.clock == "utc") {
    for (const auto& n : nodes_) {
      sources_ += n.is_source ? 1 : 0;
      closed_ += n.is_recorder ? 1 : 0;  // closed by Runtime::finish
    }
  }

  RunStats run();

 private:
  struct Set {
    Timestamp t;
    std::size_t trigger;
    std::vector<Packet> slots;
    std::vector<std::pair<std::size_t, Packet>> emitted;
  };

  void mark(int i) {
    if (nodes_[i].is_source || nodes_[i].is_monitor || nodes_[i].closed) return;
    if (running_[i]) {
      rerun_[i] = 1;
    } else if (!queued_[i]) {
      queued_[i] = 1;
      if (watch_) nodes_[i].waiting_since = Clock::now();
      ready_.push_back(i);
      cv_work_.notify_one();
    }
  }
  void push(int c, int port, const Packet& p) {
    auto& in = nodes_[c].inputs;
    if (!block_ && in.make_room(port, capacity_) > 0 && in.counters(port).dropped_queue_full == 1)
      SKYFIX_LOG_WARN("node '{}': input '{}' is full ({} packets): dropping the oldest (counted in --stats)",
                      nodes_[c].info->spec.name, nodes_[c].info->contract().inputs[port].name, capacity_);
    in.push(port, p);
    mark(c);
  }
  auto pusher() {
    return [this](int c, int port, const Packet& p) { push(c, port, p); };
  }
  void publish_bound(RtNode& n, Timestamp b) { rt_.publish_bound(n, b, [this](int i) { mark(i); }); }
  void mark_closed(RtNode& n) {
    n.closed = true;
    if (n.is_source) ++sources_closed_;
    rt_.closed(n);
    publish_bound(n, kTimestampDone);
    if (++closed_ == count_) {
      cv_work_.notify_all();
      cv_done_.notify_all();
    }
  }
  bool congested() const {
    for (std::size_t i = 0; i < count_; ++i) {
      if (nodes_[i].closed || !(running_[i] || queued_[i])) continue;
      for (std::size_t p = 0; p < nodes_[i].inputs.size(); ++p)
        if (nodes_[i].inputs.queued(p) >= capacity_) return true;
    }
    return false;
  }
  void fail(std::exception_ptr e) {
    if (!failure_) failure_ = e;
    abort_ = true;
    cv_work_.notify_all();
    cv_space_.notify_all();
    cv_done_.notify_all();
  }
  bool finished() const { return abort_ || closed_ == count_; }

  void worker(int thread);
  bool take_batch_locked(RtNode& n, std::vector<Set>& batch);
  void process_batch(RtNode& n, int thread, std::vector<Set>& batch, bool done,
                     std::vector<std::pair<std::size_t, Packet>>& close_emitted);
  void route_batch_locked(RtNode& n, std::vector<Set>& batch, bool done,
                          std::vector<std::pair<std::size_t, Packet>>& close_emitted);

  void start_sources();
  Clock::time_point due_at(Timestamp ts) const {
    const double since = utc_ ? double(ts - utc_at_start_) : double(ts - sensor0_) / opt_.speed;
    return start_ + std::chrono::nanoseconds(static_cast<std::int64_t>(since));
  }
  void source(RtNode& n);
  void close_source(RtNode& n);
  bool wait_until_due(RtNode& n);
  bool emit_source_batch(RtNode& n);
  void refill_source(RtNode& n);

  void monitor_loop();

  Runtime& rt_;
  const ExecutorOptions& opt_;
  std::vector<RtNode>& nodes_;
  const std::size_t count_;
  const bool block_;
  const std::size_t capacity_;

  std::mutex m_;
  std::condition_variable cv_work_, cv_space_, cv_done_;
  std::deque<int> ready_;
  std::vector<char> queued_, running_, rerun_;
  std::size_t closed_ = 0;
  std::exception_ptr failure_;
  bool abort_ = false;

  // Health and the watchdog: a monitor thread reports and watches while the run goes on.
  RtNode* monitor_;
  const bool watch_;
  std::size_t sources_ = 0, sources_closed_ = 0;

  // Pacing: clock "run" counts from the first batch's sensor time, "utc" reads the system clock.
  const bool utc_;
  Timestamp sensor0_ = kTimestampDone;
  Clock::time_point start_;
  Timestamp utc_at_start_ = 0;
};

void RealtimeRun::worker(int thread) {
  std::unique_lock<std::mutex> lock(m_);
  std::vector<Set> batch;
  while (true) {
    cv_work_.wait(lock, [&] { return finished() || !ready_.empty(); });
    if (finished()) return;
    const int i = ready_.front();
    ready_.pop_front();
    queued_[i] = 0;
    RtNode& n = nodes_[i];
    if (n.closed) continue;
    running_[i] = 1;
    rerun_[i] = 0;
    if (watch_) n.waiting_since = Clock::now();
    const auto mail = rt_.take_mail(n);
    bool done = false;
    try {
      done = take_batch_locked(n, batch);
    } catch (...) {
      fail(std::current_exception());
      return;
    }
    const bool full_batch = static_cast<int>(batch.size()) == kBatch;
    lock.unlock();
    std::vector<std::pair<std::size_t, Packet>> close_emitted;
    try {
      rt_.deliver_feedback(n, mail, thread);
      process_batch(n, thread, batch, done, close_emitted);
    } catch (...) {
      lock.lock();
      fail(std::current_exception());
      return;
    }
    lock.lock();
    try {
      route_batch_locked(n, batch, done, close_emitted);
    } catch (...) {
      fail(std::current_exception());
      return;
    }
    running_[i] = 0;
    n.waiting_since = {};
    if (!n.closed && (rerun_[i] || full_batch)) mark(i);
    cv_space_.notify_all();
  }
}

// Up to kBatch ready sets of `n`; true when its inputs are done (close it after the batch).
bool RealtimeRun::take_batch_locked(RtNode& n, std::vector<Set>& batch) {
  batch.clear();
  while (static_cast<int>(batch.size()) < kBatch) {
    Set s;
    const auto status = n.inputs.next(s.slots, s.t, s.trigger);
    if (status != InputState::Status::kReady) return status == InputState::Status::kDone;
    batch.push_back(std::move(s));
  }
  return false;
}

// The node's code, unlocked: each set processed (its outputs kept per set), then close().
void RealtimeRun::process_batch(RtNode& n, int thread, std::vector<Set>& batch, bool done,
                                std::vector<std::pair<std::size_t, Packet>>& close_emitted) {
  for (auto& s : batch) {
    n.slots = std::move(s.slots);
    n.in->reset(s.t, s.trigger);
    try {
      rt_.timed(n, thread, [&] { n.node->process(*n.in, *n.out); });
    } catch (const std::exception& e) {
      rt_.rethrow(n, "process", e);
    }
    s.emitted.swap(n.out->pending());
  }
  if (done) {
    try {
      rt_.timed(n, thread, [&] { n.node->close(*n.out); }, false);
    } catch (const std::exception& e) {
      rt_.rethrow(n, "close", e);
    }
    close_emitted.swap(n.out->pending());
  }
}

void RealtimeRun::route_batch_locked(RtNode& n, std::vector<Set>& batch, bool done,
                                     std::vector<std::pair<std::size_t, Packet>>& close_emitted) {
  for (auto& s : batch) {
    n.out->pending().swap(s.emitted);
    rt_.route(n, s.t, pusher());
  }
  if (done) {
    n.out->pending().swap(close_emitted);
    rt_.route(n, kTimestampMin, pusher());
    mark_closed(n);
  } else {
    publish_bound(n, n.inputs.output_bound());
  }
}

// clock "run": sources produce their first batch before any thread starts, which fixes sensor
// time zero. clock "utc": a batch is due when the system clock reads its timestamp, and each
// source makes its first batch on its own thread (a link may wait for its first datagram
// without holding the others back).
void RealtimeRun::start_sources() {
  if (utc_ && opt_.speed != 1)
    throw Error("[executor] clock = \"utc\" paces sources by the system clock: speed must be 1 (it is " +
                format_number(opt_.speed) + ")");
  if (!utc_) {
    for (auto& n : nodes_)
      if (n.is_source) {
        rt_.refill(n);
        sensor0_ = std::min(sensor0_, n.next_ts);
      }
    std::lock_guard<std::mutex> lock(m_);
    for (auto& n : nodes_)
      if (n.is_source && n.next_ts != kTimestampDone) publish_bound(n, n.next_ts);
  }
  start_ = Clock::now();
  utc_at_start_ = utc_now_ns();
}

void RealtimeRun::source(RtNode& n) {
  try {
    if (utc_) {
      rt_.refill(n);
      std::lock_guard<std::mutex> lock(m_);
      if (n.next_ts != kTimestampDone) publish_bound(n, n.next_ts);
    }
    while (true) {
      if (n.next_ts == kTimestampDone) {
        close_source(n);
        return;
      }
      if (!wait_until_due(n) || !emit_source_batch(n)) return;
      refill_source(n);
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(m_);
    fail(std::current_exception());
  }
}

void RealtimeRun::close_source(RtNode& n) {
  try {
    rt_.timed(n, 0, [&] { n.node->close(*n.out); }, false);
  } catch (const std::exception& e) {
    rt_.rethrow(n, "close", e);
  }
  std::lock_guard<std::mutex> lock(m_);
  rt_.route(n, kTimestampMin, pusher());
  mark_closed(n);
}

// Sleeps until the next batch is due (speed 0: at once); false when the run aborted.
bool RealtimeRun::wait_until_due(RtNode& n) {
  if (opt_.speed <= 0) return true;
  const auto due = due_at(n.next_ts);
  while (Clock::now() < due && !rt_.ending()) {
    std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(20)));
    std::lock_guard<std::mutex> lock(m_);
    if (abort_) return false;
  }
  return true;
}

// Routes the batch made ahead (after waiting for room under `block`), counting a deadline
// miss; when the run is ending, drops it and ends the source. False when the run aborted.
bool RealtimeRun::emit_source_batch(RtNode& n) {
  std::unique_lock<std::mutex> lock(m_);
  if (block_)
    while (!abort_ && !rt_.ending() && congested()) cv_space_.wait_for(lock, std::chrono::milliseconds(20));
  if (abort_) return false;
  if (rt_.ending()) {
    n.lookahead.clear();
    n.source_ended = true;
    return true;
  }
  if (opt_.speed > 0) {  // a deadline miss: the batch goes out later than it was due
    const double late_ms = std::chrono::duration<double, std::milli>(Clock::now() - due_at(n.next_ts)).count();
    if (late_ms > RunStats::kLateMs) {
      ++n.late_batches;
      n.max_late_ms = std::max(n.max_late_ms, late_ms);
    }
  }
  n.out->pending().swap(n.lookahead);
  rt_.route(n, n.next_ts, pusher());
  return true;
}

// Feedback first, then the next batch made ahead (produce(), unlocked, watched).
void RealtimeRun::refill_source(RtNode& n) {
  Runtime::Mail mail;
  {
    std::lock_guard<std::mutex> lock(m_);
    mail = rt_.take_mail(n);
    n.producing = true;  // the watchdog watches produce() from here
    n.waiting_since = Clock::now();
  }
  rt_.deliver_feedback(n, mail, 0);
  rt_.refill(n);
  std::lock_guard<std::mutex> lock(m_);
  n.producing = false;
  if (n.next_ts != kTimestampDone) publish_bound(n, n.next_ts);
}

// The monitor: every 50 ms the watchdog; at each report time (wall clock) a health report;
// once every source has closed, a last report and the health node's close.
void RealtimeRun::monitor_loop() {
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(rt_.monitor_period_s()));
  auto next = Clock::now() + period;
  std::unique_lock<std::mutex> lock(m_);
  while (!finished()) {
    cv_done_.wait_for(lock, std::chrono::milliseconds(50));
    if (finished()) return;
    const auto now = Clock::now();
    try {
      rt_.watch_stalls(now, [&](int i) { return running_[i] != 0; });
      if (monitor_ && !monitor_->closed) {
        const bool end = sources_closed_ == sources_;
        if (end || now >= next) {
          rt_.emit_health(pusher());
          next += period;
          if (next < now) next = now + period;
          if (end) mark_closed(*monitor_);
        }
      }
    } catch (...) {
      fail(std::current_exception());
      return;
    }
  }
}

RunStats RealtimeRun::run() {
  const auto wall0 = Clock::now();
  start_sources();
  std::vector<std::thread> threads;
  for (int w = 0; w < opt_.threads; ++w) threads.emplace_back([this, w] { worker(w + 1); });
  if (watch_) threads.emplace_back([this] { monitor_loop(); });
  for (auto& n : nodes_)
    if (n.is_source) threads.emplace_back([this, &n] { source(n); });
  {
    std::unique_lock<std::mutex> lock(m_);
    cv_done_.wait(lock, [&] { return finished(); });
    abort_ = true;  // release the workers
    cv_work_.notify_all();
    cv_space_.notify_all();
  }
  for (auto& t : threads) t.join();
  if (failure_) std::rethrow_exception(failure_);
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  RunStats stats = rt_.finish(wall, rt_.stop_requested());
  stats.realtime = true;
  return stats;
}

}  // namespace

RunStats run_realtime(Runtime& rt, const ExecutorOptions& opt) { return RealtimeRun(rt, opt).run(); }

}  // namespace skyfix::detail
