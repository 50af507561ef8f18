// The flight simulator behind `skyfix simulate CONFIG`: a world, a flight, a downward camera,
// IMU, barometer and GNSS, each at its own rate, with exact ground truth, written as a
// dataset folder that the `dataset` source plugin reads directly.
//
// Dataset layout (one folder per vehicle; a two-vehicle run adds follower/):
//   manifest.toml      what is here: files, rates, camera, origin, seed
//   world.tif          the map (GeoTIFF, UTM), shared by both vehicles: a true orthophoto
//   dem.tif            its ground heights (Float32, WGS84 ellipsoidal; [terrain]; flat by default)
//   rig.toml           [camera.down] intrinsics; the mount is downward_camera_mount()
//   frames/NNNNNN.jpg  camera frames (or .png); frames.csv: image,timestamp_ns (every timestamp_ns:
//                      nanoseconds since the Unix epoch, UTC, from [flight] start_utc)
//   sensors.csv        timestamp_ns, IMU (gx..az), baro_alt_m, GNSS (lat, lon, alt_m, h_std_m,
//                      v_std_m), the autopilot's attitude estimate (aqw..aqz, q_world_body):
//                      blank cells where a sensor has no sample at that time
//   truth.csv          timestamp_ns, east/north/up (m, grid frame about the map centre; up above
//                      the ground plane), lat, lon, alt_m (ellipsoidal), qw..qz (q_world_body,
//                      ENU <- FRD), ve/vn/vu, heading_deg (grid), agl_m (height above the
//                      ground straight below), at the IMU rate and at every frame
//
// The world frame is the map's UTM grid, origin at the map centre: "north" is grid north
// (the default world sits on its zone's central meridian, where grid and true north agree).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/sim/terrain.h"
#include "skyfix/sensors/sim/trajectory.h"
#include "skyfix/sensors/sim/world.h"

namespace skyfix::sim {

struct MapOptions {
  std::filesystem::path path;  // a GeoTIFF to fly over instead of generating a world
  double ground_alt_m = 400;
  static void declare(Schema<MapOptions>& s);
};

struct CameraSimOptions {
  std::string model = "pinhole";
  int width = 640, height = 480;
  double fx = 500, fy = 500, cx = 319.5, cy = 239.5;
  std::vector<double> distortion;
  double rate_hz = 10;
  double exposure_s = 0.004;
  double noise_sigma = 2;
  bool motion_blur = true;
  bool photometric = true;
  double gain_step = 0.01;
  std::string format = "jpg";
  int jpeg_quality = 95;
  bool video = false;  // also frames.avi: every frame as MJPEG at rate_hz (a camera's recording)
  static void declare(Schema<CameraSimOptions>& s);
};

struct ImuSimOptions {
  double rate_hz = 200;
  double gyro_noise = 1.7e-4;       // rad/s/sqrt(Hz)
  double gyro_bias = 1e-3;          // rad/s, 1-sigma initial
  double gyro_bias_walk = 2e-5;     // rad/s^2/sqrt(Hz)
  double accel_noise = 2e-3;        // m/s^2/sqrt(Hz)
  double accel_bias = 0.02;         // m/s^2
  double accel_bias_walk = 3e-4;    // m/s^3/sqrt(Hz)
  static void declare(Schema<ImuSimOptions>& s);
};

struct BaroSimOptions {
  double rate_hz = 25;
  double noise_m = 0.3;
  double drift_m_per_sqrt_s = 0.01;
  static void declare(Schema<BaroSimOptions>& s);
};

// The autopilot's attitude estimate (an AHRS or EKF fusing this IMU with a compass), as the
// attitude a real flight log or photo XMP carries: the true attitude turned by first-order
// Gauss-Markov errors about world east/north (tilt) and up (yaw).
struct AhrsSimOptions {
  double rate_hz = 50;
  double tilt_sigma_deg = 0.1;   // roll/pitch error, 1-sigma
  double yaw_sigma_deg = 0.3;    // heading error, 1-sigma (a calibrated compass)
  double correlation_s = 100;    // time constant of the errors
  static void declare(Schema<AhrsSimOptions>& s);
};

struct GnssSimOptions {
  double rate_hz = 5;
  double h_sigma_m = 1.5, v_sigma_m = 3;
  double correlation_s = 30;
  std::vector<double> outages;  // start_s, end_s pairs
  std::vector<double> spoofs;   // start_s, end_s, east_m, north_m quadruples
  static void declare(Schema<GnssSimOptions>& s);
  void validate(std::vector<std::string>& problems) const;
};

struct FollowerSimOptions {
  bool enabled = false;
  double distance_m = 30;
  double up_offset_m = 0;
  static void declare(Schema<FollowerSimOptions>& s);
};

struct OutputSimOptions {
  std::filesystem::path path = "out/sim/default";
  int seed = 1;
  static void declare(Schema<OutputSimOptions>& s);
};

struct SimulationOptions {
  WorldOptions world;
  MapOptions map;
  TerrainOptions terrain;
  FlightPlanOptions flight;
  CameraSimOptions camera;
  ImuSimOptions imu;
  BaroSimOptions baro;
  AhrsSimOptions ahrs;
  GnssSimOptions gnss;
  FollowerSimOptions follower;
  OutputSimOptions output;
  bool noise_free = false;  // every error model off (tests)
};

// Reads a simulation config (sections world, map, terrain, flight, camera, imu, baro, ahrs, gnss, follower,
// output). Every problem goes to `diagnostics` with its location.
SimulationOptions load_simulation(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                  Diagnostics& diagnostics);
// Parameter specs per section, for `skyfix describe simulate`.
std::vector<std::pair<std::string, std::vector<ParamSpec>>> simulation_schema();

struct SimulationSummary {
  std::filesystem::path dataset;
  int frames = 0, imu_samples = 0, gnss_fixes = 0;
  double duration_s = 0, distance_m = 0;
};

// Writes the dataset. An existing output folder is replaced only when it is empty or holds a
// previous dataset (a manifest.toml); anything else is an Error and nothing is written.
// `progress(done, total)` is called as frames are rendered.
SimulationSummary simulate(const SimulationOptions& options,
                           const std::function<void(int, int)>& progress = nullptr);

}  // namespace skyfix::sim
