// Placing a folder of photos in the world: each exposure's camera centre and attitude, from a
// GNSS track or the photo's own EXIF GPS and XMP angles, the lever arm applied, the stated yaw
// checked against the image content, the footprint on the ground, and the selection by blur,
// flying height and overlap. Both products of a photo folder start here: the georef job
// (georef_job.h: geo.txt, orthophotos, geotagged copies) and the reference views of a mapping
// flight (estimators/localization/reference_views.h).
//
//   PlacedPhotos f = place_photos(options, progress);
//   for (const PlacedPhoto& p : f.photos)
//     if (p.kept()) ... p.pose, p.camera, p.footprint, p.r.lat_deg ...
//
// A photo that cannot be placed is kept in the list with the reason in `r.dropped`; only a job
// that can do nothing at all (no photos, an unreadable track, no ground height) throws.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/georef/footprint.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/sensors/io/photo_metadata.h"

namespace skyfix {

struct PlacedPhoto {
  std::filesystem::path file;
  PhotoMetadata meta;
  cv::Size size;
  std::shared_ptr<const CameraModel> camera;
  std::optional<Timestamp> utc;
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();
  Eigen::Vector3d antenna = Eigen::Vector3d::Zero(), vel = Eigen::Vector3d::Zero();
  bool have_vel = false;
  CameraPose pose;  // the camera centre is the antenna plus the lever arm, see place()
  Footprint footprint;
  GeorefPhotoResult r;

  bool kept() const { return r.positioned && r.dropped.empty(); }
  // The camera centre from the antenna, the body attitude and the lever arm, and its WGS84
  // position in the result.
  void place(const Eigen::Vector3d& lever, const geo::LocalEnu& frame);
};

struct PlacedPhotos {
  std::vector<PlacedPhoto> photos;  // in file-name order (capture order for camera names)
  geo::LocalEnu frame;              // the local ENU frame of every pose
  GroundHeight ground;              // world z of the ground under (east, north)
  int positioned = 0;
  bool clock_estimated = false;
  double clock_offset_s = 0, clock_median_distance_m = 0;
};

// A `skyfix simulate` dataset folder as photos.path (it has manifest.toml): its frames/, with
// frames.csv as the capture times, truth.csv as the track (survey-grade: the truth, with
// attitude), rig.toml's camera, the body attitude and the world's ground height, each unless
// `o` sets it. Any other folder: `o` unchanged.
GeorefOptions resolve_dataset_photos(GeorefOptions o);

// Reads, places, checks and selects every photo of `o.photos.path` (sections photos, track,
// camera, ground, selection of GeorefOptions; the output section is not used), after
// resolve_dataset_photos.
// `progress(done, total, stage)` per photo and stage.
PlacedPhotos place_photos(const GeorefOptions& o,
                          const std::function<void(int, int, const std::string&)>& progress = nullptr);

}  // namespace skyfix
