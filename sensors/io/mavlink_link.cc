#include "skyfix/sensors/io/mavlink_link.h"

#include <map>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/mavlink_sensors.h"

namespace skyfix::mavlink {

std::shared_ptr<Link> Link::shared(const LinkOptions& o, bool reader) {
  static std::mutex m;
  static std::map<std::string, std::weak_ptr<Link>> links;
  std::lock_guard<std::mutex> lock(m);
  std::shared_ptr<Link> l = links[o.url].lock();
  if (!l) {
    l = std::make_shared<Link>(o);
    links[o.url] = l;
  } else if (l->o_.key_file != o.key_file || l->o_.require_signing != o.require_signing || l->o_.link_id != o.link_id ||
             l->o_.sysid != o.sysid || l->o_.compid != o.compid) {
    throw Error("MAVLink link " + o.url + " is opened by two nodes with different key_file, require_signing, link_id, "
                "sysid or compid: give both the same");
  }
  if (reader) {
    if (l->has_reader_)
      throw Error("MAVLink link " + o.url + " has two mavlink_source nodes: one reads a link (use its several outputs)");
    l->has_reader_ = true;
  }
  return l;
}

Link::Link(const LinkOptions& o) : Link(o, open_transport(parse_endpoint(o.url))) {}

Link::Link(const LinkOptions& o, std::unique_ptr<Transport> t) : o_(o), transport_(std::move(t)) {
  if (!o.key_file.empty()) {
    const SigningKey key = SigningKey::read(o.key_file);
    signer_.emplace(key, o.link_id);
    checker_.emplace(key);
  } else if (o.require_signing) {
    throw Error("MAVLink link " + o.url + ": require_signing needs a key_file (the link's secret)");
  }
}

void Link::count(Drop d) {
  ++drops_[static_cast<int>(d)];
  if (on_drop) on_drop(d);
}

std::uint64_t Link::drops_total() const {
  std::uint64_t n = 0;
  for (auto d : drops_) n += d;
  return n;
}

void Link::flush_parser_drops() {
  for (; !parser_.recent().empty(); parser_.recent().pop_front()) count(parser_.recent().front());
}

std::optional<Received> Link::next_good(std::int64_t now_utc_ns) {
  while (auto f = parser_.next()) {
    flush_parser_drops();
    if (f->is_signed && checker_) {
      if (auto why = checker_->check(*f, now_utc_ns)) {
        count(*why);
        continue;
      }
    } else if (o_.require_signing) {
      count(Drop::kUnsigned);
      continue;
    }
    ++received_;
    return Received{Message(*find_message(f->msgid), f->payload), f->header, f->version, f->is_signed};
  }
  flush_parser_drops();
  if (transport_->datagrams()) {  // the datagram is used up: what is left of it is a cut packet
    parser_.end_of_datagram();
    flush_parser_drops();
  }
  return std::nullopt;
}

std::optional<Received> Link::receive(int timeout_ms, std::int64_t now_utc_ns) {
  if (auto r = next_good(now_utc_ns)) return r;
  chunk_.clear();
  if (!transport_->read(chunk_, timeout_ms)) throw Error("MAVLink " + transport_->describe() + ": the link closed");
  if (chunk_.empty()) return std::nullopt;
  parser_.feed(chunk_);
  return next_good(now_utc_ns);
}

void Link::heartbeat_if_due(std::int64_t now_utc_ns) {
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(send_mutex_);
    if (now < next_heartbeat_) return;
    next_heartbeat_ = now + std::chrono::seconds(1);
  }
  send(heartbeat_onboard_controller(), now_utc_ns);
}

void Link::send(const Message& m, std::int64_t now_utc_ns) {
  std::lock_guard<std::mutex> lock(send_mutex_);
  Header h{seq_++, o_.sysid, o_.compid};
  transport_->write(encode_frame(m, h, signer_ ? &*signer_ : nullptr, now_utc_ns));
  ++sent_;
}

}  // namespace skyfix::mavlink
