#include "skyfix/sensors/sim/query_frames.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/sim/rng.h"

namespace skyfix::sim {

void QueryOptions::declare(Schema<QueryOptions>& s) {
  s.param("count", &QueryOptions::count).range(1, 100000).doc("frames to make");
  s.param("size_px", &QueryOptions::size_px).range(32, 4096).unit("px").doc("width and height of each frame");
  s.param("scale_min", &QueryOptions::scale_min).range(0.05, 20).doc("smallest map pixels per frame pixel");
  s.param("scale_max", &QueryOptions::scale_max).range(0.05, 20).doc("largest map pixels per frame pixel");
  s.param("yaw_min_deg", &QueryOptions::yaw_min_deg).range(-360, 360).unit("deg").doc("smallest heading");
  s.param("yaw_max_deg", &QueryOptions::yaw_max_deg).range(-360, 720).unit("deg").doc("largest heading");
  s.param("tilt_deg", &QueryOptions::tilt_deg).range(0, 30).unit("deg").doc("tilt the corner jitter stands for");
  s.param("edge_margin", &QueryOptions::edge_margin).range(0, 2).doc("centre margin from the map edge, frame radii");
  s.param("gain_jitter", &QueryOptions::gain_jitter).range(0, 1).doc("gain drawn from 1 +- this");
  s.param("bias_jitter", &QueryOptions::bias_jitter).range(0, 1).doc("bias drawn from +- this (intensity 0..1)");
  s.param("gamma_jitter", &QueryOptions::gamma_jitter).range(0, 1).doc("gamma drawn from 1 +- this");
  s.param("noise_sigma", &QueryOptions::noise_sigma).range(0, 1).doc("Gaussian noise (intensity 0..1)");
  s.param("blur_fraction", &QueryOptions::blur_fraction).range(0, 1).doc("share of frames given a mild blur");
  s.param("seed", &QueryOptions::seed).min(0).doc("names the set: the same seed gives the same frames");
}

namespace {

cv::Point2d apply(const cv::Matx33d& H, cv::Point2d p) {
  const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
  return {v[0] / v[2], v[1] / v[2]};
}

void photometry(cv::Mat& img, Rng& r, const QueryOptions& o) {
  const double gain = 1 + r.uniform(-o.gain_jitter, o.gain_jitter);
  const double bias = r.uniform(-o.bias_jitter, o.bias_jitter);
  const double gamma = 1 + r.uniform(-o.gamma_jitter, o.gamma_jitter);
  const bool blur = r.uniform() < o.blur_fraction;
  cv::Mat f;
  img.convertTo(f, CV_32F, 1.0 / 255);
  cv::pow(cv::max(f, 0), gamma, f);
  f.convertTo(f, -1, gain, bias);
  if (o.noise_sigma > 0) {
    cv::Mat n(f.size(), f.type());
    // Noise from our own generator, so the set is the same on every platform.
    auto* p = n.ptr<float>();
    for (std::size_t i = 0; i < n.total() * n.channels(); ++i) p[i] = static_cast<float>(r.normal(0, o.noise_sigma));
    f += n;
  }
  if (blur) cv::GaussianBlur(f, f, cv::Size(0, 0), 0.8);
  f.convertTo(img, CV_8U, 255);
}

}  // namespace

std::vector<QueryFrame> make_queries(const GeoRaster& map, const QueryOptions& o) {
  if (o.scale_min > o.scale_max) throw Error("queries: scale_min is larger than scale_max");
  const double half = 0.5 * o.size_px;
  const double radius = half * o.scale_max * std::sqrt(2.0);  // largest frame's half-diagonal, map px
  const double margin = o.edge_margin * radius;
  if (map.width() < 2 * margin + 1 || map.height() < 2 * margin + 1)
    throw Error("queries: the map (" + std::to_string(map.width()) + "x" + std::to_string(map.height()) +
                " px) is too small for " + std::to_string(o.size_px) + " px frames at scale " +
                std::to_string(o.scale_max) + "; lower size_px or scale_max");

  Rng rng(static_cast<std::uint64_t>(o.seed) * 7919 + 17);
  std::vector<QueryFrame> out;
  out.reserve(o.count);
  const cv::Point2d fc(half - 0.5, half - 0.5);  // frame centre in pixel-centre coordinates
  const double jitter = half * std::tan(o.tilt_deg * M_PI / 180) * 0.5;
  for (int i = 0; i < o.count; ++i) {
    QueryFrame q;
    const double cx = rng.uniform(margin, map.width() - 1 - margin);
    const double cy = rng.uniform(margin, map.height() - 1 - margin);
    q.heading_deg = geo::wrap_360(rng.uniform(o.yaw_min_deg, o.yaw_max_deg));
    q.scale = rng.uniform(o.scale_min, o.scale_max);
    const double t = q.heading_deg * M_PI / 180, c = std::cos(t) * q.scale, s = std::sin(t) * q.scale;
    // Map y points south, so a clockwise heading is a clockwise rotation in pixels.
    const cv::Matx33d M(c, -s, cx - (c * fc.x - s * fc.y), s, c, cy - (s * fc.x + c * fc.y), 0, 0, 1);
    const cv::Point2f fcorn[4] = {{-0.5f, -0.5f},
                                  {float(o.size_px) - 0.5f, -0.5f},
                                  {float(o.size_px) - 0.5f, float(o.size_px) - 0.5f},
                                  {-0.5f, float(o.size_px) - 0.5f}};
    cv::Point2f mcorn[4];
    for (int k = 0; k < 4; ++k) {
      const cv::Point2d m = apply(M, fcorn[k]);
      mcorn[k] = cv::Point2f(float(m.x + rng.uniform(-jitter, jitter) * q.scale),
                             float(m.y + rng.uniform(-jitter, jitter) * q.scale));
    }
    q.frame_to_map = cv::getPerspectiveTransform(fcorn, mcorn);
    cv::warpPerspective(map.image(), q.image, q.frame_to_map, cv::Size(o.size_px, o.size_px),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT);
    photometry(q.image, rng, o);
    const cv::Point2d tp = apply(q.frame_to_map, fc);
    q.truth_px = {tp.x, tp.y};
    q.truth = map.pixel_to_latlon(q.truth_px);
    q.truth_utm = map.pixel_to_utm(q.truth_px);
    // The true bearing of the frame's up direction (the map's rows need not run east-west).
    const cv::Point2d up = apply(q.frame_to_map, fc + cv::Point2d(0, -2));
    const geo::LatLon a = q.truth, b = map.pixel_to_latlon({up.x, up.y});
    const double de = (b.lon_deg - a.lon_deg) * std::cos(a.lat_deg * M_PI / 180), dn = b.lat_deg - a.lat_deg;
    q.heading_deg = geo::wrap_360(std::atan2(de, dn) * 180 / M_PI);
    out.push_back(std::move(q));
  }
  return out;
}

void write_queries(const std::vector<QueryFrame>& q, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream csv(dir / "truth.csv");
  if (!csv) throw Error("queries: cannot write " + (dir / "truth.csv").string());
  csv << "image,lat,lon,easting_m,northing_m,utm_zone,heading_deg,scale,map_x,map_y\n" << std::setprecision(12);
  for (std::size_t i = 0; i < q.size(); ++i) {
    std::ostringstream name;
    name << std::setw(4) << std::setfill('0') << i << ".png";
    if (!cv::imwrite((dir / name.str()).string(), q[i].image))
      throw Error("queries: cannot write " + (dir / name.str()).string());
    csv << name.str() << ',' << q[i].truth.lat_deg << ',' << q[i].truth.lon_deg << ',' << q[i].truth_utm.easting_m
        << ',' << q[i].truth_utm.northing_m << ',' << q[i].truth_utm.zone << ',' << q[i].heading_deg << ','
        << q[i].scale << ',' << q[i].truth_px.x() << ',' << q[i].truth_px.y() << '\n';
  }
}

}  // namespace skyfix::sim
