// Direct georeferencing in pipelines: helmert_fit (a 7-parameter transform from one position
// stream onto another, with formal errors) and blur_gate (frames passed only when sharp).
// Thin adapters over estimators/georef (helmert.h, blur.h); the batch job is `skyfix georef`.

#include <fstream>
#include <memory>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/georef/blur.h"
#include "skyfix/estimators/georef/helmert.h"

namespace skyfix::georef {
namespace {

class HelmertFit final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    std::string loss = "none";
    double robust_scale = 2.0;
    double outlier_sigma = 3.0;
    double prior_sigma_m = 0;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).writes_file()
          .required()
          .doc(
              "result as JSON (the transform, its 1-sigma errors, sigma0, every residual); a text report beside it "
              "(.txt)");
      s.param("loss", &Options::loss).choices({"none", "huber", "cauchy"}).doc("robust loss against outlying pairs");
      s.param("robust_scale", &Options::robust_scale)
          .range(0.1, 100)
          .doc("loss scale, in units of the residuals' robust sigma (1.4826 MAD)");
      s.param("outlier_sigma", &Options::outlier_sigma).range(0.5, 100).doc("a pair is flagged above this many sigma0");
      s.param("prior_sigma_m", &Options::prior_sigma_m)
          .min(0)
          .unit("m")
          .doc("known 1-sigma per coordinate of the targets; 0: the a posteriori sigma0 scales the errors");
    }
  };
  static constexpr const char* kType = "helmert_fit";
  static void declare(ContractBuilder& c) {
    c.doc("fits a 7-parameter Helmert transform from estimated positions onto reference fixes (formal errors)")
        .description(
            "Each ok estimate on `from` is paired with `to` interpolated at its time; at the end of the run "
            "the transform to = T + s R from is fitted by least squares (Ceres) in UTM of the first pair, "
            "with formal 1-sigma errors from its covariance, and written to `path`. Use it to align an "
            "odometry track to GNSS, or to compare a localizer with survey truth. See "
            "estimators/georef/helmert.h.")
        .input<msg::PoseEstimate>("from", InputPolicy::kAny, "positions to transform (odometry, visual GPS, fusion)")
        .input<msg::GnssFix>("to", InputPolicy::kInterpolate, "reference positions, interpolated at each estimate");
  }
  HelmertFit(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}

  void process(const InputSet& in, Outputs&) override {
    const auto& p = in.get<msg::PoseEstimate>(0);
    if (p.status != msg::FixStatus::kOk || !std::isfinite(p.lat_deg) || !in.has(1)) return;
    const auto& g = in.get<msg::GnssFix>(1);
    const geo::UtmCoord a = geo::to_utm({p.lat_deg, p.lon_deg}, zone_ > 0 ? zone_ : -1);
    if (zone_ <= 0) zone_ = a.zone;
    const geo::UtmCoord b = geo::to_utm({g.lat_deg, g.lon_deg}, zone_);
    from_.emplace_back(a.easting_m, a.northing_m, std::isfinite(p.alt_m) ? p.alt_m : 0.0);
    to_.emplace_back(b.easting_m, b.northing_m, g.alt_m);
  }
  void close(Outputs&) override {
    if (from_.size() < 3) {
      SKYFIX_LOG_WARN("{}: {} position pairs; a Helmert fit needs at least 3, nothing written", name_, from_.size());
      return;
    }
    HelmertOptions ho{o_.loss, o_.robust_scale, o_.prior_sigma_m, o_.outlier_sigma};
    HelmertResult h;
    try {
      h = fit_helmert(from_, to_, ho);
    } catch (const Error& e) {
      SKYFIX_LOG_WARN("{}: {}", name_, e.what());
      return;
    }
    std::filesystem::create_directories(std::filesystem::absolute(o_.path).parent_path());
    std::ofstream(o_.path) << helmert_json(h, {});
    std::filesystem::path txt = o_.path;
    std::ofstream(txt.replace_extension(".txt")) << helmert_report(h, {});
    SKYFIX_LOG_INFO("{}: {} pairs, shift {:.3f} {:.3f} {:.3f} m, scale {:.1f} ppm, sigma0 {:.3f} m -> {}", name_,
                    from_.size(), h.shift_at_centroid.x(), h.shift_at_centroid.y(), h.shift_at_centroid.z(),
                    (h.scale - 1) * 1e6, h.sigma0_m, o_.path.string());
  }

 private:
  Options o_;
  std::string name_;
  int zone_ = 0;
  std::vector<Eigen::Vector3d> from_, to_;
};

class BlurGate final : public Node {
 public:
  struct Options {
    double max_blur = 0.35;
    static void declare(Schema<Options>& s) {
      s.param("max_blur", &Options::max_blur)
          .range(0, 1)
          .doc("frames whose Crete et al. (2007) blur exceeds this are dropped");
    }
  };
  static constexpr const char* kType = "blur_gate";
  static void declare(ContractBuilder& c) {
    c.doc("passes only frames sharper than max_blur (the Crete et al. 2007 no-reference blur metric)")
        .description(
            "0 is sharp, 1 is blurred; the direct georeferencing paper keeps photos at or below 0.35. The "
            "metric of every frame goes out on `blur`, kept or not. See estimators/georef/blur.h.")
        .input<msg::Image>("image", InputPolicy::kAny, "frames")
        .output<msg::Image>("image", "the frames at or below max_blur")
        .output<msg::Scalar>("blur", "every frame's blur metric");
  }
  BlurGate(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}
  void process(const InputSet& in, Outputs& out) override {
    const auto& img = in.get<msg::Image>(0);
    const double b = crete_blur(img.pixels);
    out.emit("blur", in.timestamp(), msg::Scalar{b});
    if (b <= o_.max_blur) {
      out.emit("image", in[0]);  // the same packet: no copy of the pixels
      ++kept_;
    } else {
      ++dropped_;
      SKYFIX_LOG_DEBUG("{}: {} dropped, blur {:.3f} > {:.3f}", name_, img.source, b, o_.max_blur);
    }
  }
  void close(Outputs&) override { SKYFIX_LOG_INFO("{}: {} frames kept, {} too blurred", name_, kept_, dropped_); }

 private:
  Options o_;
  std::string name_;
  int kept_ = 0, dropped_ = 0;
};

}  // namespace
}  // namespace skyfix::georef

SKYFIX_PLUGIN(georef, "0.1.0", "MIT", "direct georeferencing in pipelines: Helmert fitting, blur gate",
              skyfix::make_node_type<skyfix::georef::HelmertFit>(), skyfix::make_node_type<skyfix::georef::BlurGate>())
