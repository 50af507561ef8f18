// The mavlink plugin: mavlink_source and mavlink_sink, thin nodes over sensors/io/mavlink_*.h.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "skyfix/core/graph/node_type.h"
#include "skyfix/core/params/params.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/mavlink_link.h"

namespace skyfix::mavlink {

NodeType mavlink_source_type();
NodeType mavlink_sink_type();

// The link settings both nodes take; nodes with the same url share one link (Link::shared).
struct LinkNodeOptions {
  std::string url = "udpin:127.0.0.1:14550";
  std::filesystem::path key_file;
  bool require_signing = false;
  int link_id = 1;
  int sysid = 1;
  int compid = kCompOnboardComputer;
  template <class O>
  static void declare_fields(Schema<O>& s);
  // A url that does not parse, or signing required without a key (checked by `skyfix validate`).
  void validate_link(std::vector<std::string>& problems) const {
    try {
      (void)parse_endpoint(url);
    } catch (const Error& e) {
      problems.push_back(e.what());
    }
    if (require_signing && key_file.empty()) problems.push_back("require_signing needs a key_file (the link's secret)");
  }
  LinkOptions link_options() const {
    LinkOptions o;
    o.url = url;
    o.key_file = key_file;
    o.require_signing = require_signing;
    o.link_id = static_cast<std::uint8_t>(link_id);
    o.sysid = static_cast<std::uint8_t>(sysid);
    o.compid = static_cast<std::uint8_t>(compid);
    return o;
  }
};

template <class O>
void LinkNodeOptions::declare_fields(Schema<O>& s) {
  using T = LinkNodeOptions;
  s.template param<std::string>("url", &T::url)
      .doc("the link: udpin:HOST:PORT (listen; replies go to the sender), udpout:HOST:PORT, tcp:HOST:PORT "
           "(connect), tcpin:HOST:PORT (listen), or a serial port /dev/ttyX:BAUD. A mavlink_source and a "
           "mavlink_sink with the same url share one link");
  s.template param<std::filesystem::path>("key_file", &T::key_file)
      .reads_file()
      .doc("MAVLink 2 signing key: 64 hex digits, or a passphrase hashed with SHA-256 as Mission Planner and "
           "MAVProxy do; every packet sent is signed, and signed packets that do not verify are dropped. Empty: "
           "no signing");
  s.template param<bool>("require_signing", &T::require_signing)
      .doc("drop unsigned packets (counted as bad input); needs key_file");
  s.template param<int>("link_id", &T::link_id).range(0, 255).doc("the signing link id of what skyfix sends");
  s.template param<int>("sysid", &T::sysid)
      .range(1, 255)
      .doc("skyfix's system id (a companion computer uses its vehicle's, usually 1)");
  s.template param<int>("compid", &T::compid)
      .range(1, 255)
      .doc("skyfix's component id (191: MAV_COMP_ID_ONBOARD_COMPUTER)");
}

}  // namespace skyfix::mavlink
