// fusion: odometry, visual GPS and GNSS in one filter. A thin adapter over
// estimators/fusion (FusionFilter).

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/fusion/fusion_filter.h"

namespace skyfix::fusion {
namespace {

class FusionNode final : public Node {
 public:
  struct Options : FusionOptions {
    int utm_zone = 0;
    double gnss_sigma_m = 3;
    double vgps_sigma_m = 5;
    static void declare(Schema<Options>& s) {
      FusionOptions::declare_fields(s);
      s.param("utm_zone", &Options::utm_zone).range(0, 60).doc("UTM zone of the filter and its output (0: the first fix's)");
      s.param("gnss_sigma_m", &Options::gnss_sigma_m)
          .range(0.01, 1e4)
          .unit("m")
          .doc("1-sigma of a GNSS fix that states no accuracy (h_std_m = 0); vertical: twice this");
      s.param("vgps_sigma_m", &Options::vgps_sigma_m)
          .range(0.01, 1e4)
          .unit("m")
          .doc("1-sigma of a visual GPS fix without a covariance");
    }
  };
  static constexpr const char* kType = "fusion";
  static void declare(ContractBuilder& c) {
    c.doc("EKF over odometry (relative), visual GPS and GNSS (absolute), with gates and GNSS spoofing checks")
        .description("State: ENU position, velocity, heading, the attitude's heading bias, and a clone of the "
                     "previous frame's position for relative odometry. Every measurement is gated (Mahalanobis); "
                     "GNSS that keeps disagreeing while visual GPS agrees is flagged and dropped until it agrees "
                     "again; late measurements inside late_window_s are replayed. Emits at every odometry frame "
                     "(at every fix when no odometry is connected). See estimators/fusion/fusion_filter.h and "
                     "docs/fusion.md.")
        .input<msg::Displacement>("odometry", InputPolicy::kAny, "frame-to-frame displacements (homography_odometry.delta)", true)
        .lossless()
        .input<msg::PoseEstimate>("vgps", InputPolicy::kAny, "absolute fixes from visual GPS (tile_matcher.fix)", true)
        .input<msg::GnssFix>("gnss", InputPolicy::kAny, "GNSS fixes", true)
        .output<msg::PoseEstimate>("pose", "the fused pose with covariance (reason says when GNSS is flagged)");
  }
  FusionNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), f_(o) {}

  void process(const InputSet& in, Outputs& out) override {
    const Timestamp t = in.timestamp();
    const std::size_t port = in.trigger_port();

    if (port == 0) {
      f_.add_odometry(t, in.get<msg::Displacement>(0));
      odometry_connected_ = true;
    } else if (port == 1) {
      const auto& v = in.get<msg::PoseEstimate>(1);
      if (v.status != msg::FixStatus::kOk || !std::isfinite(v.lat_deg)) return;
      PositionFix fix;
      fix.enu.head<2>() = to_enu(v.lat_deg, v.lon_deg);
      const Eigen::Matrix2d c = v.covariance_enu.topLeftCorner<2, 2>();
      fix.covariance = Eigen::Matrix3d::Identity() * 1e4;
      fix.covariance.topLeftCorner<2, 2>() =
          c.allFinite() ? c : Eigen::Matrix2d::Identity() * o_.vgps_sigma_m * o_.vgps_sigma_m;
      // The height above ground (from the scale or the 3D pose) with the map's ground under
      // the fix; an altitude alone from a matcher that gives no height above ground.
      if (std::isfinite(v.agl_m) && std::isfinite(v.covariance_enu(2, 2))) {
        fix.has_height = false;
        fix.agl_m = v.agl_m;
        const double gv = std::isfinite(v.ground_sigma_m) ? v.ground_sigma_m * v.ground_sigma_m : 0;
        fix.agl_var = std::max(1e-4, v.covariance_enu(2, 2) - gv);  // the fix's vertical variance less its ground's
        if (std::isfinite(v.ground_alt_m) && std::isfinite(v.ground_sigma_m)) {
          fix.ground_m = v.ground_alt_m;
          fix.ground_var = std::max(1e-4, gv);
          fix.ground_stated = v.ground_source == "stated";
        }
      } else {
        fix.has_height = std::isfinite(v.alt_m) && std::isfinite(v.covariance_enu(2, 2));
        if (fix.has_height) {
          fix.enu.z() = v.alt_m;
          fix.covariance(2, 2) = v.covariance_enu(2, 2);
        }
      }
      if (std::isfinite(v.heading_deg) && std::isfinite(v.heading_var_deg2)) {
        fix.heading_rad = geo::heading_deg_to_enu_yaw_rad(v.heading_deg);
        fix.heading_var = v.heading_var_deg2 * std::pow(M_PI / 180, 2);
      }
      const bool was = f_.ground_flagged();
      add_fix(t, FusionFilter::Source::kVgps, fix);
      if (f_.ground_flagged() && !was)
        SKYFIX_LOG_WARN("{}: the stated ground height ({:.1f} m, map.ground_alt_m) disagrees with the ground learned from "
                        "GNSS and the barometer ({:.1f} +- {:.1f} m) by {:.1f} m at t = {:.1f} s: it is not used; set the "
                        "right height, or a dem, or leave ground_alt_m unset and the fusion learns it",
                        name_, v.ground_alt_m, f_.ground_height(), std::sqrt(f_.ground_variance()), f_.ground_flag_m(),
                        t * 1e-9);
    } else {
      const auto& g = in.get<msg::GnssFix>(2);
      if (g.fix_type < 2) return;
      PositionFix fix;
      fix.enu << to_enu(g.lat_deg, g.lon_deg), g.alt_m;
      const double h = g.h_std_m > 0 ? g.h_std_m : o_.gnss_sigma_m;
      const double v = g.v_std_m > 0 ? g.v_std_m : 2 * o_.gnss_sigma_m;
      fix.covariance = Eigen::Vector3d(h * h, h * h, v * v).asDiagonal();
      fix.has_height = g.fix_type >= 3;
      const bool was_flagged = f_.gnss_flagged();
      add_fix(t, FusionFilter::Source::kGnss, fix);
      if (f_.gnss_flagged() != was_flagged)
        SKYFIX_LOG_WARN("{}: GNSS {} at t = {:.1f} s", name_,
                     f_.gnss_flagged() ? "flagged (disagrees with visual GPS: spoofed or jammed)" : "agrees again",
                     t * 1e-9);
    }
    // Emitted at once: a fix stamped at exactly this frame's time that the engine delivers after
    // the odometry shows in the next frame's pose (a later emission would be behind the bound).
    // Before the first displacement, fixes emit: a second fix at the same time (GNSS and visual
    // GPS on one frame) is in the next pose, not a second pose at a time already emitted.
    if ((port == 0 || !odometry_connected_) && f_.initialized() && t > last_emitted_) {
      out.emit(0, Packet::make(t, pose()));
      last_emitted_ = t;
    }
  }

  void close(Outputs&) override {
    const FusionCounts& c = f_.counts();
    SKYFIX_LOG_INFO(
        "{}: odometry {} (rejected {}, invalid {}, velocity restarts {}), visual GPS {} (rejected {}; heights {}, "
        "rejected {}; above ground {}, rejected {}; map ground {}, rejected {}; stated ground flagged {}), GNSS {} "
        "(rejected {}, dropped while flagged {}, flag events {}, resets {}), re-initializations {}, late replayed {}, "
        "late dropped {}",
        name_, c.odometry, c.odometry_rejected, c.odometry_invalid, c.odometry_resets, c.vgps, c.vgps_rejected,
        c.vgps_height, c.vgps_height_rejected, c.vgps_agl, c.vgps_agl_rejected, c.ground, c.ground_rejected,
        c.stated_ground_flagged, c.gnss, c.gnss_rejected, c.gnss_dropped_flagged, c.gnss_flag_events,
        c.gnss_resets, c.reinitializations, c.late_replayed, c.late_dropped);
  }

 private:
  // The filter's add_fix, and a warning when it re-initialized on that fix.
  void add_fix(Timestamp t, FusionFilter::Source source, const PositionFix& fix) {
    const int before = f_.counts().reinitializations;
    f_.add_fix(t, source, fix);
    if (f_.counts().reinitializations != before)
      SKYFIX_LOG_WARN("{}: re-initialized at t = {:.1f} s: GNSS and visual GPS agree with each other, not with the filter",
                   name_, t * 1e-9);
  }

  Eigen::Vector2d to_enu(double lat, double lon) {
    if (zone_ == 0) zone_ = o_.utm_zone > 0 ? o_.utm_zone : geo::to_utm({lat, lon}).zone;
    const geo::UtmCoord u = geo::to_utm({lat, lon}, zone_);
    north_ = u.north;
    return {u.easting_m, u.northing_m};
  }

  msg::PoseEstimate pose() const {
    msg::PoseEstimate p;
    p.status = msg::FixStatus::kOk;
    p.source = kType;
    const Eigen::Vector3d x = f_.position();
    p.east_m = x.x();
    p.north_m = x.y();
    p.alt_m = x.z();
    p.utm_zone = zone_;
    p.north_hemisphere = north_;
    const geo::LatLon ll = geo::from_utm({x.x(), x.y(), zone_, north_});
    p.lat_deg = ll.lat_deg;
    p.lon_deg = ll.lon_deg;
    p.heading_deg = geo::enu_yaw_rad_to_heading_deg(f_.heading_rad());
    p.heading_var_deg2 = f_.heading_variance() * std::pow(180 / M_PI, 2);
    p.covariance_enu = f_.position_covariance();
    p.velocity_enu = f_.velocity();
    if (f_.ground_known()) {  // the ground the filter holds under the vehicle
      p.ground_alt_m = f_.ground_height();
      p.ground_sigma_m = std::sqrt(f_.ground_variance());
      p.agl_m = x.z() - p.ground_alt_m;
      p.ground_source = "fusion";
    }
    if (f_.gnss_flagged()) p.reason = "GNSS flagged: disagrees with visual GPS";
    return p;
  }

  Options o_;
  std::string name_;
  FusionFilter f_;
  bool odometry_connected_ = false;
  Timestamp last_emitted_ = kTimestampMin;
  int zone_ = 0;
  bool north_ = true;
};

}  // namespace
}  // namespace skyfix::fusion

SKYFIX_PLUGIN(fusion, "0.1.0", "MIT", "sensor fusion: EKF over odometry, visual GPS and GNSS with integrity checks",
              skyfix::make_node_type<skyfix::fusion::FusionNode>())
