// Map-localization queries: frames cut from a map raster at a random place, heading and
// scale, with a small tilt and photometric change, each with its exact ground truth.
//
//   QueryOptions o;                       // 256 x 256, yaw 0-360, scale 0.8-1.25 (naip-nd protocol)
//   std::vector<QueryFrame> q = make_queries(raster, o);
//   q[0].image; q[0].truth_px;            // map pixel under the frame centre
//
// This is the cross-year protocol of ../shared/data/naip-nd/README.md: the frame is the map
// seen through a similarity (centre, yaw, scale), its corners jittered as a tilt of up to
// `tilt_deg` would move them, then gain, bias, gamma, noise and (on some frames) blur.
// Render from one year's raster and localize against another's to test seasonal change.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::sim {

struct QueryOptions {
  int count = 100;
  int size_px = 256;                       // square frames
  double scale_min = 0.8, scale_max = 1.25;  // map pixels per frame pixel
  double yaw_min_deg = 0, yaw_max_deg = 360;
  double tilt_deg = 4;                     // corner jitter, as a tilt of up to this would move them
  double edge_margin = 0.6;                // centre kept this many frame radii from the map edge
  double gain_jitter = 0.2, bias_jitter = 0.06, gamma_jitter = 0.15;
  double noise_sigma = 0.012;              // intensity units (0..1)
  double blur_fraction = 0.5;              // frames given a mild blur
  int seed = 1;
  static void declare(Schema<QueryOptions>& s);
};

struct QueryFrame {
  cv::Mat image;                          // BGR (or gray, as the map), size_px square
  cv::Matx33d frame_to_map;               // frame pixel -> map pixel (exact, tilt included)
  Eigen::Vector2d truth_px;               // map pixel under the frame centre
  geo::LatLon truth;                      // WGS84 of the frame centre
  geo::UtmCoord truth_utm;
  double heading_deg = 0;                 // compass bearing (true north) of the frame's "up"
  double scale = 1;                       // map pixels per frame pixel
};

// Throws Error when the map is too small for one frame at the largest scale.
std::vector<QueryFrame> make_queries(const GeoRaster& map, const QueryOptions& o);

// Writes the frames as NNNN.png and truth.csv (image, lat, lon, easting_m, northing_m,
// utm_zone, heading_deg, scale, map_x, map_y) into `dir` (created).
void write_queries(const std::vector<QueryFrame>& q, const std::filesystem::path& dir);

}  // namespace skyfix::sim
