// Reference views from a mapping flight, as users run them: `skyfix db prepare` on a simulated
// mapping flight and on real photos, then `skyfix locate` of other frames against the views.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/dataset.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::sh;

const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix ";

struct Errors {
  int frames = 0, ok = 0;
  std::vector<double> metres;  // of the ok fixes, sorted
  double pct(double q) const {
    return metres.empty() ? NAN : metres[std::min(metres.size() - 1, static_cast<std::size_t>(q * metres.size()))];
  }
  std::string str() const {
    char b[160];
    std::snprintf(b, sizeof b, "%d of %d localized, median %.2f m, p90 %.2f m, max %.2f m", ok, frames, pct(0.5),
                  pct(0.9), metres.empty() ? NAN : metres.back());
    return b;
  }
};

// Fixes (csv_sink of tile_matcher's fix: image, status, east_m, north_m) against a truth
// position per image name, UTM.
Errors score(const std::filesystem::path& fixes, const std::map<std::string, Eigen::Vector2d>& truth) {
  const CsvTable f = CsvTable::read(fixes);
  Errors e;
  for (std::size_t r = 0; r < f.rows(); ++r) {
    ++e.frames;
    if (f.cell(r, f.column("status")) != "ok") continue;
    ++e.ok;
    const Eigen::Vector2d p(*f.number(r, f.column("east_m")), *f.number(r, f.column("north_m")));
    e.metres.push_back((p - truth.at(f.cell(r, f.column("image")))).norm());
  }
  std::sort(e.metres.begin(), e.metres.end());
  return e;
}

// `skyfix db prepare` of `views` into `db`, then `skyfix locate` of `frames` against it into
// `fixes`, as a user runs them (`prepare_flags`: more db prepare flags).
void prepare_and_locate(const std::filesystem::path& views, const std::filesystem::path& frames,
                        const std::filesystem::path& db, const std::filesystem::path& fixes,
                        const std::string& prepare_flags = "") {
  std::string out;
  ASSERT_EQ(sh(kSkyfix + "db prepare -q --images " + views.string() + " --out " + db.string() + prepare_flags, out), 0)
      << out;
  ASSERT_EQ(
      sh(kSkyfix + "locate --map " + db.string() + " --images " + frames.string() + " --out " + fixes.string(), out), 0)
      << out;
}

// Where each frame's principal ray meets the flat ground of a simulated dataset (truth.csv at
// every frame; the world is the UTM grid about the map centre, ground at up = 0), in UTM.
std::map<std::string, Eigen::Vector2d> frame_centres(const std::filesystem::path& dir) {
  const DatasetManifest m = read_dataset_manifest(dir);
  const geo::UtmCoord c = geo::to_utm({m.origin_lat, m.origin_lon}, m.utm_zone);
  const CsvTable frames = CsvTable::read(dir / "frames.csv"), truth = CsvTable::read(dir / "truth.csv");
  std::map<std::string, std::size_t> row_at;
  for (std::size_t r = 0; r < truth.rows(); ++r) row_at[truth.cell(r, truth.column("timestamp_ns"))] = r;
  std::map<std::string, Eigen::Vector2d> out;
  for (std::size_t i = 0; i < frames.rows(); ++i) {
    const std::size_t r = row_at.at(frames.cell(i, frames.column("timestamp_ns")));
    auto v = [&](const char* k) { return *truth.number(r, truth.column(k)); };
    const Eigen::Vector3d p(v("east_m"), v("north_m"), v("up_m"));
    const Eigen::Quaterniond q(v("qw"), v("qx"), v("qy"), v("qz"));
    const Eigen::Vector3d ray = q * downward_camera_mount() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d g = p + ray * (-p.z() / ray.z());
    out[frames.cell(i, frames.column("image"))] = Eigen::Vector2d(c.easting_m + g.x(), c.northing_m + g.y());
  }
  return out;
}

// A mapping flight at 250 m (frames at the world's 0.5 m) becomes views; a survey at 100 m over
// the same ground, another seed, is localized against them with `skyfix locate`'s defaults. A
// fix is the frame centre (no attitude input), scored against where the frame's principal
// ray meets the ground. Both georeferences on the same frames: the ground homography (the
// default) and the swarm paper's eq. 2; the level survey lines keep them close.
TEST(ReferenceViewsPipeline, ASimulatedMappingFlightLocalizesAnotherFlightsFrames) {
  testing::TempDir tmp("views_sim");
  std::string out;
  const std::string sim = kSkyfix + "simulate " + SKYFIX_SOURCE_DIR + "/configs/sim/default.toml --set imu.rate_hz=50 ";
  ASSERT_EQ(sh(sim +
                   "--set camera.rate_hz=1 --set flight.altitude_m=250 --set flight.spacing_m=250 --set "
                   "flight.width_m=250 --set flight.start_east_m=-400 --set output.path=" +
                   (tmp / "mapping").string(),
               out),
            0)
      << out;
  ASSERT_EQ(
      sh(sim + "--set camera.rate_hz=0.5 --set output.seed=7 --set output.path=" + (tmp / "survey").string(), out), 0)
      << out;
  const auto truth = frame_centres(tmp / "survey");
  std::map<std::string, Errors> by;
  for (const std::string g : {"ground", "eq2"}) {
    const auto db = tmp / ("views-" + g + ".db");
    const auto fixes = tmp / ("fixes-" + g + ".csv");
    ASSERT_NO_FATAL_FAILURE(
        prepare_and_locate(tmp / "mapping", tmp / "survey" / "frames", db, fixes, " --set views.georeference=" + g));
    by[g] = score(fixes, truth);
    std::printf("views (%s georeference): %s\n", g.c_str(), by[g].str().c_str());
  }
  const Errors& e = by["ground"];
  EXPECT_GE(e.ok, e.frames * 95 / 100);
  EXPECT_LT(e.pct(0.5), 0.5);
  EXPECT_LT(e.pct(0.9), 1.5);
  EXPECT_LT(e.metres.back(), 5.0) << "no false fix";
  EXPECT_LT(by["eq2"].metres.back(), 5.0) << "no false fix";

  // Frames of another feature kind: refused with what to do, not matched.
  const testing::ShellResult r = testing::run_shell(kSkyfix + "locate --map " + (tmp / "views-ground.db").string() +
                                                    " --images " + (tmp / "survey" / "frames").string() + " --out " +
                                                    (tmp / "orb.csv").string() + " --set features.type=orb");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("sift"), std::string::npos) << r.output;
}

// seneca (senseFly, fixed camera, NIR fields): views from the north-east-bound lines, the
// frames of the south-west-bound lines localized against them, EXIF GPS as truth. The
// metadata limits this set: `Heading` is the GNSS course, not the airframe's yaw (a crab of
// several degrees rotates every view), the pitch and roll convention is undocumented, and a
// fix is the frame centre while the truth is the camera (70 m x tan(10 deg) = 12 m).
TEST(ReferenceViewsData, SenecaNorthEastLinesLocalizeTheSouthWestLines) {
  SKYFIX_REQUIRE_DATA(dir, "seneca");
  testing::TempDir tmp("views_seneca");
  std::filesystem::create_directories(tmp / "ne");
  std::filesystem::create_directories(tmp / "sw");
  const CsvTable exif = CsvTable::read(dir / "exif_xmp.csv");
  std::map<std::string, Eigen::Vector2d> truth;
  for (std::size_t r = 0; r < exif.rows(); ++r) {
    const std::string name = exif.cell(r, exif.require_column("FileName"));
    const double heading = *exif.number(r, exif.require_column("Heading"));
    const bool sw = heading > 180;
    std::filesystem::create_symlink(dir / "images" / name, tmp / (sw ? "sw" : "ne") / name);
    const geo::UtmCoord u = geo::to_utm(
        {*exif.number(r, exif.require_column("Latitude")), *exif.number(r, exif.require_column("Longitude"))}, 17);
    truth[name] = {u.easting_m, u.northing_m};
  }
  ASSERT_NO_FATAL_FAILURE(prepare_and_locate(tmp / "ne", tmp / "sw", tmp / "ne.db", tmp / "fixes.csv",
                                             std::string(" --rig ") + SKYFIX_SOURCE_DIR + "/configs/rigs/seneca.toml"));
  const Errors e = score(tmp / "fixes.csv", truth);
  std::printf("seneca, south-west lines against north-east-line views: %s\n", e.str().c_str());
  EXPECT_EQ(e.frames, 14);
  EXPECT_GE(e.ok, 8);
  EXPECT_LT(e.pct(0.5), 20.0);
  EXPECT_LT(e.metres.back(), 50.0) << "within half a footprint (100 m across)";
}

// brighton-beach (DJI, gimbal nadir, 40 m): views from the even-numbered photos, the
// odd-numbered ones localized against them, EXIF GPS as truth. Every odd photo's neighbours
// are views on its own line; the south-west line's XMP yaw, wrong by 180 deg, is corrected by
// the yaw check before its photos become views.
TEST(ReferenceViewsData, BrightonBeachEvenPhotosLocalizeTheOddOnes) {
  SKYFIX_REQUIRE_DATA(dir, "brighton-beach");
  testing::TempDir tmp("views_brighton");
  std::filesystem::create_directories(tmp / "even");
  std::filesystem::create_directories(tmp / "odd");
  const CsvTable exif = CsvTable::read(dir / "exif_xmp.csv");
  std::map<std::string, Eigen::Vector2d> truth;
  for (std::size_t r = 0; r < exif.rows(); ++r) {
    const std::string name = exif.cell(r, exif.require_column("FileName"));  // DJI_00NN.JPG
    const bool even = std::stoi(name.substr(4, 4)) % 2 == 0;
    std::filesystem::create_symlink(dir / "images" / name, tmp / (even ? "even" : "odd") / name);
    const geo::UtmCoord u = geo::to_utm(
        {*exif.number(r, exif.require_column("GPSLatitude")), *exif.number(r, exif.require_column("GPSLongitude"))});
    truth[name] = {u.easting_m, u.northing_m};
  }
  ASSERT_NO_FATAL_FAILURE(prepare_and_locate(tmp / "even", tmp / "odd", tmp / "even.db", tmp / "fixes.csv"));
  const Errors e = score(tmp / "fixes.csv", truth);
  std::printf("brighton-beach, odd photos against views of the even ones: %s\n", e.str().c_str());
  EXPECT_EQ(e.frames, 9);
  EXPECT_GE(e.ok, 7);
  EXPECT_LT(e.pct(0.5), 2.0);
  EXPECT_LT(e.metres.back(), 10.0) << "no false fix";
}

}  // namespace
}  // namespace skyfix
