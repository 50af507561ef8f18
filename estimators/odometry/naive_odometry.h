// The naive OpenCV odometry script, kept as the reference that homography_odometry is compared
// with on the same frames and matches (method = "naive"; docs/fusion.md):
//   findHomography(RANSAC) on the raw pixels of a frame pair -> where the current frame's
//   principal point was in the previous frame -> that pixel offset x height / f -> turned to
//   east/north by the previous frame's compass heading (image up).
// No de-rotation (roll and pitch are ignored), one height, no covariance of its own. A failed
// pair reuses the last step (what such scripts do through turns).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "skyfix/core/msg/estimates.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

// One frame pair. `heading_deg`: compass heading of image up at the previous frame;
// `height_m`: above ground. The covariance is a nominal (10 % of the step)^2 per axis.
msg::Displacement naive_displacement(const std::vector<cv::Point2f>& previous, const std::vector<cv::Point2f>& current,
                                     const CameraModel& camera, double heading_deg, double height_m, double ransac_px,
                                     int min_inliers);

}  // namespace skyfix
