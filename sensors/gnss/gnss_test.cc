// GNSS tracks (reading, interpolation at exposures) and the lever arm.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/sensors/gnss/gnss_track.h"
#include "skyfix/sensors/gnss/lever_arm.h"
#include "skyfix/sensors/io/nmea.h"
#include "skyfix/sensors/sim/trajectory.h"

namespace skyfix {
namespace {
namespace fs = std::filesystem;

fs::path temp_file(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "skyfix_gnss_test";
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

// A 5 m/s survey flight with turns, its antenna sampled at 20 Hz (position, velocity,
// attitude), as the track of a real receiver and autopilot would give it.
struct SimulatedFlight {
  std::shared_ptr<const sim::Trajectory> traj;
  geo::LocalEnu origin{{47.0, 8.0, 500.0}};
  GnssTrack track;
  Eigen::Vector3d lever{0.09, 0.04, 0.22};  // the paper's offsets: 9, 4 and 22 cm
  Timestamp t0 = utc_ns(2026, 6, 1, 10);

  SimulatedFlight() {
    sim::FlightPlanOptions plan;
    plan.plan = "lawnmower";
    plan.speed_mps = 5;
    plan.altitude_m = 60;
    plan.length_m = 150;
    plan.width_m = 60;
    plan.spacing_m = 30;
    plan.smoothing_s = 1.0;
    traj = sim::make_flight(plan);
    for (double t = 0; t <= traj->duration(); t += 0.05) {
      const sim::TrajectoryState s = traj->state(t);
      TrackSample x;
      x.t_ns = t0 + seconds_to_ns(t);
      const Eigen::Vector3d antenna = s.p - s.q_world_body * lever;  // the camera follows the trajectory
      x.pos = origin.reverse(antenna);
      x.vel_enu = s.v - s.q_world_body * (s.omega_body.cross(lever));
      x.q_world_body = s.q_world_body;
      track.samples.push_back(x);
    }
  }
  // Truth in the interpolator's frame.
  Eigen::Vector3d camera_truth(double t, const TrackInterpolator& at) const {
    return at.frame().forward(origin.reverse(traj->state(t).p));
  }
};

TEST(Track, CameraPositionsOnASimulatedFlightAreWithin1cmOfTheTruthBeforeNoise) {
  SimulatedFlight f;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> when(1.0, f.traj->duration() - 1.0);
  for (const Interpolation method : {Interpolation::kLinear, Interpolation::kHermite}) {
    const TrackInterpolator at(f.track, method);
    double worst = 0, worst_no_lever = 0;
    for (int k = 0; k < 2000; ++k) {
      const double t = when(rng);
      const auto s = at.state(f.t0 + seconds_to_ns(t));
      ASSERT_TRUE(s.has_value());
      ASSERT_TRUE(s->q_world_body.has_value());
      const Eigen::Vector3d truth = f.camera_truth(t, at);
      worst = std::max(worst, (camera_position(s->p_enu, *s->q_world_body, f.lever) - truth).norm());
      worst_no_lever = std::max(worst_no_lever, (s->p_enu - truth).norm());
    }
    std::printf("%s: worst camera position error %.4f m over 2000 exposures (without the lever arm %.3f m)\n",
                method == Interpolation::kLinear ? "linear" : "hermite", worst, worst_no_lever);
    EXPECT_LT(worst, 0.01) << (method == Interpolation::kLinear ? "linear" : "hermite");
    // Without the lever arm the camera is off by about its length (24 cm).
    EXPECT_GT(worst_no_lever, 0.2);
    if (method == Interpolation::kHermite) {
      EXPECT_LT(worst, 0.002);
    }
  }
}

TEST(Track, HermiteBeatsLinearOnTurnsAtSparseFixes) {
  SimulatedFlight f;
  GnssTrack sparse = f.track;  // 2 Hz: the chord cuts the turns
  sparse.samples.clear();
  for (std::size_t i = 0; i < f.track.samples.size(); i += 10) sparse.samples.push_back(f.track.samples[i]);
  const TrackInterpolator lin(sparse, Interpolation::kLinear), her(sparse, Interpolation::kHermite);
  double e_lin = 0, e_her = 0;
  for (double t = 1; t < f.traj->duration() - 1; t += 0.137) {
    const Timestamp ts = f.t0 + seconds_to_ns(t);
    const Eigen::Vector3d truth = f.camera_truth(t, lin);
    e_lin =
        std::max(e_lin, (camera_position(lin.state(ts)->p_enu, *lin.state(ts)->q_world_body, f.lever) - truth).norm());
    e_her =
        std::max(e_her, (camera_position(her.state(ts)->p_enu, *her.state(ts)->q_world_body, f.lever) - truth).norm());
  }
  std::printf("2 Hz fixes: worst error linear %.4f m, hermite %.4f m\n", e_lin, e_her);
  EXPECT_LT(e_her, e_lin / 3) << "linear " << e_lin << " m, hermite " << e_her << " m";
}

TEST(Track, OutsideTheTrackOrInAGapThereIsNoStateAndTheReasonIsGiven) {
  GnssTrack t;
  t.source = "t";
  for (double s : {0.0, 1.0, 2.0, 10.0, 11.0}) t.samples.push_back({seconds_to_ns(1e9 + s), {47, 8, 500}, {}, {}});
  const TrackInterpolator at(t, Interpolation::kLinear, 2.0);
  EXPECT_TRUE(at.state(seconds_to_ns(1e9 + 1.5)).has_value());
  EXPECT_FALSE(at.state(seconds_to_ns(1e9 - 1)).has_value());
  EXPECT_NE(at.why_not(seconds_to_ns(1e9 - 1)).find("before the track starts"), std::string::npos);
  EXPECT_NE(at.why_not(seconds_to_ns(1e9 + 12)).find("after the track ends"), std::string::npos);
  EXPECT_FALSE(at.state(seconds_to_ns(1e9 + 5)).has_value());
  EXPECT_NE(at.why_not(seconds_to_ns(1e9 + 5)).find("8 s gap"), std::string::npos)
      << at.why_not(seconds_to_ns(1e9 + 5));
}

TEST(Track, CsvTimesInEveryFormReadTheSame) {
  const Timestamp t = utc_ns(2013, 6, 4, 17, 38, 9);
  for (const std::string& cell : {std::string("2013:06:04 17:38:09"), std::string("2013-06-04T17:38:09Z"),
                                  std::to_string(t), std::string("1370367489")})
    EXPECT_EQ(parse_time_cell(cell), t) << cell;
  EXPECT_FALSE(parse_time_cell("yesterday").has_value());
  // Column names are found case-insensitively; attitude and velocity are taken when present.
  const fs::path f = temp_file("senseFly.csv",
                               "FileName,UTCTime,Latitude,Longitude,AltitudeWGS84,Heading,PitchAngle,RollAngle\n"
                               "a.jpg,2013:06:04 17:38:09,41.0347606,-83.3054654,283.8,30.4,-1.4,-2.6\n"
                               "b.jpg,2013:06:04 17:38:16,41.0348986,-83.305212,290.4,28.9,-1.0,-10.8\n");
  const GnssTrack track = read_gnss_track(f);
  ASSERT_EQ(track.samples.size(), 2u);
  EXPECT_EQ(track.samples[0].t_ns, t);
  EXPECT_NEAR(track.samples[1].pos.alt_m, 290.4, 1e-9);
  ASSERT_TRUE(track.samples[0].q_world_body.has_value());
  EXPECT_NEAR(geo::ypr_deg_from_attitude(*track.samples[0].q_world_body)[0], 30.4, 1e-9);
}

TEST(Track, BadCsvTracksAreErrorsNamingTheFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      read_gnss_track(temp_file("bad.csv", text));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("time,x,y\n1,2,3\n").find("no latitude column"), std::string::npos);
  EXPECT_NE(
      message("time,lat,lon\n1370367489,41,-83\nnoon,41,-83\n").find("bad.csv:3: column 'time': 'noon' is not a time"),
      std::string::npos)
      << message("time,lat,lon\n1370367489,41,-83\nnoon,41,-83\n");
  EXPECT_NE(message("time,lat,lon\n1370367489,41,-83\n1370367400,41,-83\n").find("bad.csv:3: time goes backwards"),
            std::string::npos);
  EXPECT_NE(message("time,lat,lon\n1370367489,41,-83\n").find("at least two samples"), std::string::npos);
}

TEST(Track, NmeaLogsGiveEllipsoidalHeightsOnTheRmcDate) {
  std::string log;
  log += nmea_sentence("GPRMC,173809.00,A,4102.08564,N,08318.32792,W,10.0,90.0,040613,,,A");
  log += nmea_sentence("GPGGA,173809.00,4102.08564,N,08318.32792,W,1,10,0.9,318.2,M,-34.4,M,,");
  log += "$GPGGA,173809.50,4102.08570,N,08318.32700,W,1,10,0.9,318.2,M,-34.4,M,,*00\r\n";  // bad checksum
  log += nmea_sentence("GPGGA,173810.00,4102.08564,N,08318.32500,W,1,10,0.9,318.4,M,-34.4,M,,");
  const GnssTrack t = read_gnss_track(temp_file("flight.nmea", log));
  // A receiver log named .txt is read as NMEA by its content; a CSV named .txt stays a CSV.
  EXPECT_EQ(read_gnss_track(temp_file("receiver.txt", log)).samples.size(), 2u);
  EXPECT_EQ(
      read_gnss_track(temp_file("track.txt", "time,lat,lon\n1370367489,41,-83\n1370367490,41,-83\n")).samples.size(),
      2u);
  ASSERT_EQ(t.samples.size(), 2u);
  EXPECT_EQ(t.samples[0].t_ns, utc_ns(2013, 6, 4, 17, 38, 9));
  EXPECT_NEAR(t.samples[0].pos.lat_deg, 41 + 2.08564 / 60, 1e-12);
  EXPECT_NEAR(t.samples[0].pos.lon_deg, -(83 + 18.32792 / 60), 1e-12);
  EXPECT_NEAR(t.samples[0].pos.alt_m, 318.2 - 34.4, 1e-9);
  ASSERT_TRUE(t.samples[0].vel_enu.has_value());
  EXPECT_NEAR(t.samples[0].vel_enu->x(), 10.0 * 1852 / 3600, 1e-9);  // 10 knots east
}

TEST(Track, PX4LogsGiveUtcTimesVelocitiesAndAttitudes) {
  const char* env = std::getenv("SKYFIX_DATA");
  const fs::path dir =
      (env && *env ? fs::path(env) : fs::path(SKYFIX_SOURCE_DIR) / ".." / "shared" / "data") / "px4-ulog";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "data set 'px4-ulog' not found (set SKYFIX_DATA); skipping";
  // SITL: the default home (47.39774 N, 8.54559 E, 488 m), GPS UTC on 2022-04-29 (README).
  const GnssTrack sitl = read_gnss_track(dir / "sample_logging_tagged_and_default_params.ulg");
  // 190 messages, of which 146 have no fix yet (fix_type < 2): those are skipped.
  ASSERT_EQ(sitl.samples.size(), 44u);
  for (const TrackSample& x : sitl.samples) {
    EXPECT_NEAR(x.pos.lat_deg, 47.39774, 1e-3);
    EXPECT_NEAR(x.pos.lon_deg, 8.54559, 1e-3);
    EXPECT_TRUE(x.vel_enu.has_value());
    EXPECT_TRUE(x.q_world_body.has_value());
  }
  EXPECT_GE(sitl.samples.front().t_ns, utc_ns(2022, 4, 29));
  EXPECT_LT(sitl.samples.front().t_ns, utc_ns(2022, 4, 30));
  // The hardware log: 32 fixes at 63.41705 N, 10.40823 E.
  const GnssTrack cube = read_gnss_track(dir / "sample_log_small.ulg");
  EXPECT_EQ(cube.samples.size(), 32u);
  EXPECT_NEAR(cube.samples[0].pos.lat_deg, 63.41705, 1e-3);
  const TrackInterpolator at(cube, Interpolation::kHermite);
  EXPECT_TRUE(at.state((at.start() + at.end()) / 2).has_value());
}

TEST(LeverArm, FiveDegreesOfAttitudeErrorMoveThePapersCameraByAtMost4cm) {
  const Eigen::Vector3d lever(0.09, 0.04, 0.22);
  const double a = 5 * M_PI / 180;
  const double bound = lever_arm_error_bound_per_axis(lever, a);
  EXPECT_LT(bound, 0.04);
  // The analytic bound for the largest total angle (the cube's corner, sqrt(3) x 5 degrees)
  // is above it; for one 5-degree rotation it is 2 sin(2.5 deg) |l|.
  EXPECT_LE(bound, lever_arm_error_bound(lever, std::sqrt(3.0) * a) + 1e-12);
  EXPECT_NEAR(lever_arm_error_bound(lever, a), 2 * std::sin(a / 2) * lever.norm(), 1e-15);
  const LeverArmErrorStats mc = lever_arm_error_monte_carlo(lever, a, 200000, 3);
  std::printf(
      "lever 9/4/22 cm, +-5 deg per axis: bound %.4f m; Monte Carlo mean %.4f, rms %.4f, p95 %.4f, max %.4f m\n", bound,
      mc.mean_m, mc.rms_m, mc.p95_m, mc.max_m);
  EXPECT_LE(mc.max_m, bound + 1e-9);
  EXPECT_GT(mc.max_m, 0.9 * bound);
  EXPECT_LT(mc.rms_m, mc.max_m);
  // Rotating the lever by the attitude is what puts the camera where it is.
  const Eigen::Quaterniond q = geo::attitude_from_ypr_deg(90, 0, 0);  // facing east
  const Eigen::Vector3d c = camera_position(Eigen::Vector3d::Zero(), q, Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(c.x(), 1, 1e-12);  // 1 m forward is 1 m east
  EXPECT_NEAR(c.y(), 0, 1e-12);
}

}  // namespace
}  // namespace skyfix

namespace skyfix {

// What nmea_sink writes, parse_nmea reads back: position to 2e-9 degrees, altitude, time, date.
TEST(Nmea, EncodedSentencesParseBackToTheEstimate) {
  NmeaEncoder enc(NmeaOptions{});
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.lat_deg = -33.8688197;
  p.lon_deg = 151.2092955;
  p.alt_m = 58.25;
  p.covariance_enu = Eigen::Matrix3d::Identity() * 4;
  const Timestamp t = utc_ns(2026, 12, 18) + seconds_to_ns(3600 * 13 + 60 * 7 + 9.25);
  bool gga = false, rmc = false;
  for (const std::string& line : enc.encode(t, p)) {
    std::string why;
    const auto f = parse_nmea(line, &why);
    if (line.find("GSA") != std::string::npos || line.find("VTG") != std::string::npos) {
      EXPECT_FALSE(f);
      continue;
    }
    ASSERT_TRUE(f) << line << ": " << why;
    EXPECT_NEAR(f->lat_deg, p.lat_deg, 2e-9);
    EXPECT_NEAR(f->lon_deg, p.lon_deg, 2e-9);
    EXPECT_NEAR(f->seconds_of_day, 3600 * 13 + 60 * 7 + 9.25, 1e-6);
    if (f->type == "GGA") {
      gga = true;
      EXPECT_NEAR(f->alt_m, 58.25, 1e-3);
      EXPECT_EQ(f->quality, 1);
      EXPECT_NEAR(f->hdop, std::sqrt(8.0), 0.01);
    } else {
      rmc = true;
      EXPECT_EQ(f->day, 18);
      EXPECT_EQ(f->month, 12);
      EXPECT_EQ(f->year, 2026);
    }
  }
  EXPECT_TRUE(gga && rmc);
  std::string why;
  NmeaProblem kind;
  EXPECT_FALSE(parse_nmea("$GPGGA,130709.25,3352.1291820,S*00", &why, &kind));
  EXPECT_EQ(kind, NmeaProblem::kChecksum);
  EXPECT_FALSE(parse_nmea(nmea_sentence("GPGGA,130709.25,9999.0,S,15112.5577300,E,1,10,1.0,5,M,0,M,,"), &why, &kind));
  EXPECT_EQ(kind, NmeaProblem::kMalformed) << why;
}

}  // namespace skyfix
