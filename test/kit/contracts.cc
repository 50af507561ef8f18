#include "skyfix/test/kit/contracts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <set>

#include "skyfix/core/msg/basic.h"
#include "skyfix/test/kit/node_runner.h"

namespace skyfix::testing {

void ExpectWellFormedContract(const NodeRegistry::Entry& entry) {
  const NodeContract& c = entry.type.contract;
  SCOPED_TRACE("node type '" + c.type + "' from " + entry.library);
  for (char ch : c.type) EXPECT_TRUE(std::islower(static_cast<unsigned char>(ch)) || std::isdigit(ch) || ch == '_') << c.type;
  EXPECT_FALSE(c.doc.empty()) << "one-line doc missing";
  std::set<std::string> names;
  for (const auto* ports : {&c.inputs, &c.outputs})
    for (const auto& p : *ports) {
      EXPECT_FALSE(p.doc.empty()) << "port '" << p.name << "' has no doc";
      EXPECT_TRUE(names.insert((ports == &c.inputs ? "in:" : "out:") + p.name).second) << "duplicate port " << p.name;
    }
  for (const auto& p : c.outputs)
    if (!p.same_as.empty()) {
      EXPECT_GE(c.input_index(p.same_as), 0) << "output '" << p.name << "' same as unknown input";
    }
  for (const auto& p : c.outputs)
    if (!p.type_param.empty()) {
      const auto it = std::find_if(c.params.begin(), c.params.end(), [&](const ParamSpec& s) { return s.name == p.type_param; });
      EXPECT_TRUE(it != c.params.end() && it->type == ParamType::kString)
          << "output '" << p.name << "' is typed by '" << p.type_param << "', which is not a string parameter";
    }
  std::set<std::string> params;
  for (const auto& p : c.params) {
    EXPECT_TRUE(params.insert(p.name).second) << "duplicate parameter " << p.name;
    EXPECT_FALSE(p.doc.empty()) << "parameter '" << p.name << "' has no doc";
    if (p.default_value) {
      ParamValue v = *p.default_value;
      auto problem = check_param_value(p, v);
      EXPECT_FALSE(problem.has_value()) << "default of '" << p.name << "' fails its own range: " << problem.value_or("");
    }
  }
  EXPECT_TRUE(static_cast<bool>(entry.type.create)) << "no factory";
}

void ExpectSourceContract(const std::string& node_toml, std::size_t min_packets, const std::string& base_dir) {
  SCOPED_TRACE(node_toml);
  NodeRunner a(node_toml, base_dir), b(node_toml, base_dir);
  a.run();
  b.run();
  std::size_t total = 0;
  for (const auto& n : a.stats().nodes)
    if (n.name == "under_test") total = n.packets_out;
  EXPECT_GE(total, min_packets);
  const auto* entry = NodeRegistry::global().find([&] {
    const auto pos = node_toml.find('"');
    return node_toml.substr(pos + 1, node_toml.find('"', pos + 1) - pos - 1);
  }());
  ASSERT_NE(entry, nullptr);
  for (const auto& out : entry->type.contract.outputs) {
    const auto& pa = a.outputs(out.name);
    const auto& pb = b.outputs(out.name);
    ASSERT_EQ(pa.size(), pb.size()) << "port " << out.name << " differs between two runs";
    for (std::size_t i = 0; i < pa.size(); ++i) {
      if (i) {
        EXPECT_LT(pa[i - 1].timestamp(), pa[i].timestamp()) << "port " << out.name << " packet " << i;
      }
      EXPECT_EQ(pa[i].timestamp(), pb[i].timestamp());
      EXPECT_EQ(pa[i].type(), pb[i].type());
      if (pa[i].type()->csv_row) {
        std::vector<std::string> ra, rb;
        pa[i].type()->csv_row(pa[i].data(), ra);
        pb[i].type()->csv_row(pb[i].data(), rb);
        EXPECT_EQ(ra, rb) << "port " << out.name << " packet " << i << " differs between two runs";
      }
    }
  }
}

void ExpectPassthroughContract(const std::string& node_toml) {
  SCOPED_TRACE(node_toml);
  NodeRunner r(node_toml);
  std::vector<Packet> fed;
  for (int i = 0; i < 50; ++i) {
    fed.push_back(Packet::make(Timestamp(i) * 1000 + 7, msg::Scalar{i * 0.5}));
    r.feed("in", fed.back());
  }
  r.run();
  const auto& out = r.outputs("out");
  ASSERT_EQ(out.size(), fed.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].timestamp(), fed[i].timestamp());
    EXPECT_EQ(out[i].data(), fed[i].data()) << "payload was copied";
  }
}

}  // namespace skyfix::testing
