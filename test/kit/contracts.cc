#include "skyfix/test/kit/contracts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <set>

#include <opencv2/imgproc.hpp>

#include <random>

#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/sensors/sim/world.h"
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

namespace {
cv::Mat textured_frame(double angle_deg) {
  static const cv::Mat base = [] {
    sim::WorldOptions w;
    w.size_px = 640;
    w.gsd_m = 0.25;
    return sim::generate_world(w).image()(cv::Rect(0, 80, 640, 480)).clone();
  }();
  cv::Mat out;
  cv::warpAffine(base, out, cv::getRotationMatrix2D({320, 240}, angle_deg, 1.0), base.size());
  return out;
}
}  // namespace

void ExpectFeatureExtractorContract(const std::string& node_toml) {
  SCOPED_TRACE(node_toml);
  auto run = [&] {
    auto r = std::make_unique<NodeRunner>(node_toml);
    for (int i = 0; i < 3; ++i) {
      msg::Image img;
      img.pixels = textured_frame(i * 20.0);  // 20 and 40 degrees: black corners
      img.camera_id = "test";
      r->feed("image", Timestamp(i) * 100000000 + 5, img);
    }
    r->run();
    return r;
  };
  const auto a = run(), b = run();
  const auto& fa = a->outputs("features");
  const auto& fb = b->outputs("features");
  ASSERT_EQ(fa.size(), 3u) << "one Features per frame";
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].timestamp(), Timestamp(i) * 100000000 + 5);
    const auto& f = fa[i].get<msg::Features>();
    EXPECT_FALSE(f.extractor.empty());
    EXPECT_GT(f.keypoints.size(), 50u);
    EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
    EXPECT_EQ(f.image_size, cv::Size(640, 480));
    EXPECT_FALSE(f.image.pixels.empty()) << "the frame travels with its features";
    cv::Mat gray;
    cv::cvtColor(f.image.pixels, gray, cv::COLOR_BGR2GRAY);
    for (const auto& k : f.keypoints) {
      ASSERT_TRUE(k.pt.x >= 0 && k.pt.y >= 0 && k.pt.x < 640 && k.pt.y < 480) << k.pt;
      EXPECT_GT(gray.at<std::uint8_t>(int(k.pt.y), int(k.pt.x)), 8) << "a feature on the black border at " << k.pt;
    }
    const auto& g = fb[i].get<msg::Features>();
    ASSERT_EQ(g.keypoints.size(), f.keypoints.size()) << "deterministic";
    EXPECT_EQ(cv::norm(f.descriptors, g.descriptors, cv::NORM_INF), 0.0) << "deterministic";
  }
}

void ExpectOutlierFilterContract(const std::string& node_toml, double outlier_rate) {
  SCOPED_TRACE(node_toml + " (outliers " + std::to_string(outlier_rate) + ")");
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(0, 640), uy(0, 480), u01(0, 1);
  std::normal_distribution<float> noise(0, 0.5f);
  const cv::Matx33d H(1.1 * std::cos(0.4), -1.1 * std::sin(0.4), 120, 1.1 * std::sin(0.4), 1.1 * std::cos(0.4), -40,
                      0, 0, 1);
  msg::Matches m;
  m.query.extractor = m.train.extractor = "test";
  std::vector<unsigned char> truth;
  for (int i = 0; i < 600; ++i) {
    const cv::Point2f q(ux(rng), uy(rng));
    const bool inlier = u01(rng) >= outlier_rate;
    cv::Point2f t(ux(rng) * 1.2f, uy(rng) * 1.2f);
    if (inlier) {
      const cv::Vec3d p = H * cv::Vec3d(q.x, q.y, 1);
      t = {static_cast<float>(p[0] / p[2]) + noise(rng), static_cast<float>(p[1] / p[2]) + noise(rng)};
    }
    m.query.keypoints.emplace_back(q, 5.f);
    m.train.keypoints.emplace_back(t, 5.f);
    m.matches.emplace_back(i, i, 0.f);
    truth.push_back(inlier ? 1 : 0);
  }
  NodeRunner r(node_toml);
  r.feed("matches", 42, m);
  r.run();
  ASSERT_EQ(r.outputs("matches").size(), 1u);
  ASSERT_EQ(r.outputs("homography").size(), 1u);
  const auto& out = r.outputs("matches")[0].get<msg::Matches>();
  ASSERT_EQ(out.inlier_mask.size(), m.matches.size());
  int kept = 0, kept_in = 0, in = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    in += truth[i];
    kept += out.inlier_mask[i];
    kept_in += out.inlier_mask[i] && truth[i];
  }
  ASSERT_GT(kept, 0);
  EXPECT_GT(double(kept_in) / kept, double(in) / truth.size()) << "the inlier ratio rises";
  const auto& h = r.outputs("homography")[0].get<msg::Homography>();
  ASSERT_TRUE(h.valid);
  for (const cv::Point2f x : {cv::Point2f(50, 50), cv::Point2f(600, 430)}) {
    const cv::Vec3d e = H * cv::Vec3d(x.x, x.y, 1), g = h.H * cv::Vec3d(x.x, x.y, 1);
    EXPECT_LT(std::hypot(e[0] / e[2] - g[0] / g[2], e[1] / e[2] - g[1] / g[2]), 2.0);
  }
}

}  // namespace skyfix::testing
