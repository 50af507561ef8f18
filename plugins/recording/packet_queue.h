// The recorders' hand-over: record() (under the executor's lock) queues a packet, a thread of
// the recorder's own encodes and sends it. Lossless (mcap_sink): a full queue makes record()
// wait; lossy (foxglove_server, a live view must never hold the pipeline): the oldest goes.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>

#include "skyfix/core/msg/packet.h"

namespace skyfix::recording {

class PacketQueue {
 public:
  using Handler = std::function<void(int channel, const Packet& packet)>;
  PacketQueue(std::size_t capacity, bool lossless) : capacity_(capacity), lossless_(lossless) {}
  ~PacketQueue() { stop(); }

  void start(Handler handle) {
    handle_ = std::move(handle);
    thread_ = std::thread([this] { loop(); });
  }
  void push(int channel, const Packet& p) {
    std::unique_lock<std::mutex> lock(m_);
    if (lossless_) {
      space_.wait(lock, [&] { return queue_.size() < capacity_ || done_; });
    } else if (queue_.size() >= capacity_) {
      queue_.pop_front();
      ++dropped_;
    }
    queue_.emplace_back(channel, p);
    work_.notify_one();
  }
  // Handles what is queued, then ends the thread.
  void stop() {
    {
      std::lock_guard<std::mutex> lock(m_);
      done_ = true;
    }
    work_.notify_all();
    space_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(m_);
    return dropped_;
  }

 private:
  void loop() {
    while (true) {
      std::pair<int, Packet> item;
      {
        std::unique_lock<std::mutex> lock(m_);
        work_.wait(lock, [&] { return !queue_.empty() || done_; });
        if (queue_.empty()) return;
        item = std::move(queue_.front());
        queue_.pop_front();
      }
      space_.notify_one();
      handle_(item.first, item.second);
    }
  }

  const std::size_t capacity_;
  const bool lossless_;
  Handler handle_;
  mutable std::mutex m_;
  std::condition_variable work_, space_;
  std::deque<std::pair<int, Packet>> queue_;
  bool done_ = false;
  std::uint64_t dropped_ = 0;
  std::thread thread_;
};

}  // namespace skyfix::recording
