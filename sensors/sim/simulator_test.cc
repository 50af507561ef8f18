#include "skyfix/sensors/sim/simulator.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>

#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/dataset.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix::sim {
namespace {

SimulationOptions small(const testing::TempDir& dir) {
  SimulationOptions o;
  o.world.size_px = 1024;
  o.world.gsd_m = 1.0;
  o.world.center_lon_deg = 9.0;
  o.flight.plan = "zpath";
  o.flight.length_m = 300;
  o.flight.width_m = 200;
  o.flight.start_east_m = -150;
  o.flight.start_north_m = -100;
  o.flight.altitude_m = 80;
  o.flight.max_duration_s = 60;
  o.camera.rate_hz = 1;
  o.output.path = dir.path() / "ds";
  return o;
}

struct Row {
  double t;
  Eigen::Vector3d v;
};
std::vector<std::vector<double>> read_numbers(const std::filesystem::path& f, const std::vector<std::string>& cols) {
  const CsvTable t = CsvTable::read(f);
  std::vector<int> idx;
  for (const auto& c : cols) idx.push_back(t.require_column(c));
  std::vector<std::vector<double>> out;
  // Timestamps as ns since the flight's start (the default start_utc), exact in a double.
  const Timestamp start = *parse_iso8601_utc(FlightPlanOptions{}.start_utc);
  for (std::size_t r = 0; r < t.rows(); ++r) {
    std::vector<double> row;
    bool ok = true;
    for (int i : idx) {
      if (t.header()[i] == "timestamp_ns") {
        auto v = t.integer(r, i);
        ok &= v.has_value();
        row.push_back(v ? static_cast<double>(*v - start) : 0);
        continue;
      }
      auto v = t.number(r, i);
      ok &= v.has_value();
      row.push_back(v.value_or(0));
    }
    if (ok) out.push_back(row);
  }
  return out;
}

}  // namespace

TEST(Simulator, WorldIsDeterministicPerSeed) {
  WorldOptions o;
  o.size_px = 512;
  const GeoRaster a = generate_world(o), b = generate_world(o);
  EXPECT_EQ(cv::norm(a.image(), b.image(), cv::NORM_INF), 0.0);
  o.seed = 2;
  EXPECT_GT(cv::norm(a.image(), generate_world(o).image(), cv::NORM_L1), 1e6);
  EXPECT_EQ(a.utm_zone(), 32);
  EXPECT_NEAR(a.gsd_m(), 0.5, 1e-6);
}

// A bright dot at a known world point is rendered, found by its intensity centroid, and
// compared with the camera model's projection of that point.
// A 2000 x 2000 black map with one Gaussian dot (sigma 2.5 px) at `dot`.
cv::Mat dot_map(const cv::Point2d& dot) {
  cv::Mat img(2000, 2000, CV_8UC1, cv::Scalar(0));
  for (int y = -12; y <= 12; ++y)
    for (int x = -12; x <= 12; ++x)
      img.at<std::uint8_t>(int(dot.y) + y, int(dot.x) + x) =
          static_cast<std::uint8_t>(250 * std::exp(-(x * x + y * y) / (2 * 2.5 * 2.5)));
  return img;
}

// The intensity centroid of the brightest spot of a rendered frame (nullopt: no dot seen).
std::optional<Eigen::Vector2d> bright_spot(const cv::Mat& out) {
  double max_v;
  cv::Point max_p;
  cv::minMaxLoc(out, nullptr, &max_v, nullptr, &max_p);
  if (!(max_v > 100)) return std::nullopt;
  double sw = 0, sx = 0, sy = 0;
  for (int y = std::max(0, max_p.y - 20); y < std::min(out.rows, max_p.y + 21); ++y)
    for (int x = std::max(0, max_p.x - 20); x < std::min(out.cols, max_p.x + 21); ++x) {
      const double w = out.at<std::uint8_t>(y, x);
      sw += w, sx += w * x, sy += w * y;
    }
  return Eigen::Vector2d(sx / sw, sy / sw);
}

TEST(Simulator, KnownWorldPointLandsAtItsPredictedPixel) {
  const cv::Point2d dot(1234.0, 876.0);
  const cv::Mat img = dot_map(dot);
  auto map = std::make_shared<GeoRaster>(img, cv::Mat(), GeoRaster::GeoTransform{500000, 0.25, 0, 5200000, 0, -0.25},
                                         crs_wkt_from_epsg(32632));
  const std::vector<std::shared_ptr<const CameraModel>> cams = {
      PinholeCamera::make(640, 480, 500, 510, 322, 236),
      PinholeCamera::make(640, 480, 500, 510, 322, 236, {-0.2, 0.05, 0.001, -0.001, 0}),
      FisheyeCamera::make(640, 480, 260, 260, 320, 240, {0.05, -0.01, 0.002, -0.0005})};
  for (const auto& cam : cams) {
    SCOPED_TRACE(cam->model() + (cam->distortion()[0] ? " distorted" : ""));
    Renderer r(map, cam);
    const Eigen::Vector3d world = r.map_pixel_to_world({dot.x, dot.y});
    CameraPose pose;
    // Above and beside the point, yawed, rolled and pitched: the dot is off-centre.
    pose.position = world + Eigen::Vector3d(-9, 6, 60);
    pose.q_world_camera = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.12, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(M_PI - 0.17, Eigen::Vector3d::UnitX());
    const auto predicted = r.project(pose, world);
    ASSERT_TRUE(predicted.has_value());
    const cv::Mat out = r.render(pose);
    const auto found_dot = bright_spot(out);
    ASSERT_TRUE(found_dot.has_value());
    const Eigen::Vector2d found = *found_dot;
    EXPECT_LT((found - *predicted).norm(), 0.5) << "found " << found.transpose() << " predicted " << predicted->transpose();
  }
}

// Over relief the camera sees the 3D ground: a dot painted on a true orthophoto of a hillside
// lands where the camera projects the dot's 3D point (not where a flat ground would put it).
TEST(Simulator, TerrainIsRenderedWithItsParallax) {
  const cv::Point2d dot(1234.0, 876.0);
  const cv::Mat img = dot_map(dot);
  const GeoRaster::GeoTransform gt{500000, 0.25, 0, 5200000, 0, -0.25};
  const std::string crs = crs_wkt_from_epsg(32632);
  auto map = std::make_shared<GeoRaster>(img, cv::Mat(), gt, crs);
  // A hillside: 400 m at the map's west edge rising 0.4 m per metre east, with a bump, on 2 m posts.
  cv::Mat h(260, 260, CV_64F);
  for (int y = 0; y < h.rows; ++y)
    for (int x = 0; x < h.cols; ++x)
      h.at<double>(y, x) = 400 + 0.4 * (x * 2 - 10) + 15 * std::sin(y * 0.05) * std::cos(x * 0.04);
  const auto dem = std::make_shared<const Dem>(h, GeoRaster::GeoTransform{499990, 2, 0, 5200010, 0, -2}, crs);
  const auto cam = PinholeCamera::make(640, 480, 500, 510, 322, 236);
  Renderer flat(map, cam), hills(map, cam, dem, 400);
  ASSERT_TRUE(flat.flat());
  ASSERT_FALSE(hills.flat());
  Eigen::Vector3d world = hills.map_pixel_to_world({dot.x, dot.y});
  world.z() = *hills.ground_z(world.head<2>());
  ASSERT_GT(world.z(), 100);  // the dot is 100+ m above the plane
  CameraPose pose;
  pose.position = world + Eigen::Vector3d(-30, 20, 90);
  pose.q_world_camera = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.12, Eigen::Vector3d::UnitY()) *
                        Eigen::AngleAxisd(M_PI - 0.17, Eigen::Vector3d::UnitX());
  const auto predicted = hills.project(pose, world);
  ASSERT_TRUE(predicted.has_value());
  // The ray back through that pixel meets the ground at the dot.
  const auto back = hills.ground_point(pose, *predicted);
  ASSERT_TRUE(back.has_value());
  EXPECT_LT((*back - world).norm(), 0.05);
  const cv::Mat out = hills.render(pose);
  const auto found_dot = bright_spot(out);
  ASSERT_TRUE(found_dot.has_value());
  const Eigen::Vector2d found = *found_dot;
  EXPECT_LT((found - *predicted).norm(), 0.5) << "found " << found.transpose() << " predicted " << predicted->transpose();
  // Where flat ground would have put it: far away (the parallax is real).
  const auto on_plane = flat.project(pose, Eigen::Vector3d(world.x(), world.y(), 0));
  EXPECT_TRUE(!on_plane || (*on_plane - found).norm() > 50);
}

// Hills span the stated amplitude about the plane; a flat terrain renders exactly as no terrain.
TEST(Simulator, HillsSpanTheirAmplitudeAndFlatTerrainChangesNothing) {
  cv::Mat img(512, 512, CV_8UC1);
  cv::randu(img, 0, 255);
  auto map = std::make_shared<GeoRaster>(img, cv::Mat(), GeoRaster::GeoTransform{500000, 2, 0, 5200000, 0, -2},
                                         crs_wkt_from_epsg(32632));
  TerrainOptions t;
  t.kind = "hills";
  t.amplitude_m = 120;
  t.wavelength_m = 400;
  const auto hills = make_terrain(t, *map, 300);
  EXPECT_NEAR(hills->min_height(), 180, 1e-6);
  EXPECT_NEAR(hills->max_height(), 420, 1e-6);
  t.kind = "flat";
  const auto flat = make_terrain(t, *map, 300);
  EXPECT_EQ(flat->min_height(), 300);
  EXPECT_EQ(flat->max_height(), 300);
  const auto cam = PinholeCamera::make(320, 240, 300, 300, 160, 120);
  CameraPose pose;
  pose.position = Eigen::Vector3d(10, -20, 150);
  pose.q_world_camera = Eigen::AngleAxisd(M_PI - 0.1, Eigen::Vector3d::UnitX());
  const cv::Mat a = Renderer(map, cam).render(pose), b = Renderer(map, cam, flat, 300).render(pose);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  t.kind = "dem";  // no file
  EXPECT_THROW(make_terrain(t, *map, 300), Error);
}

// Strapdown integration (RK4; midpoint samples by 4-point cubic interpolation) of the IMU the
// simulator wrote, from the true initial state, against the truth it wrote.
TEST(Simulator, NoiseFreeImuIntegratesToTheTrajectoryWithinACentimetreOver60s) {
  testing::TempDir dir("sim_imu");
  SimulationOptions o = small(dir);
  o.noise_free = true;
  simulate(o);
  const auto imu = read_numbers(dir / "ds" / "sensors.csv", {"timestamp_ns", "gx", "gy", "gz", "ax", "ay", "az"});
  const auto truth = read_numbers(dir / "ds" / "truth.csv", {"timestamp_ns", "east_m", "north_m", "up_m", "qw", "qx", "qy",
                                                             "qz", "ve", "vn", "vu"});
  ASSERT_EQ(imu.size(), 12001u) << "60 s at 200 Hz";
  std::map<double, const std::vector<double>*> truth_at;
  for (const auto& t : truth) truth_at[t[0]] = &t;
  const auto& t0 = *truth_at.at(0);
  Eigen::Quaterniond q(t0[4], t0[5], t0[6], t0[7]);
  Eigen::Vector3d p(t0[1], t0[2], t0[3]), v(t0[8], t0[9], t0[10]);
  const Eigen::Vector3d g(0, 0, -kGravity);
  auto sample = [&](std::size_t k, double frac) {  // gyro and accel at sample k + frac
    Eigen::Matrix<double, 6, 1> s;
    if (frac == 0) {
      for (int i = 0; i < 6; ++i) s[i] = imu[k][1 + i];
      return s;
    }
    const std::size_t a = k == 0 ? 0 : k - 1, d = std::min(k + 2, imu.size() - 1);
    for (int i = 0; i < 6; ++i)
      s[i] = (-imu[a][1 + i] + 9 * imu[k][1 + i] + 9 * imu[k + 1][1 + i] - imu[d][1 + i]) / 16;
    return s;
  };
  struct D {
    Eigen::Vector4d dq;
    Eigen::Vector3d dv, dp;
  };
  auto deriv = [&](const Eigen::Vector4d& qc, const Eigen::Vector3d& vc, const Eigen::Matrix<double, 6, 1>& s) {
    const Eigen::Quaterniond qq(qc[0], qc[1], qc[2], qc[3]);
    const Eigen::Quaterniond w(0, s[0], s[1], s[2]);
    const Eigen::Quaterniond qd = qq * w;
    D r;
    r.dq = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
    r.dv = qq.normalized() * Eigen::Vector3d(s[3], s[4], s[5]) + g;
    r.dp = vc;
    return r;
  };
  double worst = 0;
  for (std::size_t k = 0; k + 1 < imu.size(); ++k) {
    const double dt = (imu[k + 1][0] - imu[k][0]) * 1e-9;
    const Eigen::Vector4d q0(q.w(), q.x(), q.y(), q.z());
    const auto s0 = sample(k, 0), sm = sample(k, 0.5), s1 = sample(k + 1, 0);
    const D k1 = deriv(q0, v, s0);
    const D k2 = deriv(q0 + 0.5 * dt * k1.dq, v + 0.5 * dt * k1.dv, sm);
    const D k3 = deriv(q0 + 0.5 * dt * k2.dq, v + 0.5 * dt * k2.dv, sm);
    const D k4 = deriv(q0 + dt * k3.dq, v + dt * k3.dv, s1);
    const Eigen::Vector4d qn = q0 + dt / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
    p += dt / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    v += dt / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    q = Eigen::Quaterniond(qn[0], qn[1], qn[2], qn[3]).normalized();
    const auto& tr = *truth_at.at(imu[k + 1][0]);
    worst = std::max(worst, (p - Eigen::Vector3d(tr[1], tr[2], tr[3])).norm());
  }
  double travelled = 0;
  for (std::size_t k = 1; k < imu.size(); ++k) {
    const auto& a = *truth_at.at(imu[k - 1][0]);
    const auto& b = *truth_at.at(imu[k][0]);
    travelled += Eigen::Vector3d(b[1] - a[1], b[2] - a[2], b[3] - a[3]).norm();
  }
  EXPECT_GT(travelled, 400) << "the vehicle really flew (with turns)";
  EXPECT_LT(worst, 0.01) << "max position error over 60 s";
  RecordProperty("max_position_error_m", std::to_string(worst));
  RecordProperty("distance_m", std::to_string(travelled));
  std::printf("noise-free IMU integration: max position error %.6f m over %.0f m and 60 s\n", worst, travelled);
}

// The dataset's clock is UTC: t = 0 is [flight] start_utc, in every file, and the manifest
// says so; a time that is not ISO 8601 UTC is refused with the setting's name.
TEST(Simulator, TimestampsAreUtcFromTheFlightsStart) {
  testing::TempDir dir("sim_utc");
  SimulationOptions o = small(dir);
  o.flight.max_duration_s = 2;
  o.flight.start_utc = "2025-03-04T05:06:07.5Z";
  simulate(o);
  const Timestamp start = utc_ns(2025, 3, 4, 5, 6, 7) + 500000000;
  for (const char* file : {"frames.csv", "sensors.csv", "truth.csv"}) {
    const CsvTable t = CsvTable::read(dir / "ds" / file);
    EXPECT_EQ(*t.integer(0, t.require_column("timestamp_ns")), start) << file;
  }
  std::ifstream manifest(dir / "ds" / "manifest.toml");
  const std::string text((std::istreambuf_iterator<char>(manifest)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("start_utc = \"2025-03-04T05:06:07.5Z\""), std::string::npos) << text;
  std::vector<std::string> problems;
  o.flight.start_utc = "2025-03-04 05:06:07";  // no zone: a local time
  o.flight.validate(problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("start_utc"), std::string::npos);
}

TEST(Simulator, GnssOutagesAndSpoofingWindows) {
  testing::TempDir dir("sim_gnss");
  SimulationOptions o = small(dir);
  o.gnss.h_sigma_m = 0;
  o.gnss.v_sigma_m = 0;
  o.gnss.outages = {10, 20};
  o.gnss.spoofs = {30, 40, 200, -50};
  simulate(o);
  const auto fixes = read_numbers(dir / "ds" / "sensors.csv", {"timestamp_ns", "lat", "lon"});
  const auto truth = read_numbers(dir / "ds" / "truth.csv", {"timestamp_ns", "lat", "lon", "east_m", "north_m"});
  const auto m = read_dataset_manifest(dir / "ds");
  const geo::UtmCoord c = geo::to_utm({m.origin_lat, m.origin_lon}, m.utm_zone);
  std::map<double, const std::vector<double>*> truth_at;
  for (const auto& t : truth) truth_at[t[0]] = &t;
  int spoofed = 0, normal = 0;
  for (const auto& f : fixes) {
    const double ts = f[0] * 1e-9;
    EXPECT_FALSE(ts >= 10 && ts < 20) << "a fix during the outage at " << ts;
    const geo::UtmCoord u = geo::to_utm({f[1], f[2]}, m.utm_zone);
    const auto& tr = *truth_at.at(f[0]);
    const Eigen::Vector2d off(u.easting_m - c.easting_m - tr[3], u.northing_m - c.northing_m - tr[4]);
    if (ts >= 30 && ts < 40) {
      EXPECT_LT((off - Eigen::Vector2d(200, -50)).norm(), 1e-3);
      ++spoofed;
    } else {
      EXPECT_LT(off.norm(), 1e-3);
      ++normal;
    }
  }
  EXPECT_EQ(spoofed, 50);
  EXPECT_EQ(normal, 301 - 50 - 50);
}

TEST(Simulator, FollowerHoldsItsDistanceBehindTheLeader) {
  testing::TempDir dir("sim_follow");
  SimulationOptions o = small(dir);
  o.follower.enabled = true;
  o.follower.distance_m = 25;
  o.flight.max_duration_s = 30;
  simulate(o);
  const auto lead = read_numbers(dir / "ds" / "truth.csv", {"timestamp_ns", "east_m", "north_m", "up_m", "heading_deg"});
  const auto foll =
      read_numbers(dir / "ds" / "follower" / "truth.csv", {"timestamp_ns", "east_m", "north_m", "up_m", "heading_deg"});
  ASSERT_EQ(lead.size(), foll.size());
  for (std::size_t i = 0; i < lead.size(); i += 97) {
    const double psi = lead[i][4] * M_PI / 180;
    EXPECT_NEAR(foll[i][1], lead[i][1] - 25 * std::sin(psi), 1e-6);
    EXPECT_NEAR(foll[i][2], lead[i][2] - 25 * std::cos(psi), 1e-6);
    EXPECT_NEAR(foll[i][3], lead[i][3], 1e-9);
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "ds" / "follower" / "manifest.toml"));
}

// The dataset carries its relief: dem.tif (ellipsoidal, stated), and truth's agl_m is the
// height above that ground.
TEST(Simulator, WritesItsDemAndTheTruthsHeightAboveGround) {
  testing::TempDir dir("sim_dem");
  SimulationOptions o = small(dir);
  o.terrain.kind = "hills";
  o.terrain.amplitude_m = 40;
  o.terrain.wavelength_m = 300;
  o.flight.max_duration_s = 10;
  o.noise_free = true;
  simulate(o);
  const Dem dem = Dem::load(DemSpec{dir.path() / "ds" / "dem.tif"});  // auto: the file states its datum
  EXPECT_NEAR(dem.min_height(), o.map.ground_alt_m - 40, 1e-3);
  EXPECT_NEAR(dem.max_height(), o.map.ground_alt_m + 40, 1e-3);
  const CsvTable truth = CsvTable::read(dir.path() / "ds" / "truth.csv");
  const int lat = truth.require_column("lat"), lon = truth.require_column("lon"), alt = truth.require_column("alt_m"),
            agl = truth.require_column("agl_m");
  ASSERT_GT(truth.rows(), 10u);
  double spread_lo = 1e9, spread_hi = -1e9;
  for (std::size_t r = 0; r < truth.rows(); r += 50) {
    const auto g = dem.height({*truth.number(r, lat), *truth.number(r, lon)});
    ASSERT_TRUE(g.has_value());
    EXPECT_NEAR(*truth.number(r, agl), *truth.number(r, alt) - *g, 0.01);
    spread_lo = std::min(spread_lo, *truth.number(r, agl)), spread_hi = std::max(spread_hi, *truth.number(r, agl));
  }
  EXPECT_GT(spread_hi - spread_lo, 5);  // level flight over hills: the height above ground changes
}

TEST(Simulator, FlightPlansDoWhatTheySay) {
  FlightPlanOptions hover;
  hover.plan = "hover";
  hover.hover_s = 30;
  const auto h = make_flight(hover);
  EXPECT_GE(h->duration(), 30);
  EXPECT_LT((h->state(15).p - Eigen::Vector3d(0, 0, 100)).norm(), 1e-9);
  EXPECT_LT(h->state(15).v.norm(), 1e-12);
  // Hovering, the accelerometer reads 1 g up the body (-z in FRD) and the gyro nothing.
  EXPECT_NEAR(h->state(15).specific_force_body.z(), -kGravity, 1e-9);
  EXPECT_LT(h->state(15).omega_body.norm(), 1e-9);

  FlightPlanOptions lm;
  lm.length_m = 500;
  lm.width_m = 200;
  lm.spacing_m = 100;
  lm.heading_deg = 90;  // lines run east
  const auto l = make_flight(lm);
  double east_max = -1e9, north_min = 1e9;
  for (double t = 0; t < l->duration(); t += 1) {
    const auto s = l->state(t);
    east_max = std::max(east_max, s.p.x());
    north_min = std::min(north_min, s.p.y());
    EXPECT_NEAR(s.p.z(), 100, 1e-6);
    EXPECT_LE(std::hypot(s.v.x(), s.v.y()), 10 + 1e-6);
  }
  EXPECT_GT(east_max, 480);       // three lines of 500 m eastward...
  EXPECT_LT(north_min, -190);     // ...stepping 100 m to the right (south) each time
  // Cruising straight: heading along the line.
  EXPECT_NEAR(geo::enu_yaw_rad_to_heading_deg(l->state(30).yaw_enu), 90, 1e-6);

  FlightPlanOptions bad;
  bad.plan = "waypoints";
  bad.waypoints = {1, 2};
  std::vector<std::string> problems;
  bad.validate(problems);
  EXPECT_EQ(problems.size(), 1u);
}

TEST(Simulator, RefusesToReplaceAFolderThatIsNotADataset) {
  testing::TempDir dir("sim_guard");
  SimulationOptions o = small(dir);
  o.output.path = dir.path() / "precious";
  std::filesystem::create_directories(o.output.path);
  dir.write("precious/thesis.txt", "years of work");
  EXPECT_THROW(simulate(o), Error);
  EXPECT_TRUE(std::filesystem::exists(dir / "precious" / "thesis.txt")) << "nothing was deleted";
  o.output.path = dir.path() / "ds";
  o.flight.max_duration_s = 2;
  simulate(o);
  simulate(o);  // a previous dataset is replaced
  EXPECT_TRUE(std::filesystem::exists(dir / "ds" / "manifest.toml"));
}

TEST(Simulator, ConfigErrorsAreLocated) {
  testing::TempDir dir("sim_cfg");
  dir.write("s.toml", "[flight]\nplan = \"lawnmowr\"\nspeed_mps = -1\n[camra]\nwidth = 3\n");
  Diagnostics d;
  load_simulation(dir / "s.toml", {}, d);
  EXPECT_EQ(d.error_count(), 3) << d.str();
  EXPECT_NE(d.str().find("s.toml:2:8: error: parameter 'plan' of [flight]: value \"lawnmowr\" is not one of"),
            std::string::npos)
      << d.str();
  EXPECT_NE(d.str().find("did you mean 'camera'?"), std::string::npos) << d.str();
}

}  // namespace skyfix::sim
