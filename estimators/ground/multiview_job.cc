#include "skyfix/estimators/ground/multiview_job.h"

#include <Eigen/Eigenvalues>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <fstream>
#include <numeric>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"

namespace skyfix {
namespace {

std::string num(double v, int decimals = 4) { return std::isfinite(v) ? format_fixed(v, decimals) : "null"; }

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

// The vertical of a reconstruction without survey: the normal of the plane through the camera
// centres (cameras on the ground), on the side of the trajectory.
Eigen::Vector3d up_of(const MultiviewResult& r) {
  std::vector<Eigen::Vector3d> c;
  for (const auto& cam : r.cameras)
    if (cam.posed) c.push_back(cam.centre);
  if (c.size() < 3) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : c) mean += p;
  mean /= static_cast<double>(c.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& p : c) S += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  double side = 0;
  for (const auto& p : r.points) side += (p - mean).dot(n);
  return side < 0 ? Eigen::Vector3d(-n) : n;
}

}  // namespace

SyncTableError sync_table_error(const MultiviewCamera& c, const SyncEstimate& s, double table_alpha,
                                double table_beta) {
  SyncTableError e;
  int first = -1, last = -1;
  for (std::size_t k = 0; k < c.pixels.size(); ++k)
    if (std::isfinite(c.pixels[k].x())) {
      if (first < 0) first = static_cast<int>(k);
      last = static_cast<int>(k);
    }
  if (first < 0 || !s.ok) return e;
  auto at = [&](double j) {
    const double i = (j - s.beta) / s.alpha;  // the reference frame this camera's frame j is, by the estimate
    return j - (table_alpha * i + table_beta);
  };
  const double j0 = c.first_frame + first, j1 = c.first_frame + last;
  e.middle = at(0.5 * (j0 + j1));
  e.max = std::max(std::abs(at(j0)), std::abs(at(j1)));
  return e;
}

MultiviewJobResult run_multiview_job(const MultiviewDataset& d, const MultiviewJobOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  MultiviewJobResult out;
  MultiviewOptions ro = o.reconstruction;
  if (o.surveyed == "on" && d.surveyed_centres.empty())
    throw Error(d.dir.string() + ": surveyed = \"on\" but the data set has no camera-locations/campos.txt");
  out.surveyed = o.surveyed != "off" && !d.surveyed_centres.empty();
  ro.surveyed_centres = out.surveyed ? d.surveyed_centres : std::vector<Eigen::Vector3d>{};
  if (!o.reference.empty()) {
    ro.reference = -1;
    for (std::size_t c = 0; c < d.cameras.size(); ++c)
      if (d.cameras[c].id == o.reference) ro.reference = static_cast<int>(c);
    if (ro.reference < 0)
      throw Error("reference camera '" + o.reference + "' is not in " + d.dir.string() + "/cameras.txt");
  }
  std::vector<MultiviewView> views;
  for (const auto& c : d.cameras) views.push_back({c.id, c.camera, c.fps, c.first_frame, c.pixels});
  out.reconstruction = reconstruct_multiview(views, ro);
  const MultiviewResult& r = out.reconstruction;
  out.points = r.points;
  out.surveyed_error_m.assign(d.cameras.size(), NAN);
  if (o.align && !d.reference_track.empty()) {
    // Surveyed: the survey's z is up (campos.txt is a levelled local grid). Else the cameras' plane.
    const Eigen::Vector3d up = r.metric ? Eigen::Vector3d::UnitZ() : up_of(r);
    CurveAlignmentOptions ao;
    if (r.metric) ao.min_scale = 0.5, ao.max_scale = 2;  // metres already: the alignment hardly scales
    if (up.norm() > 0) {
      out.alignment = align_to_curve(r.points, d.reference_track, up, ao);
      out.aligned = out.alignment.ok;
      if (!out.alignment.ok) out.refused = "alignment to the reference track refused: " + out.alignment.why;
    } else {
      out.refused = "alignment to the reference track refused: fewer than three cameras posed, so no vertical";
    }
    if (out.aligned && !d.reference_times_s.empty()) {
      out.timed = align_in_time(r.points, r.times_s, d.reference_track, d.reference_times_s, out.alignment, ao);
      if (!out.timed.ok) {
        out.aligned = false;
        out.refused = "alignment in time to the reference track refused: " + out.timed.why;
      } else {
        // Under the time-indexed transform, the distance across the track too.
        out.alignment.transform = out.timed.transform;
        out.alignment.scale = out.timed.scale;
        for (std::size_t k = 0; k < r.points.size(); ++k)
          out.alignment.distances_m[k] = distance_to_polyline(out.timed.apply(r.points[k]), d.reference_track);
        std::vector<double> e = out.alignment.distances_m;
        std::sort(e.begin(), e.end());
        out.alignment.median_m = e[e.size() / 2];
        out.alignment.p90_m = e[static_cast<std::size_t>(0.9 * (e.size() - 1) + 0.5)];
        out.alignment.max_m = e.back();
        out.alignment.mean_m = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
      }
    }
    if (out.aligned)
      for (auto& p : out.points) p = out.alignment.apply(p);
  }
  if (r.metric)
    for (std::size_t c = 0; c < d.cameras.size(); ++c)
      if (r.cameras[c].posed)
        out.surveyed_error_m[c] = (r.cameras[c].centre - d.surveyed_centres[r.survey_rows[c]]).norm();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

void write_multiview_trajectory(const std::filesystem::path& csv, const MultiviewJobResult& r) {
  if (csv.has_parent_path()) std::filesystem::create_directories(csv.parent_path());
  std::ofstream f(csv);
  if (!f) throw Error("cannot write '" + csv.string() + "'");
  f << "frame,time_s,east_m,north_m,up_m,distance_m,time_error_m\n";
  const auto& m = r.reconstruction;
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    f << num(m.frames[k], 2) << ',' << num(m.times_s[k], 4) << ',' << num(r.points[k].x()) << ','
      << num(r.points[k].y()) << ',' << num(r.points[k].z()) << ',';
    if (r.aligned) f << num(r.alignment.distances_m[k]);
    f << ',';
    if (r.aligned && r.timed.ok && std::isfinite(r.timed.errors_m[k])) f << num(r.timed.errors_m[k]);
    f << '\n';
  }
  if (!f) throw Error("error writing '" + csv.string() + "'");
}

void write_multiview_picture(const std::filesystem::path& png, const MultiviewDataset& d, const MultiviewJobResult& r) {
  const auto& m = r.reconstruction;
  std::vector<Eigen::Vector3d> centres;
  for (const auto& c : m.cameras) centres.push_back(c.posed && r.aligned ? r.alignment.apply(c.centre) : c.centre);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  auto grow = [&](const std::vector<Eigen::Vector3d>& v) {
    for (const auto& p : v)
      if (std::isfinite(p.x())) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  };
  grow(r.points);
  grow(centres);
  if (r.aligned) grow(d.reference_track);
  const double margin = 0.06 * (hi - lo).maxCoeff();
  lo.array() -= margin, hi.array() += margin;
  const double scale = 1100 / std::max(1e-9, (hi - lo).maxCoeff());
  const cv::Size size(std::max(200, int((hi.x() - lo.x()) * scale)),
                      std::max(200, int((hi.y() - lo.y()) * scale)) + 60);
  auto px = [&](const Eigen::Vector3d& p) {
    return cv::Point(int((p.x() - lo.x()) * scale), int((hi.y() - p.y()) * scale) + 60);
  };
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  if (r.aligned) {
    std::vector<cv::Point> line;
    for (const auto& p : d.reference_track) line.push_back(px(p));
    cv::polylines(img, line, false, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  // The reconstruction, coloured by its distance to the reference track (blue 0 m .. red 1 m).
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int k = 0; k < 256; ++k) ramp.at<uchar>(k) = static_cast<uchar>(k);
  cv::Mat colours;
  cv::applyColorMap(ramp, colours, cv::COLORMAP_JET);
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    const double e = r.aligned ? std::clamp(r.alignment.distances_m[k], 0.0, 1.0) : 0.0;
    const cv::Vec3b c = colours.at<cv::Vec3b>(static_cast<int>(e * 255));
    cv::circle(img, px(r.points[k]), 1, cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
  }
  for (std::size_t c = 0; c < centres.size(); ++c) {
    if (!m.cameras[c].posed) continue;
    cv::drawMarker(img, px(centres[c]), cv::Scalar(0, 0, 0), cv::MARKER_TRIANGLE_UP, 14, 2);
    cv::putText(img, m.cameras[c].id, px(centres[c]) + cv::Point(9, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  std::string title = "reconstruction from " + std::to_string(d.cameras.size()) + " cameras" +
                      (r.surveyed ? " with the survey" : ", labels only");
  cv::putText(img, title, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!r.refused.empty())
    cv::putText(img, "REFUSED: " + r.refused.substr(0, 140), {10, 44}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  else if (r.aligned)
    cv::putText(img,
                (r.timed.ok ? "same time as the track: median " + format_fixed(r.timed.median_m, 2) +
                                  " m; across it (grey): median "
                            : std::string("distance to the reference track (grey): median ")) +
                    format_fixed(r.alignment.median_m, 2) + " m, p90 " + format_fixed(r.alignment.p90_m, 2) +
                    " m; colour 0 m (blue) to 1 m (red)",
                {10, 44}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const double bar = std::pow(10, std::floor(std::log10((hi.x() - lo.x()) / 4)));
  cv::line(img, {20, size.height - 20}, {20 + int(bar * scale), size.height - 20}, cv::Scalar(0, 0, 0), 3);
  cv::putText(img, format_fixed(bar, 0) + " m", {20, size.height - 28}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path());
  if (!cv::imwrite(png.string(), img)) throw Error("cannot write '" + png.string() + "'");
}

std::string multiview_report_json(const MultiviewDataset& d, const MultiviewJobResult& r) {
  const auto& m = r.reconstruction;
  const bool tables = !d.sync_alpha.empty() && !d.sync_beta.empty();
  std::ostringstream j;
  j << "{\n  \"dataset\": \"" << json_escape(d.dir.string()) << "\",\n";
  j << "  \"reference_camera\": \"" << json_escape(d.cameras[m.reference].id) << "\",\n";
  j << "  \"surveyed_centres\": " << (r.surveyed ? "true" : "false") << ",\n";
  j << "  \"metric\": " << (m.metric ? "true" : "false") << ",\n";
  j << "  \"cameras\": [\n";
  for (std::size_t c = 0; c < d.cameras.size(); ++c) {
    const auto& cam = d.cameras[c];
    const auto& cr = m.cameras[c];
    j << "    {\"id\": \"" << json_escape(cam.id) << "\", \"device\": \"" << json_escape(cam.device)
      << "\", \"calibration\": \"" << json_escape(cam.calibration_file.filename().string())
      << "\", \"fps\": " << num(cam.fps) << ", \"detections\": " << cam.seen()
      << ",\n     \"sync\": {\"ok\": " << (cr.sync.ok ? "true" : "false") << ", \"alpha\": " << num(cr.sync.alpha, 6)
      << ", \"beta\": " << num(cr.sync.beta, 3) << ", \"searched_alpha\": " << num(cr.searched_alpha, 6)
      << ", \"searched_beta\": " << num(cr.searched_beta, 3) << ", \"method\": \"" << cr.sync_method
      << "\", \"time_segments\": " << cr.time_segments << ", \"time_bend_frames\": " << num(cr.time_bend_frames, 2)
      << ", \"pairs\": " << cr.sync.pairs
      << ", \"inliers\": " << cr.sync.inliers;
    if (tables) {
      const double ta = d.sync_alpha[m.reference][c], tb = d.sync_beta[m.reference][c];
      const SyncTableError e = sync_table_error(cam, cr.sync, ta, tb);
      j << ", \"table_alpha\": " << num(ta, 6) << ", \"table_beta\": " << num(tb, 3)
        << ", \"table_error_frames\": {\"middle\": " << num(e.middle, 3) << ", \"max\": " << num(e.max, 3) << "}";
    }
    j << "},\n     \"posed\": " << (cr.posed ? "true" : "false");
    if (!cr.why.empty()) j << ", \"why\": \"" << json_escape(cr.why) << "\"";
    if (cr.posed)
      j << ", \"centre\": " << vec(cr.centre) << ", \"observations\": " << cr.observations
        << ", \"reprojection_rms_px\": " << num(cr.reprojection_rms_px, 3) << ", \"focal_scale\": " << num(cr.focal_scale, 4)
        << ", \"surveyed_error_m\": " << num(r.surveyed_error_m[c], 3);
    if (cr.posed && m.metric) j << ", \"survey_row\": " << m.survey_rows[c] + 1;
    j << "}" << (c + 1 < d.cameras.size() ? "," : "") << "\n";
  }
  j << "  ],\n  \"trajectory\": {\"points\": " << m.points.size() << ", \"observations\": " << m.observations
    << ", \"reprojection_rms_px\": " << num(m.reprojection_rms_px, 3) << "},\n";
  j << "  \"refused\": " << (r.refused.empty() ? "null" : "\"" + json_escape(r.refused) + "\"") << ",\n";
  j << "  \"reference_track\": ";
  const auto& a = r.alignment;
  if (!d.reference_track.empty() && (r.aligned || !r.refused.empty())) {
    const bool timed = !d.reference_times_s.empty();
    j << "{\"points\": " << d.reference_track.size() << ", \"time_stamps\": " << (timed ? "true" : "false")
      << ", \"scale\": " << num(a.scale, 5) << ", \"median_m\": " << num(a.median_m, 3)
      << ", \"mean_m\": " << num(a.mean_m, 3) << ", \"p90_m\": " << num(a.p90_m, 3)
      << ", \"max_m\": " << num(a.max_m, 3);
    if (timed && r.timed.matched > 0)
      j << ",\n    \"at_the_same_time\": {\"points\": " << r.timed.matched << ", \"median_m\": "
        << num(r.timed.median_m, 3) << ", \"mean_m\": " << num(r.timed.mean_m, 3) << ", \"p90_m\": "
        << num(r.timed.p90_m, 3) << ", \"max_m\": " << num(r.timed.max_m, 3) << ", \"clock_rate\": "
        << num(r.timed.rate, 7) << ", \"clock_offset_s\": " << num(r.timed.offset_s, 3) << "}";
    j << ",\n    \"method\": \""
      << (timed ? "the track has time stamps: the clock map and a similarity on the points at the same time "
                  "(at_the_same_time, the error along the track too); median_m..max_m: the distance across the "
                  "track under the same transform"
                : "similarity by ICP to the track's polyline; distance across the track (the track has no time "
                  "stamps, so an error along it is not measured)")
      << "\"}";
  } else {
    j << "null";
  }
  j << ",\n  \"seconds\": " << num(r.seconds, 1) << "\n}\n";
  return j.str();
}

}  // namespace skyfix
