// Checking a photo's stated yaw against its image content: where a neighbouring photo's
// ground point appears in this photo, against where the stated attitude puts it.
//
//   std::optional<YawFromImages> c = yaw_from_images(img_i, img_j, *camera_i, pose_i, nadir_j_world);
//   if (c && std::fabs(c->correction_deg) > 60) ... the stated yaw is off by about that much
//
// The ground point under camera j (`target_world`) projects into photo i, under i's stated
// pose, at pixel p. Matching the two photos (photo_pair.h: ORB, a RANSAC similarity) finds
// where j's image centre really is in photo i: m. The angle from p to m about i's principal
// point is the error of i's rotation about its optical axis: nothing of j's attitude enters,
// only its position. For a nadir camera that is the yaw error. DJI's XMP states
// brighton-beach's south-west line at yaw -132 degrees while its images face north-east as the
// other lines do: the check finds about 180 degrees there, and about 0 on the other lines.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>

#include "skyfix/estimators/georef/footprint.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct YawFromImages {
  double correction_deg = 0;  // rotate the camera about its optical axis by this (right-handed about +z)
  double predicted_px = 0;    // distance of p from the principal point
  int inliers = 0;
};

// nullopt when the photos do not match (too little overlap or texture: fewer than
// `min_inliers` RANSAC inliers) or the target projects within 20 px of the principal point
// (no direction to compare).
std::optional<YawFromImages> yaw_from_images(const cv::Mat& image_i, const cv::Mat& image_j,
                                             const CameraModel& camera_i, const CameraPose& pose_i,
                                             const Eigen::Vector3d& target_world, int min_inliers = 30);

// The pose rotated about the camera's optical axis by `deg`.
CameraPose rotate_about_optical_axis(const CameraPose& pose, double deg);

}  // namespace skyfix
