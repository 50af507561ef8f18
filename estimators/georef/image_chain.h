// The flying height and heading of a photo sequence from its images and its GNSS positions,
// for photos whose altitude is unusable and whose attitude is unknown (a consumer camera's
// built-in GPS, as on caliterra).
//
//   std::vector<ChainPhoto> in = ...;            // image, ENU position, focal length (px), attitude if known
//   ImageChain c = chain_photos_to_track(in);    // per photo: height above ground, heading
//
// Consecutive photos are matched (photo_pair.h: a homography each). Composed, they put the
// photos around each photo, up to `window` on either side in its unbroken run, in that photo's
// own pixel frame. One 2D similarity (Umeyama, least squares) takes their centres (or the
// points below them, when the attitude is known) there to their GNSS positions. Its scale
// (metres per pixel at the photo) times the focal length is the photo's height above the
// ground. Its heading is where its image up points.
//
// The window is local on purpose. Chained over a whole flight, a small bias in each pair's
// scale (from a tilted camera, say) adds up: on caliterra, one similarity over all 75 photos
// leaves 19 m of GNSS residual. Over a window of tens of metres the GNSS noise (several metres
// for a camera's GPS) still averages out. A window that spans less than `min_extent_m` widens
// until it does or its run ends. Without an attitude the camera is assumed to look straight
// down; the ground is assumed flat. A run is where no pair failed to match; a run of fewer
// than `min_photos` is not fitted.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace skyfix {

struct ChainPhoto {
  std::function<cv::Mat()> image;                // loads the photo (once, in order)
  Eigen::Vector2d en = Eigen::Vector2d::Zero();  // GNSS east, north of the camera (m, local ENU)
  double focal_px = 0;
  double cx = NAN, cy = NAN;  // principal point (NaN: the frame centre)
  // The camera's attitude (ENU <- camera: x right, y down, z forward), when it is known. Then
  // the point below the camera stands for each photo (a tilted camera's frame centre is
  // height x tan(tilt) away from it), and the photo's own window is rectified through it (as
  // pinhole rays: lens distortion left out), so that a tilted photo's pixels -> ground is a
  // similarity again. Without it: the frame centre, and a nadir camera assumed.
  std::optional<Eigen::Quaterniond> q_world_camera;
};

struct ChainedPhoto {
  bool ok = false;
  std::string why;            // when not ok
  double height_m = 0;        // above the ground
  double heading_deg = 0;     // compass, image up
  int fitted = 0;             // photos in its window
  double extent_m = 0;        // the window's GNSS extent (largest distance from its mean, x 2)
  double residual_rms_m = 0;  // GNSS positions against the fitted window
};

struct ImageChain {
  std::vector<ChainedPhoto> photos;  // one per input photo
  int runs = 0;                      // unbroken runs of matched photos
};

struct ImageChainOptions {
  int window = 8;            // photos on either side
  int min_inliers = 30;      // per matched pair
  int min_photos = 5;        // per run
  double min_extent_m = 30;  // of a window's GNSS positions
};

ImageChain chain_photos_to_track(const std::vector<ChainPhoto>& photos, const ImageChainOptions& o = {},
                                 const std::function<void(int, int)>& progress = nullptr);

}  // namespace skyfix
