// Direct georeferencing of a photo folder: every photo's exposure placed on a GNSS track (or
// its own EXIF GPS), the lever arm applied, the photos selected by blur, flying height and
// overlap, and the products a photogrammetry job takes written into one folder.
//
//   Diagnostics d;
//   GeorefOptions o = load_georef(config, {"photos.path=/data/images"}, d);
//   GeorefSummary s = run_georef(o, progress);
//
// Output folder:
//   geo.txt            OpenDroneMap image geolocation file (EPSG:4326: lon lat alt yaw pitch roll
//                      [horizontal and vertical accuracy]), kept photos only; the angles are the
//                      gimbal head's when the camera is pointed by gimbal angles, else the vehicle's
//   cameras.csv        every photo: time, camera position, angles (and whose, and where the
//                      heading came from), height above the
//                      ground, blur, footprint area, kept or the reason it was dropped
//   footprints.geojson one Polygon per photo with a footprint (WGS84), properties name, kept,
//                      area_m2, blur
//   images/            copies of the kept photos with the computed position in their EXIF GPS
//                      (the originals are never written)
//   ortho/NAME.tif     per kept photo, the image orthorectified onto the ground (flat or DEM) in
//                      the UTM zone of the photos, with an alpha band
//   summary.json       counts, the clock offset, the drop reasons
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <limits>
#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct GeorefPhotoOptions {
  std::filesystem::path path;
  std::vector<std::string> extensions = {".jpg", ".jpeg", ".tif", ".tiff", ".png"};
  double clock_offset_s = 0;           // UTC = EXIF time + this
  bool estimate_clock_offset = false;  // find it from the photos' EXIF GPS against the track
  double clock_search_s = 86400;
  std::filesystem::path times;  // CSV of image name -> capture time, for photos without EXIF times
  static void declare(Schema<GeorefPhotoOptions>& s);
};

struct GeorefTrackOptions {
  std::filesystem::path path;  // empty: the photos' own EXIF GPS
  std::string interpolation = "hermite";
  double max_gap_s = 2.0;
  std::string time_column, lat_column, lon_column, alt_column;
  double horizontal_accuracy_m = 0, vertical_accuracy_m = 0;  // for geo.txt; 0: not written
  static void declare(Schema<GeorefTrackOptions>& s);
};

struct GeorefCameraOptions {
  std::filesystem::path rig;                    // rig TOML with [camera.NAME]; empty: intrinsics from EXIF
  std::string name;                             // the rig's camera (empty: its only one)
  double focal_px = 0;                          // > 0: overrides the EXIF focal length
  std::vector<double> lever_arm_m = {0, 0, 0};  // antenna -> camera, body FRD
  std::string attitude = "auto";                // auto | gimbal | body | nadir
  double yaw_check_deg = 60;                    // image content against the stated yaw (0: off)
  static void declare(Schema<GeorefCameraOptions>& s);
};

struct GeorefGroundOptions {
  double height_m = std::numeric_limits<double>::quiet_NaN();  // flat ground, ellipsoidal
  std::filesystem::path dem;  // the DEM (declare_dem_fields: its datum stated or given)
  std::string dem_datum = "auto";
  double dem_geoid_height_m = std::numeric_limits<double>::quiet_NaN();
  double dem_sigma_m = 5;
  std::string flying_height = "gnss";  // gnss | images (image_chain.h)
  static void declare(Schema<GeorefGroundOptions>& s);
};

struct GeorefSelectionOptions {
  bool blur = true;
  double max_blur = 0.35;
  bool height = true;
  double height_tolerance = 0.15;
  double max_vertical_speed_mps = 2.0;
  bool overlap = true;
  double target_overlap = 0.8;
  static void declare(Schema<GeorefSelectionOptions>& s);
};

struct GeorefOutputOptions {
  std::filesystem::path path = "out/georef";
  bool geotag = true;
  bool ortho = true;
  double ortho_gsd_m = 0;  // 0: each photo's own nadir ground sample distance
  int ortho_max_px = 4096;
  static void declare(Schema<GeorefOutputOptions>& s);
};

struct GeorefOptions {
  GeorefPhotoOptions photos;
  GeorefTrackOptions track;
  GeorefCameraOptions camera;
  GeorefGroundOptions ground;
  GeorefSelectionOptions selection;
  GeorefOutputOptions output;
};

// Reads a georef config (sections photos, track, camera, ground, selection, output); every
// problem goes to `diagnostics` with its file:line.
GeorefOptions load_georef(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                          Diagnostics& diagnostics);
std::vector<std::pair<std::string, std::vector<ParamSpec>>> georef_schema();

// The sections that place photos (photos, track, camera, ground, selection) of a sectioned
// config (load_sections), bound into `o` with their cross-checks: the georef job's and
// `skyfix db prepare`'s (reference_views.h). `placement_schema` lists those sections' keys.
void bind_placement_sections(const std::map<std::string, ParamMap>& all,
                             const std::map<std::string, SourceLocation>& where, GeorefOptions& o,
                             Diagnostics& diagnostics);
std::vector<std::pair<std::string, std::vector<ParamSpec>>> placement_schema();

struct GeorefPhotoResult {
  std::string name;
  std::string dropped;  // empty: kept
  bool positioned = false;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;  // aerospace Z-Y-X, yaw a compass heading, of:
  std::string angles;                               // "gimbal" (the head: pitch -90 = nadir) or "body"
  // Where the heading came from: "xmp flight yaw", "xmp gimbal yaw", "track attitude", "track
  // course", "images (yaw check with NAME)" (a photo without one of its own); empty: unknown,
  // north assumed. ", corrected by the images" when the yaw check turned it.
  std::string heading_from;
  double blur = std::numeric_limits<double>::quiet_NaN();
  double height_m = std::numeric_limits<double>::quiet_NaN();
  double footprint_area_m2 = std::numeric_limits<double>::quiet_NaN();
  double yaw_check_deg = std::numeric_limits<double>::quiet_NaN();  // image content against the stated yaw
  std::string notes;  // what was found or corrected without dropping the photo ("no footprint: ...")
};

struct GeorefSummary {
  std::filesystem::path folder;
  int photos = 0, kept = 0, positioned = 0, orthos = 0, geotagged = 0;
  bool clock_estimated = false;
  double clock_offset_s = 0, clock_median_distance_m = 0;
  std::vector<GeorefPhotoResult> results;
  std::string table() const;  // one line per photo, and the totals
};

// Runs the job; `progress(done, total, stage)` as photos are read and products written.
// Throws Error when nothing can be done (no photos, an unreadable track, no camera); a photo
// that cannot be used is reported in its row and the rest go on.
GeorefSummary run_georef(const GeorefOptions& options,
                         const std::function<void(int, int, const std::string&)>& progress = nullptr);

}  // namespace skyfix
