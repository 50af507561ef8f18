#include "skyfix/sensors/sim/simulator.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <optional>

#include "skyfix/core/config/config.h"
#include "skyfix/core/config/sections.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/rng.h"
#include "skyfix/sensors/sim/sensor_noise.h"

namespace fs = std::filesystem;

namespace skyfix::sim {

void MapOptions::declare(Schema<MapOptions>& s) {
  s.param("path", &MapOptions::path).doc("fly over this GeoTIFF (any CRS; warped to UTM) instead of a generated world");
  s.param("ground_alt_m", &MapOptions::ground_alt_m).range(-500, 9000).unit("m").doc("ellipsoidal height of the ground plane");
}

void CameraSimOptions::declare(Schema<CameraSimOptions>& s) {
  s.param("model", &CameraSimOptions::model).choices({"pinhole", "fisheye"}).doc("camera model");
  s.param("width", &CameraSimOptions::width).range(16, 8192).unit("px").doc("image width");
  s.param("height", &CameraSimOptions::height).range(16, 8192).unit("px").doc("image height");
  s.param("fx", &CameraSimOptions::fx).range(1, 1e5).unit("px").doc("focal length, x");
  s.param("fy", &CameraSimOptions::fy).range(1, 1e5).unit("px").doc("focal length, y");
  s.param("cx", &CameraSimOptions::cx).unit("px").doc("principal point, x (pixel centres at integers)");
  s.param("cy", &CameraSimOptions::cy).unit("px").doc("principal point, y");
  s.param("distortion", &CameraSimOptions::distortion)
      .doc("pinhole: k1 k2 p1 p2 [k3]; fisheye: k1 k2 k3 k4; empty: none");
  s.param("rate_hz", &CameraSimOptions::rate_hz).range(0.01, 1000).unit("Hz").doc("frame rate");
  s.param("exposure_s", &CameraSimOptions::exposure_s).range(0, 1).unit("s").doc("exposure time (motion blur)");
  s.param("noise_sigma", &CameraSimOptions::noise_sigma).range(0, 100).doc("Gaussian pixel noise, grey levels");
  s.param("motion_blur", &CameraSimOptions::motion_blur).doc("blur along the image motion during the exposure");
  s.param("photometric", &CameraSimOptions::photometric).doc("slowly varying gain and offset, as auto-exposure does");
  s.param("gain_step", &CameraSimOptions::gain_step).range(0, 1).doc("1-sigma gain change per frame (random walk)");
  s.param("format", &CameraSimOptions::format)
      .choices({"jpg", "png"})
      .doc("frame files: jpg (fast, small, like most drone cameras) or png (lossless, ~20x slower to write)");
  s.param("jpeg_quality", &CameraSimOptions::jpeg_quality).range(1, 100).doc("JPEG quality of frames");
  s.param("video", &CameraSimOptions::video)
      .doc("also write frames.avi: every frame, MJPEG at rate_hz, as a camera records it (for video_capture; its "
           "stream time zero is start_utc)");
}

void ImuSimOptions::declare(Schema<ImuSimOptions>& s) {
  s.param("rate_hz", &ImuSimOptions::rate_hz).range(1, 10000).unit("Hz").doc("sample rate");
  s.param("gyro_noise", &ImuSimOptions::gyro_noise).min(0).unit("rad/s/sqrt(Hz)").doc("gyro white noise density");
  s.param("gyro_bias", &ImuSimOptions::gyro_bias).min(0).unit("rad/s").doc("gyro initial bias, 1-sigma per axis");
  s.param("gyro_bias_walk", &ImuSimOptions::gyro_bias_walk).min(0).unit("rad/s^2/sqrt(Hz)").doc("gyro bias random walk");
  s.param("accel_noise", &ImuSimOptions::accel_noise).min(0).unit("m/s^2/sqrt(Hz)").doc("accelerometer white noise density");
  s.param("accel_bias", &ImuSimOptions::accel_bias).min(0).unit("m/s^2").doc("accelerometer initial bias, 1-sigma per axis");
  s.param("accel_bias_walk", &ImuSimOptions::accel_bias_walk).min(0).unit("m/s^3/sqrt(Hz)").doc("accelerometer bias random walk");
}

void BaroSimOptions::declare(Schema<BaroSimOptions>& s) {
  s.param("rate_hz", &BaroSimOptions::rate_hz).range(0.1, 1000).unit("Hz").doc("sample rate");
  s.param("noise_m", &BaroSimOptions::noise_m).min(0).unit("m").doc("white noise, 1-sigma");
  s.param("drift_m_per_sqrt_s", &BaroSimOptions::drift_m_per_sqrt_s).min(0).unit("m/sqrt(s)").doc("random-walk drift");
}

void AhrsSimOptions::declare(Schema<AhrsSimOptions>& s) {
  s.param("rate_hz", &AhrsSimOptions::rate_hz).range(0.1, 1000).unit("Hz").doc("attitude estimate rate");
  s.param("tilt_sigma_deg", &AhrsSimOptions::tilt_sigma_deg).range(0, 90).unit("deg").doc("roll/pitch error, 1-sigma");
  s.param("yaw_sigma_deg", &AhrsSimOptions::yaw_sigma_deg)
      .range(0, 180)
      .unit("deg")
      .doc("heading error, 1-sigma (0.3: a calibrated compass; odometry drifts by about this angle in radians)");
  s.param("correlation_s", &AhrsSimOptions::correlation_s)
      .range(0.01, 1e5)
      .unit("s")
      .doc("time constant of the attitude errors (Gauss-Markov)");
}

void GnssSimOptions::declare(Schema<GnssSimOptions>& s) {
  s.param("rate_hz", &GnssSimOptions::rate_hz).range(0.1, 100).unit("Hz").doc("fix rate");
  s.param("h_sigma_m", &GnssSimOptions::h_sigma_m).min(0).unit("m").doc("horizontal error, 1-sigma per axis");
  s.param("v_sigma_m", &GnssSimOptions::v_sigma_m).min(0).unit("m").doc("vertical error, 1-sigma");
  s.param("correlation_s", &GnssSimOptions::correlation_s).range(0.01, 1e5).unit("s").doc("time constant of the errors (Gauss-Markov)");
  s.param("outages", &GnssSimOptions::outages).min(0).unit("s").doc("no fixes in these windows: start, end pairs");
  s.param("spoofs", &GnssSimOptions::spoofs)
      .doc("fixes offset in these windows: start_s, end_s, east_m, north_m quadruples (a spoofer or a bad fix)");
}

void GnssSimOptions::validate(std::vector<std::string>& problems) const {
  if (outages.size() % 2) problems.push_back("outages takes start, end pairs");
  if (spoofs.size() % 4) problems.push_back("spoofs takes start, end, east, north quadruples");
}

void FollowerSimOptions::declare(Schema<FollowerSimOptions>& s) {
  s.param("enabled", &FollowerSimOptions::enabled).doc("simulate a second vehicle following the first");
  s.param("distance_m", &FollowerSimOptions::distance_m)
      .range(0, 10000)
      .unit("m")
      .doc("distance behind the leader along its heading: X = X_leader - D [sin psi, cos psi]");
  s.param("up_offset_m", &FollowerSimOptions::up_offset_m).range(-1000, 1000).unit("m").doc("height above the leader");
}

void OutputSimOptions::declare(Schema<OutputSimOptions>& s) {
  s.param("path", &OutputSimOptions::path)
      .doc("dataset folder (relative to the config file); replaced if it holds a previous dataset, refused if it holds "
           "anything else");
  s.param("seed", &OutputSimOptions::seed).min(0).doc("seed of the sensor errors (the world has its own)");
}

namespace {
const std::vector<std::string> kSections = {"world", "map",  "terrain", "flight",   "camera", "imu",
                                            "baro",  "ahrs", "gnss",    "follower", "output"};

}  // namespace

SimulationOptions load_simulation(const fs::path& file, const std::vector<std::string>& overrides, Diagnostics& d) {
  SimulationOptions o;
  std::map<std::string, SourceLocation> where;
  const auto all = load_sections(file, "simulate", kSections, overrides, d, &where);
  bind_section(all, where, "world", o.world, d);
  bind_section(all, where, "map", o.map, d);
  bind_section(all, where, "terrain", o.terrain, d);
  bind_section(all, where, "flight", o.flight, d);
  bind_section(all, where, "camera", o.camera, d);
  bind_section(all, where, "imu", o.imu, d);
  bind_section(all, where, "baro", o.baro, d);
  bind_section(all, where, "ahrs", o.ahrs, d);
  bind_section(all, where, "gnss", o.gnss, d);
  bind_section(all, where, "follower", o.follower, d);
  bind_section(all, where, "output", o.output, d);
  return o;
}

std::vector<std::pair<std::string, std::vector<ParamSpec>>> simulation_schema() {
  return {{"world", Schema<WorldOptions>::get().specs()},         {"map", Schema<MapOptions>::get().specs()},
          {"terrain", Schema<TerrainOptions>::get().specs()},
          {"flight", Schema<FlightPlanOptions>::get().specs()},   {"camera", Schema<CameraSimOptions>::get().specs()},
          {"imu", Schema<ImuSimOptions>::get().specs()},          {"baro", Schema<BaroSimOptions>::get().specs()},
          {"ahrs", Schema<AhrsSimOptions>::get().specs()},
          {"gnss", Schema<GnssSimOptions>::get().specs()},        {"follower", Schema<FollowerSimOptions>::get().specs()},
          {"output", Schema<OutputSimOptions>::get().specs()}};
}

namespace {

Timestamp at_rate(std::int64_t k, double rate_hz) {
  return static_cast<Timestamp>(std::llround(double(k) * 1e9 / rate_hz));
}

struct SensorRow {
  std::optional<std::array<double, 6>> imu;
  std::optional<double> baro;
  std::optional<std::array<double, 5>> gnss;
  std::optional<Eigen::Quaterniond> ahrs;
};

std::string n(double v) { return format_number(v); }

class VehicleWriter {
 public:
  VehicleWriter(const SimulationOptions& o, const Renderer& renderer, std::shared_ptr<const CameraModel> cam,
                const GeoRaster& map, Rng rng)
      : o_(o), renderer_(renderer), cam_(std::move(cam)), map_(map), rng_(rng) {
    center_ = map_.pixel_to_crs({(map_.width() - 1) / 2.0, (map_.height() - 1) / 2.0});
    zone_ = map_.utm_zone();
    epoch_ = parse_iso8601_utc(o_.flight.start_utc).value_or(0);  // validated on load
    north_ = map_.pixel_to_latlon({(map_.width() - 1) / 2.0, (map_.height() - 1) / 2.0}).lat_deg >= 0;
  }

  // Height above the ground straight below (blank off the terrain).
  std::string agl(const Eigen::Vector3d& p) const {
    const auto z = renderer_.ground_z(p.head<2>());
    return z ? n(p.z() - *z) : "";
  }

  geo::LatLon latlon(const Eigen::Vector3d& p) const {
    return geo::from_utm({center_.x() + p.x(), center_.y() + p.y(), zone_, north_});
  }

  SimulationSummary write(const Trajectory& traj, const fs::path& dir, const std::function<void(int, int)>& progress) {
    fs::create_directories(dir / "frames");
    double duration = traj.duration();
    if (o_.flight.max_duration_s > 0) duration = std::min(duration, o_.flight.max_duration_s);
    const Timestamp end_ns = static_cast<Timestamp>(duration * 1e9);
    SimulationSummary sum;
    sum.dataset = dir;
    sum.duration_s = duration;
    std::map<Timestamp, SensorRow> rows;
    std::map<Timestamp, TrajectoryState> truth;

    // IMU: exact specific force and body rate, plus biases (random walks) and white noise.
    Rng ri = rng_.fork(11);
    const bool clean = o_.noise_free;
    Eigen::Vector3d bg, ba;
    for (int k = 0; k < 3; ++k) {
      bg[k] = clean ? 0 : ri.normal(0, o_.imu.gyro_bias);
      ba[k] = clean ? 0 : ri.normal(0, o_.imu.accel_bias);
    }
    const double dt_imu = 1.0 / o_.imu.rate_hz;
    Eigen::Vector3d prev_p = traj.state(0).p;
    for (std::int64_t k = 0;; ++k) {
      const Timestamp t = at_rate(k, o_.imu.rate_hz);
      if (t > end_ns) break;
      const TrajectoryState s = traj.state(ns_to_seconds(t));
      truth[t] = s;
      sum.distance_m += (s.p - prev_p).norm();
      prev_p = s.p;
      std::array<double, 6> v{};
      for (int a = 0; a < 3; ++a) {
        const double gn = clean ? 0 : ri.normal(0, o_.imu.gyro_noise * std::sqrt(o_.imu.rate_hz));
        const double an = clean ? 0 : ri.normal(0, o_.imu.accel_noise * std::sqrt(o_.imu.rate_hz));
        v[a] = s.omega_body[a] + bg[a] + gn;
        v[3 + a] = s.specific_force_body[a] + ba[a] + an;
        if (!clean) {
          bg[a] += ri.normal(0, o_.imu.gyro_bias_walk * std::sqrt(dt_imu));
          ba[a] += ri.normal(0, o_.imu.accel_bias_walk * std::sqrt(dt_imu));
        }
      }
      rows[t].imu = v;
      ++sum.imu_samples;
    }

    // Barometer: height above the ground plane, a random-walk drift and white noise.
    Rng rb = rng_.fork(12);
    double drift = 0;
    for (std::int64_t k = 0;; ++k) {
      const Timestamp t = at_rate(k, o_.baro.rate_hz);
      if (t > end_ns) break;
      const TrajectoryState s = traj.state(ns_to_seconds(t));
      if (!clean) drift += rb.normal(0, o_.baro.drift_m_per_sqrt_s * std::sqrt(1.0 / o_.baro.rate_hz));
      rows[t].baro = s.p.z() + drift + (clean ? 0 : rb.normal(0, o_.baro.noise_m));
    }

    // Autopilot attitude: the truth turned by Gauss-Markov tilt and yaw errors (world axes).
    Rng ra = rng_.fork(15);
    {
      const double deg = M_PI / 180;
      GaussMarkov3 ahrs({o_.ahrs.tilt_sigma_deg * deg, o_.ahrs.tilt_sigma_deg * deg, o_.ahrs.yaw_sigma_deg * deg},
                        o_.ahrs.correlation_s, 1.0 / o_.ahrs.rate_hz, clean);
      ahrs.start(ra);
      for (std::int64_t k = 0;; ++k) {
        const Timestamp t = at_rate(k, o_.ahrs.rate_hz);
        if (t > end_ns) break;
        rows[t].ahrs = (rotation_error(ahrs.next(ra)) * traj.state(ns_to_seconds(t)).q_world_body).normalized();
      }
    }

    // GNSS: first-order Gauss-Markov errors, outage windows, spoofing offsets.
    Rng rg = rng_.fork(13);
    GaussMarkov3 gnss_error({o_.gnss.h_sigma_m, o_.gnss.h_sigma_m, o_.gnss.v_sigma_m}, o_.gnss.correlation_s,
                            1.0 / o_.gnss.rate_hz, clean);
    gnss_error.start(rg);
    for (std::int64_t k = 0;; ++k) {
      const Timestamp t = at_rate(k, o_.gnss.rate_hz);
      if (t > end_ns) break;
      const double ts = ns_to_seconds(t);
      const Eigen::Vector3d& err = gnss_error.next(rg);
      bool out = false;
      for (std::size_t w = 0; w + 1 < o_.gnss.outages.size(); w += 2)
        out |= ts >= o_.gnss.outages[w] && ts < o_.gnss.outages[w + 1];
      if (out) continue;
      Eigen::Vector3d p = traj.state(ts).p + err;
      for (std::size_t w = 0; w + 3 < o_.gnss.spoofs.size(); w += 4)
        if (ts >= o_.gnss.spoofs[w] && ts < o_.gnss.spoofs[w + 1])
          p += Eigen::Vector3d(o_.gnss.spoofs[w + 2], o_.gnss.spoofs[w + 3], 0);
      const geo::LatLon ll = latlon(p);
      rows[t].gnss = std::array<double, 5>{ll.lat_deg, ll.lon_deg, p.z() + o_.map.ground_alt_m, o_.gnss.h_sigma_m,
                                           o_.gnss.v_sigma_m};
      ++sum.gnss_fixes;
    }

    // Camera frames.
    Rng rc = rng_.fork(14);
    const Eigen::Quaterniond mount = downward_camera_mount();
    CsvWriter frames;
    frames.open(dir / "frames.csv");
    frames.write({"image", "timestamp_ns"});
    std::int64_t total = 0;
    while (at_rate(total, o_.camera.rate_hz) <= end_ns) ++total;
    double gain = 1.0;
    const bool jpg = o_.camera.format == "jpg";
    const std::vector<int> encode = jpg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, o_.camera.jpeg_quality}
                                        : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1};
    cv::VideoWriter video;
    if (o_.camera.video) {
      video.open((dir / "frames.avi").string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                 o_.camera.rate_hz, cv::Size(cam_->width(), cam_->height()));
      if (!video.isOpened()) throw Error("cannot write '" + (dir / "frames.avi").string() + "'");
    }
    for (std::int64_t k = 0; k < total; ++k) {
      const Timestamp t = at_rate(k, o_.camera.rate_hz);
      const double ts = ns_to_seconds(t);
      const TrajectoryState s = traj.state(ts);
      truth[t] = s;
      const CameraPose pose{s.q_world_body * mount, s.p};
      Photometry ph;
      if (!clean) {
        ph.noise_sigma = o_.camera.noise_sigma;
        if (o_.camera.photometric) {
          gain = std::clamp(gain + rc.normal(0, o_.camera.gain_step), 0.8, 1.2);
          ph.gain = gain;
          ph.offset = rc.normal(0, 2);
        }
        if (o_.camera.motion_blur && o_.camera.exposure_s > 0) {
          // Image motion of the ground point under the image centre during the exposure.
          if (const auto g = renderer_.ground_point(pose, {cam_->cx(), cam_->cy()})) {
            const double h = o_.camera.exposure_s / 2;
            const TrajectoryState a = traj.state(ts - h), b = traj.state(ts + h);
            auto pa = cam_->project((a.q_world_body * mount).conjugate() * (*g - a.p));
            auto pb = cam_->project((b.q_world_body * mount).conjugate() * (*g - b.p));
            if (pa && pb) ph.blur_px = *pb - *pa;
          }
        }
      }
      const cv::Mat img = renderer_.render(pose, ph, rc);
      const std::string name = fmt::format("{:06d}.{}", k, jpg ? "jpg" : "png");
      if (!cv::imwrite((dir / "frames" / name).string(), img, encode))
        throw Error("cannot write frame '" + (dir / "frames" / name).string() + "'");
      frames.write({name, std::to_string(epoch_ + t)});
      if (video.isOpened()) {
        if (img.channels() == 3) {
          video.write(img);
        } else {
          cv::Mat bgr;
          cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
          video.write(bgr);
        }
      }
      ++sum.frames;
      if (progress) progress(static_cast<int>(k + 1), static_cast<int>(total));
    }
    frames.close();

    CsvWriter sensors;
    sensors.open(dir / "sensors.csv");
    sensors.write({"timestamp_ns", "gx", "gy", "gz", "ax", "ay", "az", "baro_alt_m", "lat", "lon", "alt_m", "h_std_m",
                   "v_std_m", "aqw", "aqx", "aqy", "aqz"});
    for (const auto& [t, r] : rows) {
      std::vector<std::string> c{std::to_string(epoch_ + t)};
      for (int i = 0; i < 6; ++i) c.push_back(r.imu ? n((*r.imu)[i]) : "");
      c.push_back(r.baro ? n(*r.baro) : "");
      for (int i = 0; i < 5; ++i) c.push_back(r.gnss ? n((*r.gnss)[i]) : "");
      const double aq[4] = {r.ahrs ? r.ahrs->w() : 0, r.ahrs ? r.ahrs->x() : 0, r.ahrs ? r.ahrs->y() : 0,
                            r.ahrs ? r.ahrs->z() : 0};
      for (double v : aq) c.push_back(r.ahrs ? n(v) : "");
      sensors.write(c);
    }
    sensors.close();

    CsvWriter tw;
    tw.open(dir / "truth.csv");
    tw.write({"timestamp_ns", "east_m", "north_m", "up_m", "lat", "lon", "alt_m", "qw", "qx", "qy", "qz", "ve", "vn",
              "vu", "heading_deg", "agl_m"});
    for (const auto& [t, s] : truth) {
      const geo::LatLon ll = latlon(s.p);
      const auto& qq = s.q_world_body;
      tw.write({std::to_string(epoch_ + t), n(s.p.x()), n(s.p.y()), n(s.p.z()), n(ll.lat_deg), n(ll.lon_deg),
                n(s.p.z() + o_.map.ground_alt_m), n(qq.w()), n(qq.x()), n(qq.y()), n(qq.z()), n(s.v.x()), n(s.v.y()),
                n(s.v.z()), n(geo::enu_yaw_rad_to_heading_deg(s.yaw_enu)), agl(s.p)});
    }
    tw.close();
    return sum;
  }

 private:
  const SimulationOptions& o_;
  const Renderer& renderer_;
  std::shared_ptr<const CameraModel> cam_;
  const GeoRaster& map_;
  Rng rng_;
  Eigen::Vector2d center_;
  int zone_ = 0;
  bool north_ = true;
  Timestamp epoch_ = 0;  // [flight] start_utc: the files' t = 0
};

void write_rig(const fs::path& file, const CameraModel& cam) {
  std::ofstream f(file);
  f << "# Camera of the simulated vehicle, looking down: image up = vehicle forward.\n[camera.down]\n"
    << "model = \"" << cam.model() << "\"\nwidth = " << cam.width() << "\nheight = " << cam.height()
    << "\nfx = " << format_value(cam.fx()) << "\nfy = " << format_value(cam.fy()) << "\ncx = " << format_value(cam.cx())
    << "\ncy = " << format_value(cam.cy()) << "\ndistortion = " << format_value(cam.distortion()) << "\n";
  const Eigen::Quaterniond q = downward_camera_mount();
  f << "q_body_camera = " << format_value(std::vector<double>{q.w(), q.x(), q.y(), q.z()})
    << "  # body FRD <- camera (x right, y down, z optical axis)\n";
}

void write_manifest(const fs::path& dir, const SimulationOptions& o, const GeoRaster& map, const std::string& vehicle,
                    const fs::path& world, const SimulationSummary& s) {
  const geo::LatLon c = map.pixel_to_latlon({(map.width() - 1) / 2.0, (map.height() - 1) / 2.0});
  std::ofstream f(dir / "manifest.toml");
  f << "# A skyfix dataset: read it with the `dataset` source node (path = this folder).\n"
    << "[dataset]\ngenerator = \"skyfix simulate\"\nvehicle = \"" << vehicle << "\"\nworld = \""
    << fs::relative(world, dir).string() << "\"\nrig = \"rig.toml\"\ncamera = \"down\"\nframes = \"frames.csv\"\n"
    << "sensors = \"sensors.csv\"\ntruth = \"truth.csv\"\nseed = " << o.output.seed << "\nworld_seed = " << o.world.seed
    << "\ncamera_rate_hz = " << format_value(o.camera.rate_hz) << "\nimu_rate_hz = " << format_value(o.imu.rate_hz)
    << "\nbaro_rate_hz = " << format_value(o.baro.rate_hz) << "\ngnss_rate_hz = " << format_value(o.gnss.rate_hz)
    << "\nframes_count = " << s.frames << "\nstart_utc = \"" << o.flight.start_utc
    << "\"  # t = 0; timestamps are ns since the Unix epoch\nduration_s = " << format_value(s.duration_s)
    << "\ndistance_m = " << format_value(s.distance_m) << "\n\n[dataset.origin]\n# The world frame: the map's UTM grid "
    << "about its centre (east, north, up above the ground plane).\nlat = " << format_value(c.lat_deg)
    << "\nlon = " << format_value(c.lon_deg) << "\nutm_zone = " << map.utm_zone()
    << "\nground_alt_m = " << format_value(o.map.ground_alt_m) << "  # ellipsoidal height of the ground plane (up = 0)\n"
    << "dem = \"" << fs::relative(world.parent_path() / "dem.tif", dir).string()
    << "\"  # the ground's heights (WGS84 ellipsoidal): [terrain] kind = \"" << o.terrain.kind << "\"\n"
    << "\n[dataset.gnss]\n# What the simulator did to GNSS, seconds after start_utc (for reports such as "
    << "`skyfix report`).\noutages_s = " << format_value(o.gnss.outages) << "\nspoofs = " << format_value(o.gnss.spoofs)
    << "\n";
}

}  // namespace

SimulationSummary simulate(const SimulationOptions& o, const std::function<void(int, int)>& progress) {
  // The world: a generated one, or the user's map warped to UTM when it is not already.
  auto map = std::make_shared<GeoRaster>();
  if (!o.map.path.empty()) {
    GeoRaster user = GeoRaster::load(o.map.path);
    const auto& gt = user.geotransform();
    *map = (user.is_geographic() || gt[2] != 0 || gt[4] != 0) ? user.warp_to_utm() : user;
  } else {
    *map = generate_world(o.world);
  }
  const auto terrain = make_terrain(o.terrain, *map, o.map.ground_alt_m);  // before anything is written
  const fs::path root = o.output.path;
  // Replace only what is ours: an empty folder or a previous dataset; never other data.
  std::error_code ec;
  if (fs::exists(root)) {
    if (!fs::is_directory(root) || (!fs::is_empty(root) && !fs::exists(root / "manifest.toml")))
      throw Error("output path '" + root.string() +
                  "' exists and is not a skyfix dataset; choose another [output] path (nothing was written)");
    fs::remove_all(root, ec);
  }
  fs::create_directories(root);
  const fs::path world = root / "world.tif";
  map->save_geotiff(world);
  terrain->save(root / "dem.tif");

  const auto cam = make_camera(o.camera.model, o.camera.width, o.camera.height, o.camera.fx, o.camera.fy, o.camera.cx,
                               o.camera.cy, o.camera.distortion);
  const Renderer renderer(map, cam, terrain, o.map.ground_alt_m);
  const auto leader = make_flight(o.flight);
  Rng rng(static_cast<std::uint64_t>(o.output.seed));
  VehicleWriter lw(o, renderer, cam, *map, rng.fork(1));
  SimulationSummary s = lw.write(*leader, root, progress);
  write_rig(root / "rig.toml", *cam);
  write_manifest(root, o, *map, "leader", world, s);
  if (o.follower.enabled) {
    const FollowerTrajectory follower(leader, o.follower.distance_m, o.follower.up_offset_m);
    VehicleWriter fw(o, renderer, cam, *map, rng.fork(2));
    const SimulationSummary fs_ = fw.write(follower, root / "follower", progress);
    write_rig(root / "follower" / "rig.toml", *cam);
    write_manifest(root / "follower", o, *map, "follower", world, fs_);
  }
  return s;
}

}  // namespace skyfix::sim
