#include "skyfix/sensors/sim/trajectory.h"

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/geodesy.h"

namespace skyfix::sim {
namespace {

double pdf(double x, double s) { return std::exp(-0.5 * x * x / (s * s)) / (s * std::sqrt(2 * M_PI)); }
double cdf(double x, double s) { return 0.5 * std::erfc(-x / (s * std::sqrt(2.0))); }
double psi(double x, double s) { return x * cdf(x, s) + s * s * pdf(x, s); }
double dpdf(double x, double s) { return -x / (s * s) * pdf(x, s); }

}  // namespace

Eigen::Matrix3d multirotor_attitude(const Eigen::Vector3d& a, double yaw) {
  const Eigen::Vector3d thrust = a + Eigen::Vector3d(0, 0, kGravity);  // a - g, g = (0, 0, -9.81)
  const Eigen::Vector3d z_body = -thrust.normalized();                 // FRD z: "down" of the vehicle
  const Eigen::Vector3d heading(std::cos(yaw), std::sin(yaw), 0);
  Eigen::Vector3d y_body = z_body.cross(heading).normalized();  // right
  Eigen::Vector3d x_body = y_body.cross(z_body);                // forward
  Eigen::Matrix3d r;
  r.col(0) = x_body;
  r.col(1) = y_body;
  r.col(2) = z_body;
  return r;
}


Eigen::Quaterniond Trajectory::attitude(double t) const {
  Eigen::Vector3d p, v, a;
  double yaw, yr, ya;
  kinematics(t, p, v, a, yaw, yr, ya);
  return Eigen::Quaterniond(multirotor_attitude(a, yaw));
}

TrajectoryState Trajectory::state(double t) const {
  TrajectoryState s;
  s.t = t;
  double yr, ya;
  kinematics(t, s.p, s.v, s.a, s.yaw_enu, yr, ya);
  const Eigen::Matrix3d r = multirotor_attitude(s.a, s.yaw_enu);
  s.q_world_body = Eigen::Quaterniond(r);
  // omega: R^T dR/dt = [omega]x, dR/dt by a 4th-order central difference.
  auto rot = [this](double tt) {
    Eigen::Vector3d p, v, a;
    double y, y1, y2;
    kinematics(tt, p, v, a, y, y1, y2);
    return multirotor_attitude(a, y);
  };
  const double h = 1e-3;
  const Eigen::Matrix3d dr = (-rot(t + 2 * h) + 8 * rot(t + h) - 8 * rot(t - h) + rot(t - 2 * h)) / (12 * h);
  const Eigen::Matrix3d w = r.transpose() * dr;
  s.omega_body = Eigen::Vector3d(w(2, 1) - w(1, 2), w(0, 2) - w(2, 0), w(1, 0) - w(0, 1)) / 2;
  s.specific_force_body = r.transpose() * (s.a + Eigen::Vector3d(0, 0, kGravity));
  return s;
}

SmoothPath::SmoothPath(const std::vector<Eigen::Vector3d>& points, double speed, double smoothing_s, double hover_s,
                       double start_hover_s, double end_hover_s, double initial_yaw)
    : sigma_(smoothing_s), sigma_yaw_(smoothing_s) {
  if (points.empty()) throw Error("a flight needs at least one point");
  if (!(speed > 0)) throw Error("flight speed must be positive");
  if (!(smoothing_s > 0)) throw Error("smoothing must be positive");
  p0_ = points.front();
  // Start time shifted so that the Gaussian's left tail (4 sigma) lies in the start hover.
  double t = std::max(start_hover_s, 4 * sigma_);
  Eigen::Vector3d v_prev = Eigen::Vector3d::Zero();
  double yaw_prev = initial_yaw;
  yaw0_ = initial_yaw;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector3d d = points[i + 1] - points[i];
    const double len = d.norm();
    if (len < 1e-9) continue;
    const Eigen::Vector3d v = d / len * speed;
    // Leg yaw: along the horizontal direction (vertical legs keep the previous yaw).
    double yaw = yaw_prev;
    if (std::hypot(d.x(), d.y()) > 1e-6) yaw = std::atan2(d.y(), d.x());
    corners_.push_back({t, v - v_prev, geo::wrap_pi(yaw - yaw_prev)});
    t += len / speed;
    corners_.push_back({t, -v, 0});  // arrive and stop (a pause of hover_s, possibly zero)
    t += hover_s;
    v_prev = Eigen::Vector3d::Zero();
    yaw_prev = yaw;
  }
  // Merge a stop followed immediately by a start into one velocity change at that corner.
  std::vector<Corner> merged;
  for (const auto& c : corners_) {
    if (!merged.empty() && std::abs(merged.back().t - c.t) < 1e-12) {
      merged.back().dv += c.dv;
      merged.back().dyaw += c.dyaw;
    } else {
      merged.push_back(c);
    }
  }
  corners_ = merged;
  duration_ = t + std::max(end_hover_s, 4 * sigma_);
}

void SmoothPath::kinematics(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a, double& yaw,
                            double& yaw_rate, double& yaw_accel) const {
  p = p0_;
  v.setZero();
  a.setZero();
  yaw = yaw0_;
  yaw_rate = yaw_accel = 0;
  for (const auto& c : corners_) {
    const double x = t - c.t;
    if (x < -9 * sigma_) break;  // later corners have no effect yet (their tails are below 1e-18)
    p += c.dv * psi(x, sigma_);
    v += c.dv * cdf(x, sigma_);
    a += c.dv * pdf(x, sigma_);
    yaw += c.dyaw * cdf(x, sigma_yaw_);
    yaw_rate += c.dyaw * pdf(x, sigma_yaw_);
    yaw_accel += c.dyaw * dpdf(x, sigma_yaw_);
  }
}

FollowerTrajectory::FollowerTrajectory(std::shared_ptr<const Trajectory> leader, double distance_m, double up_offset_m)
    : leader_(std::move(leader)), d_(distance_m), up_(up_offset_m) {}

void FollowerTrajectory::kinematics(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a, double& yaw,
                                    double& yaw_rate, double& yaw_accel) const {
  leader_->kinematics(t, p, v, a, yaw, yaw_rate, yaw_accel);
  // ENU yaw y: the leader's heading direction is (cos y, sin y) = [sin psi, cos psi] for compass psi.
  const Eigen::Vector3d dir(std::cos(yaw), std::sin(yaw), 0), ddir(-std::sin(yaw), std::cos(yaw), 0);
  p += -d_ * dir + Eigen::Vector3d(0, 0, up_);
  v += -d_ * yaw_rate * ddir;
  a += -d_ * (yaw_accel * ddir - yaw_rate * yaw_rate * dir);
}

void FlightPlanOptions::declare(Schema<FlightPlanOptions>& s) {
  s.param("plan", &FlightPlanOptions::plan)
      .choices({"lawnmower", "zpath", "hover", "waypoints"})
      .doc("lawnmower: parallel survey lines; zpath: a Z across the area; hover: stay at the start; "
           "waypoints: fly through `waypoints`");
  declare_path_fields(s);
  s.param("spacing_m", &FlightPlanOptions::spacing_m).range(1, 1e5).unit("m").doc("distance between survey lines");
  s.param("hover_s", &FlightPlanOptions::hover_s).range(0, 1e6).unit("s").doc("hover plan: how long to hover");
  s.param("pause_s", &FlightPlanOptions::pause_s).range(0, 1e6).unit("s").doc("pause at every waypoint or turn");
  s.param("max_duration_s", &FlightPlanOptions::max_duration_s).range(0, 1e6).unit("s").doc("cut the flight (0: whole plan)");
  s.param("start_utc", &FlightPlanOptions::start_utc)
      .doc("when the flight starts, ISO 8601 UTC (\"2026-06-01T10:00:00Z\"): every timestamp of the dataset is "
           "nanoseconds since the Unix epoch from here, so NMEA dates, GPX/KML times and file times are real");
}

void FlightPlanOptions::validate(std::vector<std::string>& problems) const {
  if (!parse_iso8601_utc(start_utc))
    problems.push_back("start_utc '" + start_utc + "' is not an ISO 8601 UTC time such as \"2026-06-01T10:00:00Z\"");
  if (plan == "waypoints" && (waypoints.size() < 6 || waypoints.size() % 3 != 0))
    problems.push_back("waypoints needs at least two east, north, up triples (a multiple of 3 numbers)");
}

std::shared_ptr<const Trajectory> make_flight(const FlightPlanOptions& o) {
  const double h = geo::heading_deg_to_enu_yaw_rad(o.heading_deg);
  const Eigen::Vector3d along(std::cos(h), std::sin(h), 0), across(std::sin(h), -std::cos(h), 0);
  const Eigen::Vector3d start(o.start_east_m, o.start_north_m, o.altitude_m);
  std::vector<Eigen::Vector3d> pts;
  if (o.plan == "hover") {
    return std::make_shared<SmoothPath>(std::vector<Eigen::Vector3d>{start}, o.speed_mps, o.smoothing_s, 0, o.hover_s,
                                        0, h);
  } else if (o.plan == "lawnmower") {
    const int lines = std::max(1, static_cast<int>(std::floor(o.width_m / o.spacing_m)) + 1);
    for (int i = 0; i < lines; ++i) {
      const Eigen::Vector3d base = start + across * (i * o.spacing_m);
      const Eigen::Vector3d a = base, b = base + along * o.length_m;
      if (i % 2 == 0) pts.insert(pts.end(), {a, b});
      else pts.insert(pts.end(), {b, a});
    }
  } else if (o.plan == "zpath") {
    pts = {start, start + along * o.length_m, start + across * o.width_m,
           start + across * o.width_m + along * o.length_m};
  } else {
    for (std::size_t i = 0; i + 2 < o.waypoints.size(); i += 3)
      pts.emplace_back(o.waypoints[i], o.waypoints[i + 1], o.waypoints[i + 2]);
  }
  const double yaw0 = pts.size() > 1 ? std::atan2((pts[1] - pts[0]).y(), (pts[1] - pts[0]).x()) : h;
  return std::make_shared<SmoothPath>(pts, o.speed_mps, o.smoothing_s, o.pause_s, 0, 0, yaw0);
}

}  // namespace skyfix::sim
