// vehicle_sim: a simulated multirotor in the loop. It flies either a flight plan (a leader) or
// the Setpoints that come back on its feedback port (a follower), and renders what it senses
// as it flies: the downward camera from the world raster, attitude, barometer, GNSS and the
// truth. The dynamics are sensors/sim/vehicle.h; the camera is sensors/sim/renderer.h; the
// path, limits and sensor noise are sensors/sim's options. Over 250 lines: the step that emits
// six streams at their rates, and the feedback that turns a Setpoint into a command.

#include <cmath>

#include "skyfix/core/base/log.h"
#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/sensor_noise.h"
#include "skyfix/sensors/sim/vehicle.h"

namespace skyfix::sim {
namespace {

namespace fs = std::filesystem;

class VehicleSim final : public Node {
 public:
  // The path's shape, the autopilot's limits and the sensors' noise are the libraries' own
  // options (sensors/sim/trajectory.h, vehicle.h, sensor_noise.h), with a small multirotor's
  // defaults for the path.
  struct Options : FlightPlanOptions, VehicleLimits, VehicleSensorNoise {
    fs::path world, rig;
    std::string camera = "down";
    double ground_alt_m = 400;
    bool wait_for_go = false;
    double duration_s = 0;
    double step_hz = 50, camera_rate_hz = 5, gnss_rate_hz = 5;
    int seed = 1;
    std::string start_utc = "2026-06-01T10:00:00Z";  // or "now"
    Options() {
      plan = "setpoints";
      altitude_m = 10, speed_mps = 1.5, length_m = 40, width_m = 40;
    }

    static void declare(Schema<Options>& s) {
      s.param("world", &Options::world).reads_file().required().doc("the GeoTIFF the vehicle flies over (a simulated world.tif)");
      s.param("rig", &Options::rig).reads_file().required().doc("rig file with the camera ([camera.NAME], q_body_camera)");
      s.param("camera", &Options::camera).doc("which camera of the rig looks down");
      s.param("ground_alt_m", &Options::ground_alt_m)
          .range(-500, 9000)
          .unit("m")
          .doc("ellipsoidal height of the ground plane: GNSS altitude = ground_alt_m + height above ground");
      s.template param<std::string>("plan", &FlightPlanOptions::plan)
          .choices({"setpoints", "zpath", "lawnmower", "waypoints", "hover"})
          .doc("setpoints: fly the Setpoints on the feedback port (a follower); otherwise fly this flight "
               "plan (a leader; a hold Setpoint pauses it)");
      FlightPlanOptions::declare_path_fields(s);
      s.param("wait_for_go", &Options::wait_for_go)
          .doc("plan: hover at the start until the first follow Setpoint (the swarm's start handshake)");
      s.param("duration_s", &Options::duration_s)
          .range(0, 1e6)
          .unit("s")
          .doc("when the run ends, seconds after the first step; 0: when the plan has been flown, however long it "
               "held (setpoints need a duration)");
      s.param("step_hz", &Options::step_hz).range(1, 1000).unit("Hz").doc("dynamics, attitude and barometer rate");
      s.param("camera_rate_hz", &Options::camera_rate_hz)
          .range(0.1, 1000)
          .unit("Hz")
          .doc("frame rate (step_hz must be a multiple)");
      s.param("gnss_rate_hz", &Options::gnss_rate_hz).range(0, 1000).unit("Hz").doc("GNSS rate; 0: no GNSS");
      VehicleLimits::declare_fields(s);
      VehicleSensorNoise::declare_fields(s);
      s.param("seed", &Options::seed).min(0).doc("noise seed");
      s.param("start_utc", &Options::start_utc)
          .doc("the time of the first step (ISO 8601 UTC), or \"now\": the system clock when the node is made "
               "(with [executor] clock = \"utc\", for agents in separate processes)");
    }
    void validate(std::vector<std::string>& problems) const {
      if (plan == "setpoints" && duration_s <= 0) problems.push_back("plan \"setpoints\" needs duration_s > 0");
      const double k = step_hz / camera_rate_hz;
      if (std::abs(k - std::round(k)) > 1e-9) problems.push_back("step_hz must be a multiple of camera_rate_hz");
      if (gnss_rate_hz > 0 && std::abs(step_hz / gnss_rate_hz - std::round(step_hz / gnss_rate_hz)) > 1e-9)
        problems.push_back("step_hz must be a multiple of gnss_rate_hz");
      if (start_utc != "now" && !parse_iso8601_utc(start_utc)) problems.push_back("start_utc: not an ISO 8601 UTC time: " + start_utc);
      if (plan == "waypoints" && (waypoints.size() < 3 || waypoints.size() % 3 != 0))
        problems.push_back("plan \"waypoints\" needs waypoints = [e1, n1, u1, ...] (a multiple of three)");
    }
  };
  static constexpr const char* kType = "vehicle_sim";
  static void declare(ContractBuilder& c) {
    c.doc("a simulated multirotor in the loop: flies a plan or the Setpoints fed back to it, and renders its "
          "camera, attitude, barometer, GNSS and truth")
        .description(
            "The dynamics (sensors/sim/vehicle.h): the autopilot tracks v = v_sp + position_gain (p_sp - p), "
            "limited to max_speed_mps and max_climb_mps, through a first-order velocity lag with its "
            "acceleration limited; yaw turns at max_yaw_rate_deg_s at most; the attitude is a multirotor's "
            "(body -z along the thrust), so the camera tilts as the vehicle accelerates. A hold Setpoint "
            "hovers; before any Setpoint a follower hovers at its start. Setpoints in UTM are taken in the "
            "world's zone. Every step emits one batch: attitude and barometer each step, the frame and GNSS "
            "at their rates, and the truth (source \"truth\") each step. Connect `setpoint` as a back edge: "
            "back_edges = [\"setpoint\"].")
        .input<msg::Setpoint>("setpoint", InputPolicy::kFeedback,
                              "commands from the follower (swarm_follower), or hold/go for a leader", true)
        .output<msg::Image>("image", "the downward camera's frame (focal_px set)")
        .output<msg::Attitude>("attitude", "the autopilot's attitude, with attitude_sigma_deg of error")
        .output<msg::BaroSample>("baro", "height above the ground plane, with baro_sigma_m of noise")
        .output<msg::GnssFix>("gnss", "GNSS position (none when gnss_rate_hz = 0)")
        .output<msg::PoseEstimate>("truth", "the true position, heading, pitch, roll and velocity (UTM), for evaluation");
  }

  VehicleSim(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), rng_(std::uint64_t(o.seed) + 101) {
    map_ = std::make_shared<const GeoRaster>(GeoRaster::load(o.world));
    cam_ = load_rig_camera(o.rig, o.camera);
    mount_ = load_rig_mounts(o.rig).at(o.camera);
    renderer_ = std::make_unique<Renderer>(map_, cam_);
    center_ = map_->pixel_to_crs({(map_->width() - 1) / 2.0, (map_->height() - 1) / 2.0});
    zone_ = map_->utm_zone();
    north_ = map_->pixel_to_latlon({(map_->width() - 1) / 2.0, (map_->height() - 1) / 2.0}).lat_deg >= 0;
    if (o.start_utc != "now") epoch_ = *parse_iso8601_utc(o.start_utc);
    if (o.plan != "setpoints") {
      FlightPlanOptions f = o;
      f.start_utc = FlightPlanOptions{}.start_utc;  // the plan's clock is the node's (epoch_)
      f.pause_s = 0, f.hover_s = o.duration_s;
      plan_ = make_flight(f);
      end_s_ = o.duration_s > 0 ? o.duration_s : plan_->duration();
      going_ = !o.wait_for_go;
    } else {
      end_s_ = o.duration_s;
    }
    vehicle_ = std::make_unique<Multirotor>(Eigen::Vector3d(o.start_east_m, o.start_north_m, o.altitude_m),
                                            geo::heading_deg_to_enu_yaw_rad(o.heading_deg), o);
    camera_every_ = static_cast<int>(std::lround(o.step_hz / o.camera_rate_hz));
    gnss_every_ = o.gnss_rate_hz > 0 ? static_cast<int>(std::lround(o.step_hz / o.gnss_rate_hz)) : 0;
  }

  void feedback(std::size_t, const Packet& p) override {
    const auto& sp = p.get<msg::Setpoint>();
    const bool hold = sp.mode == "hold";
    if (hold != holding_ || !commanded_)  // every change, and the first command
      SKYFIX_LOG_INFO("{}: {} at t = {:.2f} s{}", name_, hold ? "holding" : (plan_ ? "flying the plan" : "following"),
                      k_ / o_.step_hz, hold && !sp.reason.empty() ? ": " + sp.reason : "");
    holding_ = hold;
    commanded_ = true;
    if (plan_) {
      going_ = going_ || !hold;
      return;
    }
    VehicleCommand c;
    c.hold = hold;
    if (!hold) {
      if (sp.utm_zone != 0 && sp.utm_zone != zone_) {
        c.hold = true;
        SKYFIX_LOG_WARN("{}: a setpoint in UTM zone {} (the world is in zone {}): holding", name_, sp.utm_zone, zone_);
      }
      const Eigen::Vector2d offset = sp.utm_zone != 0 ? center_ : Eigen::Vector2d::Zero();
      c.position = Eigen::Vector3d(sp.east_m - offset.x(), sp.north_m - offset.y(), sp.up_m - o_.ground_alt_m);
      c.velocity = sp.velocity_enu;
      c.yaw_enu = std::isfinite(sp.heading_deg) ? geo::heading_deg_to_enu_yaw_rad(sp.heading_deg) : NAN;
      c.time_s = ns_to_seconds(p.timestamp() - epoch_);  // carried forward to now by its velocity
    }
    vehicle_->command(c);
  }

  bool produce(Outputs& out) override {
    if (k_ == 0 && o_.start_utc == "now") {  // when the run starts, not when the maps were loading
      epoch_ = utc_now_ns() / 1'000'000 * 1'000'000;  // whole milliseconds
    }
    const double dt = 1.0 / o_.step_hz;
    const double t_s = k_ * dt;
    const Timestamp t = epoch_ + static_cast<Timestamp>(std::llround(t_s * 1e9));
    TrajectoryState s;
    if (plan_) {
      if (k_ > 0 && going_ && !holding_) plan_t_ += dt;
      s = plan_->state(std::min(plan_t_, plan_->duration()));
      if (!going_ || holding_) s.v.setZero(), s.a.setZero();
    } else {
      if (k_ > 0) vehicle_->step(dt);
      s = vehicle_->state();
    }

    // Attitude, barometer and GNSS with white errors (sensors/sim/sensor_noise.h).
    out.emit("attitude", t, msg::Attitude{o_.attitude(s.q_world_body, rng_)});
    out.emit("baro", t, msg::BaroSample{o_.baro(s.p.z(), rng_), 0});

    if (gnss_every_ > 0 && k_ % gnss_every_ == 0) {
      const Eigen::Vector3d p = o_.gnss(s.p, rng_);
      const geo::LatLon ll = latlon(p);
      msg::GnssFix g;
      g.lat_deg = ll.lat_deg, g.lon_deg = ll.lon_deg, g.alt_m = p.z() + o_.ground_alt_m;
      g.h_std_m = o_.gnss_sigma_m, g.v_std_m = 2 * o_.gnss_sigma_m, g.num_sats = 12;
      out.emit("gnss", t, g);
    }
    if (k_ % camera_every_ == 0) {
      Photometry ph;
      ph.noise_sigma = o_.pixel_noise;
      msg::Image img;
      img.pixels = renderer_->render(CameraPose{s.q_world_body * mount_, s.p}, ph, rng_);
      img.camera_id = o_.camera;
      img.source = name_ + ":" + std::to_string(frame_++);
      img.focal_px = cam_->fx();
      out.emit("image", t, img);
    }

    msg::PoseEstimate truth;
    truth.status = msg::FixStatus::kOk;
    truth.source = "truth";
    const geo::LatLon ll = latlon(s.p);
    truth.lat_deg = ll.lat_deg, truth.lon_deg = ll.lon_deg, truth.alt_m = s.p.z() + o_.ground_alt_m;
    truth.east_m = center_.x() + s.p.x(), truth.north_m = center_.y() + s.p.y();
    truth.utm_zone = zone_, truth.north_hemisphere = north_;
    truth.heading_deg = geo::enu_yaw_rad_to_heading_deg(s.yaw_enu);
    const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(s.q_world_body);
    truth.pitch_deg = ypr.y(), truth.roll_deg = ypr.z();
    truth.velocity_enu = s.v;
    truth.covariance_enu.setZero();
    truth.heading_var_deg2 = 0;
    out.emit("truth", t, truth);

    ++k_;
    // A plan ends when it has been flown (holds do not count); setpoints at duration_s.
    if (plan_ && o_.duration_s <= 0) return plan_t_ < end_s_;
    return k_ * dt <= end_s_ + 1e-9;
  }

 private:
  geo::LatLon latlon(const Eigen::Vector3d& p) const {
    return geo::from_utm({center_.x() + p.x(), center_.y() + p.y(), zone_, north_});
  }

  Options o_;
  std::string name_;
  Rng rng_;
  std::shared_ptr<const GeoRaster> map_;
  std::shared_ptr<const CameraModel> cam_;
  Eigen::Quaterniond mount_;
  std::unique_ptr<Renderer> renderer_;
  std::shared_ptr<const Trajectory> plan_;
  std::unique_ptr<Multirotor> vehicle_;
  Eigen::Vector2d center_;
  int zone_ = 0;
  bool north_ = true;
  Timestamp epoch_ = 0;
  double end_s_ = 0, plan_t_ = 0;
  bool going_ = true, holding_ = false, commanded_ = false;
  std::int64_t k_ = 0, frame_ = 0;
  int camera_every_ = 1, gnss_every_ = 0;
};

}  // namespace

NodeType cage_sim_type();  // cage_sim.cc

}  // namespace skyfix::sim

SKYFIX_PLUGIN(sim, "0.1.0", "MIT", "simulated vehicles in the loop (fly from setpoints, render their sensors) and the ground tracker's cage",
              skyfix::make_node_type<skyfix::sim::VehicleSim>(), skyfix::sim::cage_sim_type())
