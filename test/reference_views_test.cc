// Reference views from a mapping flight, as users run them: `skyfix db prepare` on a simulated
// mapping flight and on real photos, then `skyfix locate` of other frames against the views.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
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

// Links each photo listed in `dir`/`table` into tmp/<group(table, row)>/ and returns its EXIF
// GPS position (columns `lat`, `lon`) in UTM zone `zone` (-1: its own), by name.
std::map<std::string, Eigen::Vector2d> split_photos(
    const std::filesystem::path& dir, const std::string& table, const char* lat, const char* lon, int zone,
    const std::filesystem::path& tmp, const std::function<std::string(const CsvTable&, std::size_t)>& group) {
  const CsvTable exif = CsvTable::read(dir / table);
  std::map<std::string, Eigen::Vector2d> truth;
  for (std::size_t r = 0; r < exif.rows(); ++r) {
    const std::string name = exif.cell(r, exif.require_column("FileName"));
    std::filesystem::create_directories(tmp / group(exif, r));
    std::filesystem::create_symlink(dir / "images" / name, tmp / group(exif, r) / name);
    const geo::UtmCoord u =
        geo::to_utm({*exif.number(r, exif.require_column(lat)), *exif.number(r, exif.require_column(lon))}, zone);
    truth[name] = {u.easting_m, u.northing_m};
  }
  return truth;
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

// `ground.flying_height = "images"` on a simulated flight at 100 m whose track (the truth) has
// the attitude: every photo's height from its images chained to the track, against the 100 m.
TEST(ReferenceViewsPipeline, FlyingHeightFromTheImagesOfASimulatedFlightMatchesItsTruth) {
  testing::TempDir tmp("views_height");
  std::string out;
  ASSERT_EQ(sh(kSkyfix + "simulate " + SKYFIX_SOURCE_DIR +
                   "/configs/sim/default.toml -q --set imu.rate_hz=50 --set camera.rate_hz=0.5 --set output.path=" +
                   (tmp / "flight").string(),
               out),
            0)
      << out;
  std::ofstream(tmp / "georef.toml") << "[photos]\npath = \"" << (tmp / "flight").string()
                                     << "\"\n[ground]\nflying_height = \"images\"\n[output]\npath = \""
                                     << (tmp / "georef").string() << "\"\northo = false\ngeotag = false\n";
  ASSERT_EQ(sh(kSkyfix + "georef -q " + (tmp / "georef.toml").string(), out), 0) << out;
  const CsvTable c = CsvTable::read(tmp / "georef" / "cameras.csv");
  std::vector<double> err;
  for (std::size_t r = 0; r < c.rows(); ++r)
    if (const auto h = c.number(r, c.require_column("height_m"))) err.push_back(std::abs(*h - 100) / 100);
  std::sort(err.begin(), err.end());
  ASSERT_GT(err.size(), 60u);
  std::printf("flying height from the images: %zu photos, relative error median %.4f, max %.4f\n", err.size(),
              err[err.size() / 2], err.back());
  EXPECT_EQ(err.size(), c.rows()) << "every photo has a height";
  EXPECT_LT(err[err.size() / 2], 0.01);
  EXPECT_LT(err.back(), 0.03);
}

// seneca (senseFly, fixed camera, NIR fields): views from the north-east-bound lines, the
// frames of the south-west-bound lines localized against them, EXIF GPS as truth. The
// metadata limits this set: `Heading` is the GNSS course, not the airframe's yaw (a crab of
// several degrees rotates every view), the pitch and roll convention is undocumented, and a
// fix is the frame centre while the truth is the camera (70 m x tan(10 deg) = 12 m).
TEST(ReferenceViewsData, SenecaNorthEastLinesLocalizeTheSouthWestLines) {
  SKYFIX_REQUIRE_DATA(dir, "seneca");
  testing::TempDir tmp("views_seneca");
  const auto truth =
      split_photos(dir, "exif_xmp.csv", "Latitude", "Longitude", 17, tmp.path(), [](const CsvTable& t, std::size_t r) {
        return *t.number(r, t.require_column("Heading")) > 180 ? "sw" : "ne";
      });
  ASSERT_NO_FATAL_FAILURE(prepare_and_locate(tmp / "ne", tmp / "sw", tmp / "ne.db", tmp / "fixes.csv",
                                             std::string(" --rig ") + SKYFIX_SOURCE_DIR + "/configs/rigs/seneca.toml"));
  const Errors e = score(tmp / "fixes.csv", truth);
  std::printf("seneca, south-west lines against north-east-line views: %s\n", e.str().c_str());
  EXPECT_EQ(e.frames, 14);
  EXPECT_GE(e.ok, 8);
  EXPECT_LT(e.pct(0.5), 20.0);
  EXPECT_LT(e.metres.back(), 50.0) << "within half a footprint (100 m across)";
  // Heights: each fix's altitude is the view's ground (carried from the mapping flight: 211 m,
  // the photos' AltitudeWGS84 less their Height) plus its height above it from the scale,
  // WGS84 ellipsoidal like AltitudeWGS84 (before, the ground was 0 and alt_m 64-88 m). The
  // height from the scale is what errs: 55-83 m for photos 64-71 m above take-off, because
  // each view's scale comes from its own photo's GPS and attitude (issue 41 adjusts them).
  // Issue 38's target, every fix within 10 m, is not met on this set: 7 of 10 are.
  const CsvTable exif = CsvTable::read(dir / "exif_xmp.csv"), fixes = CsvTable::read(tmp / "fixes.csv");
  std::map<std::string, double> wgs84;
  for (std::size_t r = 0; r < exif.rows(); ++r)
    wgs84[exif.cell(r, exif.require_column("FileName"))] = *exif.number(r, exif.require_column("AltitudeWGS84"));
  int compared = 0;
  std::vector<double> errors;
  for (std::size_t r = 0; r < fixes.rows(); ++r) {
    if (fixes.cell(r, fixes.require_column("status")) != "ok") continue;
    const auto alt = fixes.number(r, fixes.require_column("alt_m"));
    const std::string image = std::filesystem::path(fixes.cell(r, fixes.require_column("image"))).filename().string();
    ASSERT_TRUE(alt.has_value()) << image << ": no altitude";
    EXPECT_EQ(fixes.cell(r, fixes.require_column("ground_source")), "views");
    EXPECT_NEAR(*fixes.number(r, fixes.require_column("ground_alt_m")), 211.4, 1.0) << image;
    errors.push_back(std::abs(*alt - wgs84.at(image)));
    ++compared;
  }
  std::sort(errors.begin(), errors.end());
  ASSERT_FALSE(errors.empty());
  std::printf("seneca fixes' altitude against AltitudeWGS84: %d fixes, median %.1f m, worst %.1f m\n", compared,
              errors[errors.size() / 2], errors.back());
  EXPECT_EQ(compared, e.ok);
  EXPECT_LT(errors[errors.size() / 2], 10.0);
  EXPECT_LT(errors.back(), 20.0) << "the height from the scale errs by up to 20% here (see above)";
}

// brighton-beach (DJI, gimbal nadir, 40 m): views from the even-numbered photos, the
// odd-numbered ones localized against them, EXIF GPS as truth. Every odd photo's neighbours
// are views on its own line; the south-west line's XMP yaw, wrong by 180 deg, is corrected by
// the yaw check before its photos become views.
TEST(ReferenceViewsData, BrightonBeachEvenPhotosLocalizeTheOddOnes) {
  SKYFIX_REQUIRE_DATA(dir, "brighton-beach");
  testing::TempDir tmp("views_brighton");
  const auto truth = split_photos(dir, "exif_xmp.csv", "GPSLatitude", "GPSLongitude", -1, tmp.path(),
                                  [](const CsvTable& t, std::size_t r) {  // DJI_00NN.JPG
                                    return std::stoi(t.cell(r, t.require_column("FileName")).substr(4, 4)) % 2 == 0
                                               ? "even"
                                               : "odd";
                                  });
  ASSERT_NO_FATAL_FAILURE(prepare_and_locate(tmp / "even", tmp / "odd", tmp / "even.db", tmp / "fixes.csv"));
  const Errors e = score(tmp / "fixes.csv", truth);
  std::printf("brighton-beach, odd photos against views of the even ones: %s\n", e.str().c_str());
  EXPECT_EQ(e.frames, 9);
  EXPECT_GE(e.ok, 7);
  EXPECT_LT(e.pct(0.5), 2.0);
  EXPECT_LT(e.metres.back(), 10.0) << "no false fix";
}

// caliterra (a Canon's built-in GPS, no attitude, an altitude that climbs 114 m over flat
// ground): views from the first 34 photos (the first loop, 70 s), each photo's height and
// heading from the images chained to the GPS (configs/data/caliterra-views.toml); the 41 later
// photos, which revisit the ground, localized against them with `skyfix locate`'s defaults,
// scored against their EXIF GPS. The truth is weak: the camera's GPS repeats fixes (IMG_9370
// and IMG_9371 share one) and consecutive photos' GPS displacements against their image
// displacements imply heights from 19 m to 172 m (docs/results.md). So the bounds on the error
// are fractions of the site's extent (140 m x 100 m), not metre-level ones; the matches
// themselves are genuine (`skyfix locate --draw`).
TEST(ReferenceViewsData, CaliterraFirstLoopViewsLocalizeTheLaterFrames) {
  SKYFIX_REQUIRE_DATA(dir, "caliterra");
  testing::TempDir tmp("views_caliterra");
  const auto truth = split_photos(dir, "exif.csv", "GPSLatitude", "GPSLongitude", 14, tmp.path(),
                                  [](const CsvTable&, std::size_t r) { return r < 34 ? "first" : "later"; });
  std::string out;
  ASSERT_EQ(sh(kSkyfix + "db prepare -q " + SKYFIX_SOURCE_DIR +
                   "/configs/data/caliterra-views.toml --set photos.path=" + (tmp / "first").string() +
                   " --set output.path=" + (tmp / "first.db").string() + " --json",
               out),
            0)
      << out;
  EXPECT_NE(out.find("\"views\": 9"), std::string::npos) << out;
  ASSERT_EQ(sh(kSkyfix + "locate --map " + (tmp / "first.db").string() + " --images " + (tmp / "later").string() +
                   " --out " + (tmp / "fixes.csv").string(),
               out),
            0)
      << out;
  const Errors e = score(tmp / "fixes.csv", truth);
  std::printf("caliterra, later photos against views of the first loop: %s\n", e.str().c_str());
  EXPECT_EQ(e.frames, 41);
  EXPECT_GE(e.ok, 35);
  EXPECT_LT(e.pct(0.5), 60.0);
  EXPECT_LT(e.pct(0.9), 100.0);
}

}  // namespace
}  // namespace skyfix
