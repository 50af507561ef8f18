#include "skyfix/sensors/sim/world.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/sensors/sim/rng.h"

namespace skyfix::sim {

void WorldOptions::declare(Schema<WorldOptions>& s) {
  s.param("seed", &WorldOptions::seed).min(0).doc("names the world: the same seed gives the same raster");
  s.param("size_px", &WorldOptions::size_px).range(256, 16384).unit("px").doc("width and height of the raster");
  s.param("gsd_m", &WorldOptions::gsd_m).range(0.01, 10).unit("m").doc("ground size of one pixel");
  s.param("center_lat_deg", &WorldOptions::center_lat_deg).range(-80, 84).unit("deg").doc("latitude of the centre");
  s.param("center_lon_deg", &WorldOptions::center_lon_deg).range(-180, 180).unit("deg").doc("longitude of the centre");
  s.param("fields", &WorldOptions::fields).range(0, 10000).doc("number of field parcels");
  s.param("roads", &WorldOptions::roads).range(0, 1000).doc("number of roads");
  s.param("villages", &WorldOptions::villages).range(0, 1000).doc("number of clusters of buildings");
  s.param("lakes", &WorldOptions::lakes).range(0, 100).doc("number of lakes");
  s.param("trees", &WorldOptions::trees).range(0, 1000000).doc("number of tree crowns");
  s.param("clutter_per_m2", &WorldOptions::clutter_per_m2)
      .range(0, 1000)
      .unit("1/m^2")
      .doc("small stones, leaves and tufts (3-30 cm) per square metre, for flights a few metres up, where "
           "parcels, roads and trees are larger than the camera's view; 0: none (use a gsd_m of 2 cm or less)");
}

namespace {

cv::Scalar jitter(Rng& r, cv::Scalar c, double amount) {
  return cv::Scalar(std::clamp(c[0] + r.uniform(-amount, amount), 0.0, 255.0),
                    std::clamp(c[1] + r.uniform(-amount, amount), 0.0, 255.0),
                    std::clamp(c[2] + r.uniform(-amount, amount), 0.0, 255.0));
}

// Multi-octave value noise in [-1, 1], as a float image of `size`.
cv::Mat value_noise(Rng& r, int size, int octaves, int base_cells) {
  cv::Mat acc(size, size, CV_32F, cv::Scalar(0));
  double amp = 1, total = 0;
  int cells = base_cells;
  for (int o = 0; o < octaves; ++o) {
    cv::Mat grid(cells + 1, cells + 1, CV_32F);
    for (int y = 0; y <= cells; ++y)
      for (int x = 0; x <= cells; ++x) grid.at<float>(y, x) = static_cast<float>(r.uniform(-1, 1));
    cv::Mat up;
    cv::resize(grid, up, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
    acc += up * amp;
    total += amp;
    amp *= 0.55;
    cells *= 2;
  }
  return acc / total;
}

const cv::Scalar kCrops[] = {{60, 140, 90},  {40, 120, 150}, {90, 170, 200}, {50, 90, 60},
                             {80, 150, 110}, {100, 130, 160}, {70, 110, 130}, {120, 180, 210}};  // BGR

}  // namespace

GeoRaster generate_world(const WorldOptions& o) {
  Rng rng(static_cast<std::uint64_t>(o.seed));
  const int n = o.size_px;
  const double px_per_m = 1.0 / o.gsd_m;
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(70, 120, 95));  // meadow

  // Field parcels: rotated rectangles with crop rows.
  Rng rf = rng.fork(1);
  for (int i = 0; i < o.fields; ++i) {
    const cv::Point2f c(static_cast<float>(rf.uniform(0, n)), static_cast<float>(rf.uniform(0, n)));
    const cv::Size2f sz(static_cast<float>(rf.uniform(60, 260) * px_per_m), static_cast<float>(rf.uniform(50, 200) * px_per_m));
    const float angle = static_cast<float>(rf.uniform(0, 180));
    cv::Point2f corners[4];
    cv::RotatedRect(c, sz, angle).points(corners);
    std::vector<cv::Point> poly(corners, corners + 4);
    const cv::Scalar base = jitter(rf, kCrops[rf.integer(0, 7)], 18);
    cv::fillConvexPoly(img, poly, base, cv::LINE_AA);
    // Rows: lines across the parcel, a little darker, spacing 2-6 m.
    const double spacing = rf.uniform(2, 6) * px_per_m;
    const double a = angle * M_PI / 180 + (rf.uniform() < 0.5 ? 0 : M_PI / 2);
    const cv::Point2d dir(std::cos(a), std::sin(a)), nrm(-std::sin(a), std::cos(a));
    // The parcel's mask over its bounding box only (a mask of the whole world per parcel
    // costs n^2 bytes each: 268 MB at 16384 px); the same pixels, shifted by the box.
    const cv::Rect box = cv::boundingRect(poly) & cv::Rect(0, 0, n, n);
    if (box.empty()) continue;
    cv::Mat mask(box.size(), CV_8U, cv::Scalar(0));
    std::vector<cv::Point> in_box;
    for (const cv::Point& p : poly) in_box.push_back(p - box.tl());
    cv::fillConvexPoly(mask, in_box, cv::Scalar(255));
    cv::Mat rows(box.size(), CV_8UC3);
    img(box).copyTo(rows);
    const double half = std::max(sz.width, sz.height);
    for (double k = -half; k <= half; k += spacing) {
      const cv::Point2d p0 = cv::Point2d(c) + nrm * k - dir * half - cv::Point2d(box.tl());
      const cv::Point2d p1 = cv::Point2d(c) + nrm * k + dir * half - cv::Point2d(box.tl());
      cv::line(rows, p0, p1, base * 0.8, std::max(1, static_cast<int>(spacing / 3)), cv::LINE_AA);
    }
    rows.copyTo(img(box), mask);
  }

  // Lakes: smooth blobs.
  Rng rl = rng.fork(2);
  for (int i = 0; i < o.lakes; ++i) {
    const cv::Point c(rl.integer(0, n - 1), rl.integer(0, n - 1));
    std::vector<cv::Point> poly;
    const double r0 = rl.uniform(40, 120) * px_per_m;
    for (int k = 0; k < 24; ++k) {
      const double a = 2 * M_PI * k / 24, r = r0 * rl.uniform(0.7, 1.3);
      poly.emplace_back(c.x + static_cast<int>(r * std::cos(a)), c.y + static_cast<int>(r * std::sin(a)));
    }
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(110, 80, 40), cv::LINE_AA);
    cv::polylines(img, std::vector<std::vector<cv::Point>>{poly}, true, cv::Scalar(60, 100, 70), 4, cv::LINE_AA);
  }

  // Roads: long polylines with a centre marking, and dirt paths.
  Rng rr = rng.fork(3);
  for (int i = 0; i < o.roads; ++i) {
    std::vector<cv::Point> pts;
    cv::Point2d p(rr.uniform(0, n), rr.uniform(0, n));
    double heading = rr.uniform(0, 2 * M_PI);
    for (int k = 0; k < 40; ++k) {
      pts.emplace_back(p);
      heading += rr.uniform(-0.25, 0.25);
      p += cv::Point2d(std::cos(heading), std::sin(heading)) * (60 * px_per_m);
    }
    const int width = std::max(3, static_cast<int>(7 * px_per_m));
    cv::polylines(img, pts, false, cv::Scalar(95, 95, 100), width, cv::LINE_AA);
    for (std::size_t k = 0; k + 1 < pts.size(); ++k)
      if (k % 2 == 0) cv::line(img, pts[k], (pts[k] + pts[k + 1]) / 2, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  for (int i = 0; i < o.roads * 3; ++i) {
    const cv::Point a(rr.integer(0, n - 1), rr.integer(0, n - 1));
    const cv::Point b(a.x + rr.integer(-600, 600), a.y + rr.integer(-600, 600));
    cv::line(img, a, b, cv::Scalar(120, 150, 170), std::max(2, static_cast<int>(3 * px_per_m)), cv::LINE_AA);
  }

  // Villages: blocks of buildings with shadows and ridged roofs.
  Rng rv = rng.fork(4);
  for (int v = 0; v < o.villages; ++v) {
    const cv::Point2d c(rv.uniform(0.1 * n, 0.9 * n), rv.uniform(0.1 * n, 0.9 * n));
    const int count = rv.integer(20, 60);
    for (int b = 0; b < count; ++b) {
      const cv::Point2f p(static_cast<float>(c.x + rv.normal(0, 90 * px_per_m)),
                          static_cast<float>(c.y + rv.normal(0, 90 * px_per_m)));
      const cv::Size2f sz(static_cast<float>(rv.uniform(8, 25) * px_per_m), static_cast<float>(rv.uniform(8, 18) * px_per_m));
      const float angle = static_cast<float>(rv.uniform(0, 180));
      cv::Point2f q[4];
      cv::RotatedRect(p + cv::Point2f(static_cast<float>(3 * px_per_m), static_cast<float>(3 * px_per_m)), sz, angle).points(q);
      cv::fillConvexPoly(img, std::vector<cv::Point>(q, q + 4), cv::Scalar(30, 40, 35), cv::LINE_AA);  // shadow
      cv::RotatedRect(p, sz, angle).points(q);
      const cv::Scalar roof = rv.uniform() < 0.6 ? jitter(rv, {50, 70, 170}, 30) : jitter(rv, {150, 150, 150}, 40);
      cv::fillConvexPoly(img, std::vector<cv::Point>(q, q + 4), roof, cv::LINE_AA);
      cv::line(img, (q[0] + q[1]) / 2, (q[2] + q[3]) / 2, roof * 0.7, 1, cv::LINE_AA);  // ridge
    }
  }

  // Trees: crowns with a lit side.
  Rng rt = rng.fork(5);
  for (int i = 0; i < o.trees; ++i) {
    const cv::Point c(rt.integer(0, n - 1), rt.integer(0, n - 1));
    const int r = std::max(1, static_cast<int>(rt.uniform(1.5, 5) * px_per_m));
    cv::circle(img, c + cv::Point(r / 2, r / 2), r, cv::Scalar(25, 45, 30), -1, cv::LINE_AA);
    cv::circle(img, c, r, jitter(rt, {40, 95, 55}, 15), -1, cv::LINE_AA);
    cv::circle(img, c - cv::Point(r / 3, r / 3), std::max(1, r / 2), jitter(rt, {70, 140, 90}, 15), -1, cv::LINE_AA);
  }

  // Ground clutter: small ellipses, lighter or darker than the ground, with a shadow.
  Rng rc = rng.fork(7);
  const double area_m2 = double(n) * n * o.gsd_m * o.gsd_m;
  const long clutter = std::lround(o.clutter_per_m2 * area_m2);
  for (long i = 0; i < clutter; ++i) {
    const cv::Point2f c(static_cast<float>(rc.uniform(0, n)), static_cast<float>(rc.uniform(0, n)));
    const double len = rc.uniform(0.03, 0.3) * px_per_m;
    const cv::Size2f sz(static_cast<float>(len), static_cast<float>(len * rc.uniform(0.3, 1.0)));
    const float angle = static_cast<float>(rc.uniform(0, 180));
    const cv::Vec3b under = img.at<cv::Vec3b>(std::min(n - 1, int(c.y)), std::min(n - 1, int(c.x)));
    const double k = rc.uniform() < 0.5 ? rc.uniform(0.35, 0.7) : rc.uniform(1.3, 1.9);
    const cv::Scalar colour = jitter(rc, cv::Scalar(under[0] * k, under[1] * k, under[2] * k), 12);
    const float shift = static_cast<float>(std::max(1.0, 0.15 * len));
    cv::ellipse(img, cv::RotatedRect(c + cv::Point2f(shift, shift), sz, angle), cv::Scalar(under) * 0.5, -1,
                cv::LINE_AA);
    cv::ellipse(img, cv::RotatedRect(c, sz, angle), colour, -1, cv::LINE_AA);
  }

  // Texture at every scale: multi-octave brightness noise and fine grain.
  Rng rn = rng.fork(6);
  cv::Mat noise = value_noise(rn, n, 6, 8);
  cv::Mat fimg;
  img.convertTo(fimg, CV_32FC3);
  std::vector<cv::Mat> ch;
  cv::split(fimg, ch);
  for (auto& c : ch) c = c.mul(1.0 + 0.22 * noise);
  cv::merge(ch, fimg);
  cv::Mat grain(n, n, CV_32FC3);
  cv::RNG cvrng(static_cast<std::uint64_t>(o.seed) * 7919 + 17);
  cvrng.fill(grain, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(5));
  fimg += grain;
  fimg.convertTo(img, CV_8UC3);

  // Georeference: UTM of the centre's zone, north-up, centred on (lat, lon).
  const geo::UtmCoord c = geo::to_utm({o.center_lat_deg, o.center_lon_deg});
  const double half = n * o.gsd_m / 2;
  const GeoRaster::GeoTransform gt{c.easting_m - half, o.gsd_m, 0, c.northing_m + half, 0, -o.gsd_m};
  return GeoRaster(img, {}, gt, crs_wkt_from_epsg(geo::utm_epsg(c.zone, c.north)));
}

}  // namespace skyfix::sim
