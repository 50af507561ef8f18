#include "skyfix/sensors/io/link_receiver.h"

#include <algorithm>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {
const char* verify_detail(LinkCheck c) {
  switch (c) {
    case LinkCheck::kForged: return "its HMAC does not verify under this key";
    case LinkCheck::kReplayed: return "its sequence number was seen before";
    case LinkCheck::kStale: return "its send time is outside window_s of this clock";
    default: return "too short for a signature";
  }
}
}  // namespace

LinkReceipt LinkReceiver::accept(std::string& d, Timestamp now_utc_ns) {
  LinkReceipt r;  // kDropped until the end
  const auto drop = [&r](std::string reason, std::string detail) {
    r.reason = std::move(reason);
    r.detail = std::move(detail);
    return r;
  };
  bool is_signed = false;
  std::string problem;
  if (!check_link_prefix(d, is_signed, problem)) return drop("malformed", problem);
  if (verifier_) {
    if (!is_signed) return drop("unsigned", "the sender has no key_file, this udp_source requires one");
    const LinkCheck c = verifier_->verify(d, now_utc_ns);
    if (c != LinkCheck::kOk) return drop(to_string(c), verify_detail(c));
  } else if (is_signed) {
    r.unverified = true;
    if (d.size() < kLinkPrefixBytes + kLinkTrailerBytes) return drop("malformed", "too short for its signature");
    d.resize(d.size() - kLinkTrailerBytes);
  }
  try {
    r.body = read_link_body(d);
  } catch (const Error& e) {  // a truncated or garbled body
    return drop("malformed", e.what());
  }
  if (r.body.seq > expected_) lost_ += r.body.seq - expected_;
  expected_ = std::max(expected_, r.body.seq + 1);
  if (r.body.kind == LinkKind::kEnd) {
    r.kind = LinkReceipt::kEnd;
    return r;
  }
  if (r.body.type != type_)
    return drop("wrong-type",
                "expected " + type_ + " but received " + r.body.type + " (set message = \"" + r.body.type + "\")");
  r.kind = LinkReceipt::kData;
  return r;
}

LinkFaults::Verdict LinkFaults::next(Timestamp t) {
  if (first_ == kTimestampMin) first_ = t;
  const double s = ns_to_seconds(t - first_);
  Verdict v;
  for (std::size_t i = 0; i + 1 < outages_.size(); i += 2)
    if (s >= outages_[i] && s < outages_[i + 1]) {
      if (!in_outage_) v.outage_started = static_cast<int>(i / 2);
      in_outage_ = true;
      v.drop = true;
      return v;
    }
  in_outage_ = false;
  const double u = double(rng_() >> 11) * 0x1.0p-53;
  v.drop = loss_ > 0 && u < loss_;
  return v;
}

}  // namespace skyfix
