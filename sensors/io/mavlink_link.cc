#include "skyfix/sensors/io/mavlink_link.h"

#include "skyfix/core/base/diagnostics.h"

namespace skyfix::mavlink {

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

void Link::send(const Message& m, std::int64_t now_utc_ns) {
  Header h{seq_++, o_.sysid, o_.compid};
  transport_->write(encode_frame(m, h, signer_ ? &*signer_ : nullptr, now_utc_ns));
  ++sent_;
}

}  // namespace skyfix::mavlink
