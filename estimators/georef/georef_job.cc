#include "skyfix/estimators/georef/georef_job.h"

#include "skyfix/sensors/map/dem.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/config/sections.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/estimators/georef/footprint.h"
#include "skyfix/estimators/georef/photo_placement.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/io/photo_metadata.h"
#include "skyfix/sensors/io/track_files.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {
namespace fs = std::filesystem;

void GeorefPhotoOptions::declare(Schema<GeorefPhotoOptions>& s) {
  s.param("path", &GeorefPhotoOptions::path)
      .required()
      .doc(
          "folder of photos (relative to the config file), or a `skyfix simulate` dataset folder (its frames, "
          "frames.csv times, truth.csv track, rig.toml camera and ground height, unless set here)");
  s.param("extensions", &GeorefPhotoOptions::extensions).doc("file extensions read, case-insensitive");
  s.param("clock_offset_s", &GeorefPhotoOptions::clock_offset_s)
      .unit("s")
      .doc("added to each photo's EXIF time to give UTC (a camera on local time UTC-4 that runs 34 s slow: 14434)");
  s.param("estimate_clock_offset", &GeorefPhotoOptions::estimate_clock_offset)
      .doc(
          "find the offset by matching the photos' EXIF GPS with the track (needs [track] path); replaces "
          "clock_offset_s");
  s.param("clock_search_s", &GeorefPhotoOptions::clock_search_s)
      .range(1, 7 * 86400)
      .unit("s")
      .doc("the estimated offset is searched within +- this");
  s.param("times", &GeorefPhotoOptions::times)
      .doc(
          "a CSV of capture times for photos without EXIF ones (video or simulated frames): a column image (or "
          "file, name) and a time column as [track] reads it (timestamp_ns, ISO 8601, ...); or an ArduPilot "
          "log (.bin) whose CAM (else TRIG) records are the exposures, one per photo in the photos' order, in UTC "
          "(clock_offset_s 0); empty: EXIF DateTimeOriginal. A `skyfix simulate` dataset as path sets it to "
          "frames.csv");
}

void GeorefTrackOptions::declare(Schema<GeorefTrackOptions>& s) {
  s.param("path", &GeorefTrackOptions::path)
      .doc(
          "GNSS track: CSV, PX4 ULog (.ulg), ArduPilot DataFlash (.bin) or NMEA 0183 (a file of sentences, any name); empty: each photo's own EXIF "
          "GPS");
  s.param("interpolation", &GeorefTrackOptions::interpolation)
      .choices({"linear", "hermite"})
      .doc("position at the exposure: linear between fixes, or the cubic Hermite through them with their velocities");
  s.param("max_gap_s", &GeorefTrackOptions::max_gap_s)
      .min(0.001)
      .unit("s")
      .doc("an exposure between two fixes further apart than this gets no position");
  s.param("time_column", &GeorefTrackOptions::time_column).doc("CSV time column (empty: found by name)");
  s.param("lat_column", &GeorefTrackOptions::lat_column).doc("CSV latitude column (empty: found by name)");
  s.param("lon_column", &GeorefTrackOptions::lon_column).doc("CSV longitude column (empty: found by name)");
  s.param("alt_column", &GeorefTrackOptions::alt_column).doc("CSV ellipsoidal height column (empty: found by name)");
  s.param("horizontal_accuracy_m", &GeorefTrackOptions::horizontal_accuracy_m)
      .min(0)
      .unit("m")
      .doc("written to geo.txt for the photogrammetry tool (0: not written)");
  s.param("vertical_accuracy_m", &GeorefTrackOptions::vertical_accuracy_m)
      .min(0)
      .unit("m")
      .doc("written to geo.txt with the horizontal accuracy");
}

void GeorefCameraOptions::declare(Schema<GeorefCameraOptions>& s) {
  s.param("rig", &GeorefCameraOptions::rig)
      .doc("rig TOML with [camera.NAME] intrinsics and mount (q_body_camera); empty: intrinsics from EXIF");
  s.param("name", &GeorefCameraOptions::name).doc("the rig's camera (empty: the rig's only camera)");
  s.param("focal_px", &GeorefCameraOptions::focal_px)
      .min(0)
      .unit("px")
      .doc("focal length at the photos' size; 0: from EXIF (or the rig)");
  s.param("lever_arm_m", &GeorefCameraOptions::lever_arm_m)
      .unit("m")
      .doc("antenna -> camera offset in the body frame (x forward, y right, z down)");
  s.param("attitude", &GeorefCameraOptions::attitude)
      .choices({"auto", "gimbal", "body", "nadir"})
      .doc(
          "where the camera's pointing comes from: gimbal angles in the XMP (DJI), the body attitude (the track's, "
          "else the XMP flight angles) and the rig mount, or straight down with the image top along the heading; "
          "auto: the first of these the photo has");
  s.param("yaw_check_deg", &GeorefCameraOptions::yaw_check_deg)
      .range(0, 180)
      .unit("deg")
      .doc(
          "match each photo with its neighbour and rotate its heading when the image content disagrees with the "
          "stated attitude by more than this (a yaw 180 degrees off, as DJI's XMP on some lines); 0: off");
}

void GeorefGroundOptions::declare(Schema<GeorefGroundOptions>& s) {
  s.param("height_m", &GeorefGroundOptions::height_m)
      .unit("m")
      .doc(
          "flat ground's ellipsoidal height; unset: the median of the photos' altitude minus their height above "
          "take-off");
  declare_dem_fields(s);  // footprints and orthophotos on the DEM instead of flat ground
  s.param("flying_height", &GeorefGroundOptions::flying_height)
      .choices({"gnss", "images"})
      .doc(
          "where each photo's height above the ground comes from: gnss, its altitude minus the ground's; images, "
          "for photos whose altitude is unusable (a camera's built-in GPS): consecutive photos matched and "
          "chained, each photo's neighbours fitted to their GNSS positions by a similarity (metres per pixel x "
          "focal length; through the photo's attitude when it has one, else a nadir camera assumed), and photos "
          "without a stated heading take the chain's (docs/swarm.md); without height_m or dem the ground is the "
          "median of altitude minus that height");
}

void GeorefSelectionOptions::declare(Schema<GeorefSelectionOptions>& s) {
  s.param("blur", &GeorefSelectionOptions::blur).doc("drop photos whose Crete et al. (2007) blur exceeds max_blur");
  s.param("max_blur", &GeorefSelectionOptions::max_blur).range(0, 1).doc("0 sharp .. 1 blurred; the paper uses 0.35");
  s.param("height", &GeorefSelectionOptions::height).doc("drop photos taken in ascent or descent");
  s.param("height_tolerance", &GeorefSelectionOptions::height_tolerance)
      .range(0, 1)
      .doc(
          "a height above the ground further than this fraction from the cruise (median) height is ascent or "
          "descent");
  s.param("max_vertical_speed_mps", &GeorefSelectionOptions::max_vertical_speed_mps)
      .min(0)
      .unit("m/s")
      .doc("a photo taken climbing or sinking faster than this is dropped");
  s.param("overlap", &GeorefSelectionOptions::overlap).doc("thin the photos to target_overlap");
  s.param("target_overlap", &GeorefSelectionOptions::target_overlap)
      .range(0, 1)
      .doc("a photo is dropped while its neighbours still overlap each other by at least this");
}

void GeorefOutputOptions::declare(Schema<GeorefOutputOptions>& s) {
  s.param("path", &GeorefOutputOptions::path)
      .doc(
          "output folder (relative to the config file): new, empty, or a previous run's (replaced); a folder "
          "holding other files is refused");
  s.param("geotag", &GeorefOutputOptions::geotag).doc("write copies of the kept photos with their position in EXIF");
  s.param("ortho", &GeorefOutputOptions::ortho).doc("write an orthorectified GeoTIFF per kept photo");
  s.param("ortho_gsd_m", &GeorefOutputOptions::ortho_gsd_m)
      .min(0)
      .unit("m")
      .doc("orthophoto pixel size; 0: the photo's own nadir ground sample distance");
  s.param("ortho_max_px", &GeorefOutputOptions::ortho_max_px)
      .range(64, 32768)
      .unit("px")
      .doc("the longest orthophoto side; the pixel grows beyond it");
}

namespace {
const std::vector<std::string> kSections = {"photos", "track", "camera", "ground", "selection", "output"};
}

void bind_placement_sections(const std::map<std::string, ParamMap>& all,
                             const std::map<std::string, SourceLocation>& where, GeorefOptions& o, Diagnostics& d) {
  bind_section(all, where, "photos", o.photos, d);
  bind_section(all, where, "track", o.track, d);
  bind_section(all, where, "camera", o.camera, d);
  bind_section(all, where, "ground", o.ground, d);
  bind_section(all, where, "selection", o.selection, d);
  if (o.camera.lever_arm_m.size() != 3)
    d.error(where.count("camera") ? where.at("camera") : SourceLocation{},
            "[camera] lever_arm_m: 3 values (x forward, y right, z down), not " +
                std::to_string(o.camera.lever_arm_m.size()));
  if (o.photos.estimate_clock_offset && o.track.path.empty())
    d.error(where.count("photos") ? where.at("photos") : SourceLocation{},
            "[photos] estimate_clock_offset needs a track: set [track] path");
}

GeorefOptions load_georef(const fs::path& file, const std::vector<std::string>& overrides, Diagnostics& d) {
  GeorefOptions o;
  std::map<std::string, SourceLocation> where;
  const auto all = load_sections(file, "georef", kSections, overrides, d, &where);
  bind_placement_sections(all, where, o, d);
  bind_section(all, where, "output", o.output, d);
  return o;
}

std::vector<std::pair<std::string, std::vector<ParamSpec>>> placement_schema() {
  return {{"photos", Schema<GeorefPhotoOptions>::get().specs()},
          {"track", Schema<GeorefTrackOptions>::get().specs()},
          {"camera", Schema<GeorefCameraOptions>::get().specs()},
          {"ground", Schema<GeorefGroundOptions>::get().specs()},
          {"selection", Schema<GeorefSelectionOptions>::get().specs()}};
}

std::vector<std::pair<std::string, std::vector<ParamSpec>>> georef_schema() {
  auto s = placement_schema();
  s.push_back({"output", Schema<GeorefOutputOptions>::get().specs()});
  return s;
}

namespace {

// Empty for a missing (NaN) value, as the CSV convention has it.
std::string fixed(double v, int decimals) { return std::isfinite(v) ? format_fixed(v, decimals) : ""; }


void write_geo_txt(const fs::path& file, const std::vector<PlacedPhoto>& photos, const GeorefTrackOptions& t) {
  std::ofstream out(file);
  if (!out) throw Error("cannot write '" + file.string() + "'");
  out << "EPSG:4326\n";
  for (const PlacedPhoto& p : photos) {
    if (!p.r.dropped.empty() || !p.r.positioned) continue;
    out << p.file.filename().string() << " " << fixed(p.r.lon_deg, 9) << " " << fixed(p.r.lat_deg, 9) << " "
        << fixed(p.r.alt_m, 3) << " " << fixed(p.r.yaw_deg, 3) << " " << fixed(p.r.pitch_deg, 3) << " "
        << fixed(p.r.roll_deg, 3);
    if (t.horizontal_accuracy_m > 0)
      out << " " << fixed(t.horizontal_accuracy_m, 3) << " " << fixed(t.vertical_accuracy_m, 3);
    out << "\n";
  }
}

void write_cameras_csv(const fs::path& file, const std::vector<PlacedPhoto>& photos) {
  CsvWriter w;
  w.open(file);
  w.write({"name", "time_utc", "lat", "lon", "alt_m", "yaw_deg", "pitch_deg", "roll_deg", "angles", "heading_from",
           "yaw_check_deg", "height_m", "blur", "footprint_area_m2", "kept", "reason"});
  for (const PlacedPhoto& p : photos) {
    const auto& r = p.r;
    w.write({r.name, p.utc ? iso8601_utc(*p.utc) : "", r.positioned ? fixed(r.lat_deg, 9) : "",
             r.positioned ? fixed(r.lon_deg, 9) : "", r.positioned ? fixed(r.alt_m, 3) : "",
             r.positioned ? fixed(r.yaw_deg, 3) : "", r.positioned ? fixed(r.pitch_deg, 3) : "",
             r.positioned ? fixed(r.roll_deg, 3) : "", r.positioned ? r.angles : "",
             r.positioned ? (r.heading_from.empty() ? "unknown (north assumed)" : r.heading_from) : "",
             fixed(r.yaw_check_deg, 1),
             fixed(r.height_m, 2), fixed(r.blur, 4), fixed(r.footprint_area_m2, 1), r.dropped.empty() ? "1" : "0",
             !r.dropped.empty() ? r.dropped : r.notes});
  }
  w.close();
}

void write_footprints(const fs::path& file, const std::vector<PlacedPhoto>& photos, const geo::LocalEnu& frame) {
  std::ofstream out(file);
  if (!out) throw Error("cannot write '" + file.string() + "'");
  out << "{\"type\": \"FeatureCollection\", \"name\": \"footprints\", \"features\": [";
  bool first = true;
  for (const PlacedPhoto& p : photos) {
    if (!p.footprint.valid) continue;
    out << (first ? "" : ",") << "\n{\"type\": \"Feature\", \"properties\": {\"name\": \"" << json_escape(p.r.name)
        << "\", \"kept\": " << (p.r.dropped.empty() ? "true" : "false")
        << ", \"area_m2\": " << fixed(p.footprint.area_m2, 2)
        << ", \"blur\": " << (std::isfinite(p.r.blur) ? fixed(p.r.blur, 4) : "null") << ", \"reason\": \""
        << json_escape(p.r.dropped) << "\"}, \"geometry\": {\"type\": \"Polygon\", \"coordinates\": [[";
    // RFC 7946: an outer ring runs counter-clockwise (positive signed area east/north).
    std::vector<Eigen::Vector3d> ring = p.footprint.ring;
    if (signed_polygon_area(ring) < 0) std::reverse(ring.begin(), ring.end());
    ring.push_back(ring.front());
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const geo::LatLonAlt g = frame.reverse(ring[i]);
      out << (i ? ", " : "") << "[" << fixed(g.lon_deg, 9) << ", " << fixed(g.lat_deg, 9) << "]";
    }
    out << "]]}}";
    first = false;
  }
  out << "\n]}\n";
}

// The photo resampled onto a north-up UTM grid over its footprint.
bool write_ortho(const fs::path& file, const PlacedPhoto& p, const cv::Mat& image, const GroundHeight& ground,
                 const geo::LocalEnu& frame, int zone, bool north, const GeorefOutputOptions& o) {
  double e0 = 1e300, e1 = -1e300, n0 = 1e300, n1 = -1e300;
  for (const auto& x : p.footprint.ring) {
    const geo::LatLonAlt g = frame.reverse(x);
    const geo::UtmCoord u = geo::to_utm({g.lat_deg, g.lon_deg}, zone);
    e0 = std::min(e0, u.easting_m), e1 = std::max(e1, u.easting_m);
    n0 = std::min(n0, u.northing_m), n1 = std::max(n1, u.northing_m);
  }
  double gsd = o.ortho_gsd_m;
  if (gsd <= 0) gsd = std::max(0.001, std::ceil(p.r.height_m / p.camera->fx() * 1000) / 1000);
  gsd = std::max(gsd, std::max(e1 - e0, n1 - n0) / o.ortho_max_px);
  e0 = std::floor(e0 / gsd) * gsd, n1 = std::ceil(n1 / gsd) * gsd;
  const int w = static_cast<int>(std::ceil((e1 - e0) / gsd)), h = static_cast<int>(std::ceil((n1 - n0) / gsd));
  if (w < 2 || h < 2) return false;
  // Exact mapping on a coarse grid (every 8 pixels), bilinear in between: the UTM -> ENU
  // -> camera chain is smooth at that scale.
  const int step = 8, gw = w / step + 2, gh = h / step + 2;
  const Eigen::Matrix3d r_cw = p.pose.q_world_camera.toRotationMatrix().transpose();
  cv::Mat cx(gh, gw, CV_32F), cy(gh, gw, CV_32F);
  for (int j = 0; j < gh; ++j)
    for (int i = 0; i < gw; ++i) {
      const double e = e0 + (i * step + 0.5) * gsd, n = n1 - (j * step + 0.5) * gsd;
      const geo::LatLon ll = geo::from_utm({e, n, zone, north});
      Eigen::Vector3d x = frame.forward({ll.lat_deg, ll.lon_deg, 0});
      const auto z = ground(x.x(), x.y());
      float u = NAN, v = NAN;
      if (z) {
        x.z() = *z;
        if (auto px = p.camera->project(r_cw * (x - p.pose.p_world)))
          u = static_cast<float>(px->x()), v = static_cast<float>(px->y());
      }
      cx.at<float>(j, i) = u, cy.at<float>(j, i) = v;
    }
  cv::Mat mx, my;
  // Grid node (i, j) sits at output pixel i*step: resize maps it so with an affine warp.
  const cv::Mat a = (cv::Mat_<double>(2, 3) << 1.0 / step, 0, 0, 0, 1.0 / step, 0);
  cv::warpAffine(cx, mx, a, {w, h}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  cv::warpAffine(cy, my, a, {w, h}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  cv::Mat ortho, mask;
  cv::remap(image, ortho, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(cv::Mat(image.size(), CV_8U, cv::Scalar(255)), mask, mx, my, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (std::isnan(mx.at<float>(y, x)) || std::isnan(my.at<float>(y, x))) mask.at<uchar>(y, x) = 0;
  GeoRaster r(ortho, mask, {e0, gsd, 0, n1, 0, -gsd}, crs_wkt_from_epsg(geo::utm_epsg(zone, north)));
  r.save_geotiff(file);
  return true;
}

void write_summary_json(const fs::path& file, const GeorefSummary& s) {
  std::map<std::string, int> reasons;
  for (const auto& r : s.results)
    if (!r.dropped.empty()) ++reasons[r.dropped.substr(0, r.dropped.find(':'))];
  std::ofstream out(file);
  out << "{\n  \"photos\": " << s.photos << ",\n  \"positioned\": " << s.positioned << ",\n  \"kept\": " << s.kept
      << ",\n  \"geotagged\": " << s.geotagged << ",\n  \"orthophotos\": " << s.orthos
      << ",\n  \"clock_offset_s\": " << format_number(s.clock_offset_s)
      << ",\n  \"clock_offset_estimated\": " << (s.clock_estimated ? "true" : "false");
  if (s.clock_estimated) out << ",\n  \"clock_median_distance_m\": " << format_number(s.clock_median_distance_m);
  out << ",\n  \"dropped\": {";
  bool first = true;
  for (const auto& [k, n] : reasons) out << (first ? "" : ", ") << "\"" << json_escape(k) << "\": " << n, first = false;
  out << "}\n}\n";
}

}  // namespace

std::string GeorefSummary::table() const {
  std::ostringstream s;
  s << "photo                 kept  blur    height_m  area_m2   reason\n";
  for (const auto& r : results) {
    std::string name = r.name;
    if (name.size() < 20) name.resize(20, ' ');
    s << name << "  " << (r.dropped.empty() ? "yes " : "no  ") << "  " << std::setw(6) << fixed(r.blur, 3) << "  "
      << std::setw(8) << fixed(r.height_m, 1) << "  " << std::setw(8) << fixed(r.footprint_area_m2, 0) << "  "
      << (r.dropped.empty() ? r.notes : r.dropped) << "\n";
  }
  s << photos << " photos: " << positioned << " positioned, " << kept << " kept, " << geotagged << " geotagged, "
    << orthos << " orthophotos";
  if (clock_estimated)
    s << "; camera clock offset " << fixed(clock_offset_s, 3) << " s (median distance "
      << fixed(clock_median_distance_m, 2) << " m)";
  s << "\n";
  return s.str();
}

namespace {

const char* const kProducts[] = {"geo.txt", "cameras.csv", "footprints.geojson", "summary.json", "images", "ortho"};

// An empty or new folder, or one a previous run wrote (it has summary.json): its products are
// removed (replace_output, once every input is read) so that none of a previous selection
// survives. Anything else is refused before any work is done, and so is the photo folder itself.
void check_output(const fs::path& out, const fs::path& photos) {
  std::error_code ec;
  if (fs::exists(out) && !fs::is_directory(out))
    throw Error("output '" + out.string() + "' is a file; [output] path must be a folder");
  if (fs::exists(out) && fs::equivalent(out, photos, ec))
    throw Error("[output] path is the photo folder '" + photos.string() + "'; choose another folder");
  if (fs::exists(out) && !fs::is_empty(out) && !fs::exists(out / "summary.json"))
    throw Error("output folder '" + out.string() +
                "' holds other files; choose an empty or new folder (a folder of a previous georef run, with its "
                "summary.json, is replaced)");
}

void replace_output(const fs::path& out) {
  std::error_code ec;
  for (const char* p : kProducts) fs::remove_all(out / p, ec);
  fs::create_directories(out);
}

}  // namespace

GeorefSummary run_georef(const GeorefOptions& o, const std::function<void(int, int, const std::string&)>& progress) {
  check_output(o.output.path, o.photos.path);
  PlacedPhotos placed = place_photos(o, progress);
  // Every input that can fail the whole job is read: only now is a previous run's output replaced.
  replace_output(o.output.path);
  std::vector<PlacedPhoto>& photos = placed.photos;
  const geo::LocalEnu& frame = placed.frame;
  const GroundHeight& ground = placed.ground;
  const int total = static_cast<int>(photos.size());
  GeorefSummary summary;
  summary.folder = o.output.path;
  summary.positioned = placed.positioned;
  summary.clock_estimated = placed.clock_estimated;
  summary.clock_offset_s = placed.clock_offset_s;
  summary.clock_median_distance_m = placed.clock_median_distance_m;

  // Products.
  const fs::path out = o.output.path;
  write_geo_txt(out / "geo.txt", photos, o.track);
  write_cameras_csv(out / "cameras.csv", photos);
  write_footprints(out / "footprints.geojson", photos, frame);
  int zone = 0;
  bool north = true;
  for (const PlacedPhoto& p : photos)
    if (p.r.positioned) {
      zone = geo::utm_zone({p.r.lat_deg, p.r.lon_deg});
      north = p.r.lat_deg >= 0;
      break;
    }
  if (o.output.geotag) fs::create_directories(out / "images");
  if (o.output.ortho) fs::create_directories(out / "ortho");
  for (std::size_t i = 0; i < photos.size(); ++i) {
    PlacedPhoto& p = photos[i];
    if (progress) progress(static_cast<int>(i), total, "writing products");
    if (!p.r.dropped.empty() || !p.r.positioned) continue;
    ++summary.kept;
    if (o.output.geotag) {
      write_geotagged_copy(p.file, out / "images" / p.file.filename(),
                           GeoTag{p.r.lat_deg, p.r.lon_deg, p.r.alt_m, p.r.yaw_deg});
      ++summary.geotagged;
    }
    if (o.output.ortho && p.footprint.valid && std::isfinite(p.r.height_m) &&
        write_ortho(out / "ortho" / (p.file.stem().string() + ".tif"), p, cv::imread(p.file.string(), cv::IMREAD_COLOR),
                    ground, frame, zone, north, o.output))
      ++summary.orthos;
  }
  if (progress) progress(total, total, "writing products");
  summary.photos = total;
  for (const PlacedPhoto& p : photos) summary.results.push_back(p.r);
  write_summary_json(out / "summary.json", summary);
  return summary;
}

}  // namespace skyfix
