#include "skyfix/core/base/log.h"
#include "skyfix/plugins/recording/recording_nodes.h"

namespace skyfix::recording {

PortSelection::PortSelection(std::vector<std::string> ports, std::vector<std::string> exclude)
    : ports_(std::move(ports)), exclude_(std::move(exclude)), used_(ports_.size(), 0) {}

bool PortSelection::matches(const std::string& entry, const std::string& node, const std::string& port) {
  return entry == node || entry == node + "." + port;
}

bool PortSelection::wants(const std::string& node, const std::string& port) {
  for (const auto& e : exclude_)
    if (matches(e, node, port)) return false;
  if (ports_.empty()) return true;
  bool want = false;
  for (std::size_t k = 0; k < ports_.size(); ++k)
    if (matches(ports_[k], node, port)) {
      used_[k] = 1;
      want = true;
    }
  return want;
}

void PortSelection::warn_unmatched(const std::string& who) const {
  for (std::size_t k = 0; k < ports_.size(); ++k)
    if (!used_[k]) SKYFIX_LOG_WARN("{}: ports entry '{}' names no port of the graph; nothing was taken for it", who, ports_[k]);
}

int TopicRecorder::record_port(const RecordedPort& port) {
  if (!select_.wants(port.node, port.port)) return -1;
  ports_.push_back("/" + port.node + "/" + port.port);
  return static_cast<int>(ports_.size()) - 1;
}

void TopicRecorder::start() {
  queue_.start([this](int port, const Packet& p) {
    try {
      out_.clear();
      topics_.encode(ports_[static_cast<std::size_t>(port)], p, out_);
      send(p, out_, topics_.channels());
    } catch (const std::exception& e) {
      if (!warned_) SKYFIX_LOG_ERROR("{}: {}", who_, e.what());
      warned_ = true;
    }
  });
}

void TopicRecorder::stop() {
  if (stopped_) return;
  stopped_ = true;
  queue_.stop();
  select_.warn_unmatched(who_);
}

}  // namespace skyfix::recording
