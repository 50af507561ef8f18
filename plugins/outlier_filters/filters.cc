// Outlier filters: ransac (OpenCV's robust estimators) and fgm (Feature Group Matching).
// Both mark inliers on the Matches they pass on and emit the fitted Homography.
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/fgm/fgm.h"
#include "skyfix/estimators/geometry/robust_fit.h"
#include "skyfix/estimators/matching/matcher.h"

namespace skyfix::outlier_filters {
namespace {

void declare_ports(ContractBuilder& c, const char* doc) {
  c.doc(doc)
      .input<msg::Matches>("matches", InputPolicy::kAny, "putative matches")
      .output<msg::Matches>("matches", "the same matches with inlier_mask set (earlier masks are respected)")
      .output<msg::Homography>("homography", "query -> train model fitted to the inliers (valid = false when none)");
}

msg::Homography to_msg(const FitResult& r, std::size_t n) {
  msg::Homography h;
  h.H = r.H;
  h.valid = r.ok;
  h.inliers = r.n_inliers;
  h.matches = static_cast<int>(n);
  return h;
}

class Ransac final : public Node {
 public:
  using Options = RobustFitOptions;
  static constexpr const char* kType = "ransac";
  static void declare(ContractBuilder& c) {
    declare_ports(c, "robust model fit (RANSAC, RHO, LMEDS, USAC variants) marking inliers");
  }
  Ransac(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    msg::Matches m = in.get<msg::Matches>(0);
    const auto [a, b] = matched_points(m.query, m.train, m.matches);
    // Only matches an earlier filter kept take part.
    FitResult r = robust_fit_subset(a, b, m.inlier_mask, o_);
    m.inlier_mask = r.inliers;
    out.emit(1, Packet::make(in.timestamp(), to_msg(r, a.size())));
    out.emit(0, Packet::make(in.timestamp(), std::move(m)));
  }

 private:
  Options o_;
};

class Fgm final : public Node {
 public:
  struct Options : FgmOptions {
    std::string fit = "lmeds";
    double threshold_px = 3.0;
    static void declare(Schema<Options>& s) {
      s.param<int>("group_size", &Options::group_size).range(3, 256).doc("K: matches in a feature's group");
      s.param<int>("rings", &Options::rings).range(1, 16).doc("M: rings cut by the circles rho = d/r = 1/i");
      s.param<int>("sectors", &Options::sectors).range(1, 64).doc("L: radial half-lines from the reference");
      s.param<int>("references", &Options::references).range(1, 64).doc("R: group members tried as the reference P");
      s.param<int>("min_agreeing", &Options::min_agreeing)
          .range(1, 256)
          .doc("agreeing members needed to keep a match (last pass)");
      s.param<int>("passes", &Options::passes).range(1, 10).doc("passes with tightening thresholds");
      s.param("fit", &Options::fit)
          .choices({"lmeds", "ransac", "none"})
          .doc("model fitted to FGM's survivors: lmeds (no RANSAC at all), ransac (FGM before RANSAC), none");
      s.param("threshold_px", &Options::threshold_px).range(0.1, 100).unit("px").doc("inlier threshold of the fit");
    }
  };
  static constexpr const char* kType = "fgm";
  static void declare(ContractBuilder& c) {
    declare_ports(c, "Feature Group Matching: keeps matches whose neighbours' layout agrees (docs/fgm.md)");
  }
  Fgm(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    msg::Matches m = in.get<msg::Matches>(0);
    const auto [a, b] = matched_points(m.query, m.train, m.matches);
    std::vector<unsigned char> keep = fgm_filter(a, b, o_);
    if (!m.inlier_mask.empty())
      for (std::size_t i = 0; i < keep.size(); ++i) keep[i] &= m.inlier_mask[i];
    FitResult r;
    if (o_.fit != "none") {
      RobustFitOptions f;
      f.method = o_.fit;
      f.threshold_px = o_.threshold_px;
      r = robust_fit_subset(a, b, keep, f);
      if (r.ok) keep = r.inliers;  // the fit may reject a few more; without one FGM's decision stands
    } else {
      for (auto k : keep) r.n_inliers += k;
    }
    m.inlier_mask = keep;
    out.emit(1, Packet::make(in.timestamp(), to_msg(r, a.size())));
    out.emit(0, Packet::make(in.timestamp(), std::move(m)));
  }

 private:
  Options o_;
};

}  // namespace
}  // namespace skyfix::outlier_filters

SKYFIX_PLUGIN(outlier_filters, "0.1.0", "MIT", "outlier filters: RANSAC family and Feature Group Matching",
              skyfix::make_node_type<skyfix::outlier_filters::Ransac>(),
              skyfix::make_node_type<skyfix::outlier_filters::Fgm>())
