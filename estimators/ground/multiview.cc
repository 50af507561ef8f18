#include "skyfix/estimators/ground/multiview.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/estimators/ground/triangulation.h"

namespace skyfix {
namespace {

// A detection in the adjustment: camera, time on the reference clock (frames), its ray and
// the tangent plane of the ray (the error is measured there, in pixels of that camera).
struct Observation {
  int camera = 0;
  double frame = 0;  // the camera's own frame
  double t = 0;
  Eigen::Vector3d ray, e1, e2;
  double focal_px = 1;
};

// The trajectory: a knot every `step` reference frames from `t0`, linear in between.
struct Knots {
  double t0 = 0;
  int step = 1;
  std::vector<Eigen::Vector3d> x;
  std::vector<char> valid;
  double time(std::size_t k) const { return t0 + static_cast<double>(k) * step; }
  // The two knots around t and the weight of the second; false unless both are valid.
  bool bracket(double t, std::size_t* a, double* w) const {
    const double u = (t - t0) / step;
    if (u < 0) return false;
    const auto k = static_cast<std::size_t>(std::floor(u));
    if (k + 1 >= x.size() || !valid[k] || !valid[k + 1]) return false;
    *a = k;
    *w = u - static_cast<double>(k);
    return true;
  }
  bool at(double t, Eigen::Vector3d* p) const {
    std::size_t a;
    double w;
    if (!bracket(t, &a, &w)) return false;
    *p = (1 - w) * x[a] + w * x[a + 1];
    return true;
  }
};

struct Pose {
  double aa[3] = {0, 0, 0};  // world <- camera, angle-axis
  double c[3] = {0, 0, 0};   // centre, world
  double fs[1] = {1};        // focal length / the calibration's (refine_focal)
  Eigen::Quaterniond q() const {
    const double n = std::sqrt(aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2]);
    if (n < 1e-15) return Eigen::Quaterniond::Identity();
    return Eigen::Quaterniond(Eigen::AngleAxisd(n, Eigen::Vector3d(aa[0], aa[1], aa[2]) / n));
  }
  Eigen::Vector3d centre() const { return {c[0], c[1], c[2]}; }
  void set(const Eigen::Quaterniond& q, const Eigen::Vector3d& centre) {
    const Eigen::AngleAxisd a(q.normalized());
    const Eigen::Vector3d v = a.axis() * a.angle();
    for (int i = 0; i < 3; ++i) aa[i] = v[i], c[i] = centre[i];
  }
};

// The error of a detection against point X, in pixels on the plane tangent to its ray. A focal
// length fs times the calibration's moves the predicted point's direction off the axis by fs
// (exact for a pinhole's image-plane coordinates; near enough for a few per cent on others).
template <class T>
void ray_residual(const Observation& o, const T* aa, const T* c, const T* fs, const T* X, T* r) {
  const T d[3] = {X[0] - c[0], X[1] - c[1], X[2] - c[2]};
  const T minus[3] = {-aa[0], -aa[1], -aa[2]};
  T p[3];
  ceres::AngleAxisRotatePoint(minus, d, p);
  p[0] *= fs[0], p[1] *= fs[0];
  T along = o.ray.x() * p[0] + o.ray.y() * p[1] + o.ray.z() * p[2];
  if (along < T(1e-6)) along = T(1e-6);  // behind: a large error, not a sign flip
  r[0] = o.focal_px * (o.e1.x() * p[0] + o.e1.y() * p[1] + o.e1.z() * p[2]) / along;
  r[1] = o.focal_px * (o.e2.x() * p[0] + o.e2.y() * p[1] + o.e2.z() * p[2]) / along;
}

struct RayAtKnot {
  Observation o;
  double inv_sigma;
  template <class T>
  bool operator()(const T* aa, const T* c, const T* fs, const T* X, T* r) const {
    ray_residual(o, aa, c, fs, X, r);
    r[0] *= inv_sigma, r[1] *= inv_sigma;
    return true;
  }
};

struct RayBetweenKnots {
  Observation o;
  double w, inv_sigma;
  template <class T>
  bool operator()(const T* aa, const T* c, const T* fs, const T* A, const T* B, T* r) const {
    const T X[3] = {(1 - w) * A[0] + w * B[0], (1 - w) * A[1] + w * B[1], (1 - w) * A[2] + w * B[2]};
    ray_residual(o, aa, c, fs, X, r);
    r[0] *= inv_sigma, r[1] *= inv_sigma;
    return true;
  }
};

struct AccelPrior {
  double inv;  // 1 / (sigma_accel dt^2)
  template <class T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (a[i] - 2.0 * b[i] + c[i]) * inv;
    return true;
  }
};

struct FocalPrior {
  double inv;  // 1 / sigma of the ratio
  template <class T>
  bool operator()(const T* fs, T* r) const {
    r[0] = (fs[0] - 1.0) * inv;
    return true;
  }
};

struct CentrePrior {
  Eigen::Vector3d at;
  double inv;
  template <class T>
  bool operator()(const T* c, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (c[i] - at[i]) * inv;
    return true;
  }
};

Observation make_observation(int cam, double t, const Eigen::Vector3d& ray, double f) {
  Observation o;
  o.camera = cam;
  o.t = t;
  o.ray = ray.normalized();
  const Eigen::Vector3d helper = std::abs(o.ray.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  o.e1 = o.ray.cross(helper).normalized();
  o.e2 = o.ray.cross(o.e1);
  o.focal_px = f;
  return o;
}

class Reconstruction {
 public:
  Reconstruction(const std::vector<MultiviewView>& views, const MultiviewOptions& o) : views_(views), o_(o) {
    for (const auto& v : views) {
      if (!v.camera) throw Error("camera '" + v.id + "' has no camera model");
      tracks_.push_back(make_frame_track(*v.camera, v.first_frame, v.pixels, v.fps));
    }
    result_.cameras.resize(views.size());
    tried_.assign(views.size(), 0);
    bend_.resize(views.size());
    poses_.resize(views.size());
    for (std::size_t c = 0; c < views.size(); ++c) result_.cameras[c].id = views[c].id;
  }

  MultiviewResult run() {
    if (views_.size() < 2) throw Error("a reconstruction needs two cameras or more");
    choose_reference();
    sync_all();
    build_observations();
    init_first_pair();
    triangulate_knots();
    adjust(/*surveyed=*/false, std::max(5, o_.ba_iterations / 6));
    add_remaining_cameras();
    refine_focal_ = true;
    adjust(false, o_.ba_iterations);
    if (o_.refine_time) {
      refine_time();
      adjust(false, o_.ba_iterations);
    }
    leave_out_bad_cameras();
    drop_wild_knots();
    refuse_degenerate();
    if (!o_.surveyed_centres.empty()) to_surveyed_frame();
    finish();
    return std::move(result_);
  }

 private:
  void say(const std::string& s) const {
    if (o_.progress) o_.progress(s);
  }

  void choose_reference() {
    ref_ = o_.reference;
    if (ref_ < 0) {
      int best = -1;
      for (std::size_t c = 0; c < tracks_.size(); ++c) {
        const int n = static_cast<int>(tracks_[c].seen_frames().size());
        if (n > best) best = n, ref_ = static_cast<int>(c);
      }
    }
    if (ref_ >= static_cast<int>(views_.size())) throw Error("reference camera index out of range");
    result_.reference = ref_;
    auto& r = result_.cameras[ref_].sync;
    r.ok = true, r.alpha = 1, r.beta = 0;
    result_.cameras[ref_].sync_method = "reference";
  }

  void sync_all() {
    for (std::size_t c = 0; c < tracks_.size(); ++c) {
      if (static_cast<int>(c) == ref_) continue;
      auto& s = result_.cameras[c].sync;
      const bool given = o_.given_sync.size() == views_.size();
      s = given ? o_.given_sync[c] : estimate_sync(tracks_[ref_], tracks_[c], o_.sync);
      result_.cameras[c].sync_method = given ? "given" : "pairwise";
      if (s.ok) {
        say("sync " + views_[c].id + " against " + views_[ref_].id + ": alpha " + format_fixed(s.alpha, 5) + ", beta " +
            format_fixed(s.beta, 2) + " frames (" + std::to_string(s.inliers) + "/" + std::to_string(s.pairs) +
            " pairs agree)");
      } else {
        say("sync " + views_[c].id + ": " + s.why);
        result_.cameras[c].why = "not synced: " + s.why;
      }
      result_.cameras[c].searched_alpha = s.alpha;
      result_.cameras[c].searched_beta = s.beta;
    }
  }

  // The time map of camera c: its frame j is reference frame (j - beta - bend(j)) / alpha.
  double bend(int c, double frame) const {
    const auto& b = bend_[c];
    if (b.empty()) return 0;
    if (frame <= b.front().first) return b.front().second;
    if (frame >= b.back().first) return b.back().second;
    const auto hi = std::lower_bound(b.begin(), b.end(), frame, [](const auto& e, double f) { return e.first < f; });
    const auto lo = hi - 1;
    const double w = (frame - lo->first) / (hi->first - lo->first);
    return (1 - w) * lo->second + w * hi->second;
  }
  double to_ref(int c, double frame) const {
    const auto& s = result_.cameras[c].sync;
    return (frame - s.beta - bend(c, frame)) / s.alpha;
  }
  double from_ref(int c, double t) const {
    const auto& s = result_.cameras[c].sync;
    double j = s.alpha * t + s.beta;
    for (int k = 0; k < 3 && !bend_[c].empty(); ++k) j = s.alpha * t + s.beta + bend(c, j);
    return j;
  }

  void add_observations(int c) {
    const auto& tr = tracks_[c];
    for (int j : tr.seen_frames()) {
      obs_.push_back(make_observation(c, to_ref(c, j), tr.rays[j - tr.first_frame], tr.focal_px));
      obs_.back().frame = j;
    }
  }

  void build_observations() {
    for (std::size_t c = 0; c < tracks_.size(); ++c)
      if (result_.cameras[c].sync.ok) add_observations(static_cast<int>(c));
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& ob : obs_) lo = std::min(lo, ob.t), hi = std::max(hi, ob.t);
    knots_.step = std::max(1, o_.knot_step);
    knots_.t0 = std::floor(lo);
    const auto n = static_cast<std::size_t>(std::ceil((hi - knots_.t0) / knots_.step)) + 2;
    knots_.x.assign(n, Eigen::Vector3d::Zero());
    knots_.valid.assign(n, 0);
  }

  void init_first_pair() {
    int second = -1, best = 0;
    for (std::size_t c = 0; c < tracks_.size(); ++c) {
      const auto& s = result_.cameras[c].sync;
      if (static_cast<int>(c) != ref_ && s.ok && s.inliers > best) best = s.inliers, second = static_cast<int>(c);
    }
    if (second < 0) throw Error("no camera could be synced with the reference '" + views_[ref_].id + "'");
    const auto& s = result_.cameras[second].sync;
    const FramePairs p = frame_pairs(tracks_[ref_], tracks_[second], s.alpha, s.beta);
    std::vector<cv::Point2d> a, b;
    cv::Point2d pa, pb;
    for (std::size_t k = 0; k < p.rays_a.size(); ++k) {
      if (!image_plane_point(p.rays_a[k], 1, &pa) || !image_plane_point(p.rays_b[k], 1, &pb)) continue;
      a.push_back(pa);
      b.push_back(pb);
    }
    const double f = 0.5 * (tracks_[ref_].focal_px + tracks_[second].focal_px);
    cv::Mat mask;
    const cv::Mat E =
        cv::findEssentialMat(a, b, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999, o_.sync.threshold_px / f, mask);
    if (E.rows != 3)
      throw Error("no essential matrix between '" + views_[ref_].id + "' and '" + views_[second].id + "'");
    cv::Mat R, t;
    const int good = cv::recoverPose(E, a, b, cv::Mat::eye(3, 3, CV_64F), R, t, mask);
    Eigen::Matrix3d Re;
    Eigen::Vector3d te;
    cv::cv2eigen(R, Re);
    cv::cv2eigen(t, te);
    poses_[ref_].set(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero());
    poses_[second].set(Eigen::Quaterniond(Re.transpose()), -Re.transpose() * te.normalized());
    posed_ = {ref_, second};
    second_ = second;
    say("first pair " + views_[ref_].id + " + " + views_[second].id + ": essential matrix from " +
        std::to_string(a.size()) + " pairs, " + std::to_string(good) + " in front of both");
  }

  // Every knot that two posed cameras see, triangulated from scratch (linear).
  void triangulate_knots() {
    int n = 0;
    for (std::size_t k = 0; k < knots_.x.size(); ++k) {
      const double t = knots_.time(k);
      std::vector<TriangulationView> v;
      for (int c : posed_) {
        Eigen::Vector2d px;
        if (!tracks_[c].pixel_at(from_ref(c, t), &px)) continue;
        v.push_back({views_[c].camera, poses_[c].q(), poses_[c].centre(), px, o_.detection_sigma_px});
      }
      knots_.valid[k] = 0;
      if (v.size() < 2) continue;
      const TriangulatedPoint p = triangulate(v, {o_.min_ray_angle_deg, false});
      if (!p.ok || !(p.reprojection_rms_px < 10 * o_.huber_px)) continue;
      knots_.x[k] = p.position;
      knots_.valid[k] = 1;
      ++n;
    }
    say("knots triangulated: " + std::to_string(n) + " of " + std::to_string(knots_.x.size()));
  }

  void add_remaining_cameras() {
    for (;;) {
      // The unposed synced camera that sees the most triangulated knots.
      int next = -1;
      std::size_t best = 0;
      std::vector<cv::Point3d> best_obj;
      std::vector<cv::Point2d> best_img;
      for (std::size_t c = 0; c < views_.size(); ++c) {
        const bool done = std::find(posed_.begin(), posed_.end(), static_cast<int>(c)) != posed_.end();
        if (done || !result_.cameras[c].sync.ok || tried_[c]) continue;
        std::vector<cv::Point3d> obj;
        std::vector<cv::Point2d> img;
        for (const auto& ob : obs_) {
          Eigen::Vector3d X;
          cv::Point2d xy;
          if (ob.camera != static_cast<int>(c) || !image_plane_point(ob.ray, 1, &xy) || !knots_.at(ob.t, &X)) continue;
          obj.emplace_back(X.x(), X.y(), X.z());
          img.push_back(xy);
        }
        if (obj.size() > best) best = obj.size(), next = static_cast<int>(c), best_obj = obj, best_img = img;
      }
      if (next < 0) {
        if (o_.sync_to_trajectory && sync_one_to_trajectory()) continue;
        return;
      }
      tried_[next] = 1;
      auto& cr = result_.cameras[next];
      if (best < 30) {
        cr.why = "sees " + std::to_string(best) + " triangulated points; a pose needs 30";
        say("camera " + views_[next].id + ": " + cr.why);
        continue;
      }
      cv::Mat rvec, tvec, inliers;
      const bool ok =
          cv::solvePnPRansac(best_obj, best_img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false, 1000,
                             o_.sync.threshold_px / tracks_[next].focal_px, 0.999, inliers, cv::SOLVEPNP_EPNP);
      // A minority of the points agreeing with the pose may be a wrong time map (a false peak
      // of the pairwise search): the trajectory's sync is tried, and kept when clearly better.
      const double agree = ok ? inliers.rows / static_cast<double>(best) : 0.0;
      if (agree < 0.5 && o_.sync_to_trajectory && !trajectory_tried_.count(next)) {
        trajectory_tried_.insert(next);
        SyncEstimate s;
        if (sync_against_trajectory(next, &s) && s.inliers > 1.5 * agree * s.pairs + 10) {
          say("camera " + views_[next].id + ": " + std::to_string(inliers.rows) + " of " + std::to_string(best) +
              " points agree with a pose at the pairwise sync");
          adopt_trajectory_sync(next, s);
          continue;
        }
      }
      if (!ok || inliers.rows < 30) {
        cr.why = "no pose from " + std::to_string(best) + " points (" + std::to_string(inliers.rows) + " inliers)";
        say("camera " + views_[next].id + ": " + cr.why);
        continue;
      }
      cv::Mat R;
      cv::Rodrigues(rvec, R);
      Eigen::Matrix3d Re;
      Eigen::Vector3d te;
      cv::cv2eigen(R, Re);
      cv::cv2eigen(tvec, te);
      poses_[next].set(Eigen::Quaterniond(Re.transpose()), -Re.transpose() * te);
      posed_.push_back(next);
      say("camera " + views_[next].id + ": pose from " + std::to_string(inliers.rows) + " of " + std::to_string(best) +
          " points");
      triangulate_knots();
      adjust(false, std::max(5, o_.ba_iterations / 6));
    }
  }

  // One camera that is not posed (not synced, or its pairwise sync gave no pose) synced against
  // the trajectory; true when one was.
  bool sync_one_to_trajectory() {
    for (std::size_t k = 0; k < views_.size(); ++k) {
      const int c = static_cast<int>(k);
      if (is_posed(c) || trajectory_tried_.count(c)) continue;
      trajectory_tried_.insert(c);
      SyncEstimate s;
      if (!sync_against_trajectory(c, &s)) continue;
      adopt_trajectory_sync(c, s);
      return true;
    }
    return false;
  }

  void adopt_trajectory_sync(int c, const SyncEstimate& s) {
    auto& cr = result_.cameras[c];
    say("sync " + views_[c].id + " against the trajectory: alpha " + format_fixed(s.alpha, 5) + ", beta " +
        format_fixed(s.beta, 2) + " frames (" + std::to_string(s.inliers) + "/" + std::to_string(s.pairs) +
        " points agree)" + (cr.sync.ok ? "; the pairwise sync had beta " + format_fixed(cr.sync.beta, 2) : ""));
    cr.sync = s;
    cr.sync_method = "trajectory";
    cr.why.clear();
    obs_.erase(std::remove_if(obs_.begin(), obs_.end(), [c](const Observation& o) { return o.camera == c; }),
               obs_.end());
    add_observations(c);
    tried_[c] = 0;
  }

  // The offset of camera c at the ratio of the frame rates: the one at which the knots it would
  // see give the most PnP inliers among an even sample of its detections (coarse steps of half
  // a second at a loose threshold, then frame by frame around the three best).
  bool sync_against_trajectory(int c, SyncEstimate* out) const {
    const auto& tr = tracks_[c];
    const auto& ref = tracks_[ref_];
    if (!(tr.fps > 0 && ref.fps > 0)) return false;
    const double alpha = tr.fps / ref.fps;
    std::vector<int> frames = tr.seen_frames();
    if (frames.size() < 30) return false;
    const std::size_t step = std::max<std::size_t>(1, frames.size() / 400);
    std::vector<int> sample;
    for (std::size_t k = 0; k < frames.size(); k += step) sample.push_back(frames[k]);
    double t_lo = INFINITY, t_hi = -INFINITY;
    for (std::size_t k = 0; k < knots_.x.size(); ++k)
      if (knots_.valid[k]) t_lo = std::min(t_lo, knots_.time(k)), t_hi = std::max(t_hi, knots_.time(k));
    if (!(t_hi > t_lo)) return false;
    auto score = [&](double beta, double threshold_px, int iterations, int* pairs) {
      std::vector<cv::Point3d> obj;
      std::vector<cv::Point2d> img;
      for (int j : sample) {
        Eigen::Vector3d X;
        cv::Point2d xy;
        if (!knots_.at((j - beta) / alpha, &X) || !image_plane_point(tr.rays[j - tr.first_frame], 1, &xy)) continue;
        obj.emplace_back(X.x(), X.y(), X.z());
        img.push_back(xy);
      }
      *pairs = static_cast<int>(obj.size());
      if (obj.size() < 30) return 0;
      cv::Mat rvec, tvec, inliers;
      if (!cv::solvePnPRansac(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false, iterations,
                              threshold_px / tr.focal_px, 0.99, inliers, cv::SOLVEPNP_EPNP))
        return 0;
      return inliers.rows;
    };
    const double lo = frames.front() - alpha * t_hi, hi = frames.back() - alpha * t_lo;
    const double coarse = std::max(1.0, std::round(0.5 * tr.fps));
    std::vector<std::pair<int, double>> peaks;
    int pairs = 0;
    for (double beta = std::floor(lo); beta <= hi; beta += coarse)
      peaks.emplace_back(score(beta, o_.sync.coarse_threshold_px, 100, &pairs), beta);
    std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    int best = 0, best_pairs = 0;
    double best_beta = NAN;
    for (std::size_t k = 0; k < std::min<std::size_t>(3, peaks.size()); ++k) {
      if (peaks[k].first < 30) break;
      for (double beta = peaks[k].second - coarse; beta <= peaks[k].second + coarse; beta += 1) {
        const int n = score(beta, o_.sync.threshold_px, 200, &pairs);
        if (n > best) best = n, best_beta = beta, best_pairs = pairs;
      }
    }
    if (best < std::max(30, best_pairs / 2)) return false;
    out->ok = true;
    out->alpha = alpha;
    out->beta = best_beta;
    out->pairs = best_pairs;
    out->inliers = best;
    return true;
  }

  // Each camera's time map against the adjusted trajectory: the (alpha, beta) near the sync's
  // that minimizes the camera's robust reprojection error, its pose and the knots held. The
  // pairwise sync sees only two views; the trajectory holds every camera's.
  void refine_time() {
    const double k = o_.huber_px;
    for (int c : posed_) {
      if (c == ref_) continue;
      auto& cr = result_.cameras[c];
      auto& s = cr.sync;
      std::vector<const Observation*> mine;  // in frame order (added so)
      for (const auto& ob : obs_)
        if (ob.camera == c) mine.push_back(&ob);
      if (mine.empty()) continue;
      const Pose& p = poses_[c];
      // The robust mean error of the camera's detections in frames [from, to), its frame j at
      // reference frame t_of(j); the pose and the knots held.
      auto cost = [&](const auto& t_of, double from, double to) {
        double sum = 0;
        int n = 0, all = 0;
        for (const Observation* ob : mine) {
          if (ob->frame < from || ob->frame >= to) continue;
          ++all;
          Eigen::Vector3d X;
          if (!knots_.at(t_of(ob->frame), &X)) continue;
          double r[2];
          ray_residual(*ob, p.aa, p.c, p.fs, X.data(), r);
          const double e = std::hypot(r[0], r[1]);
          sum += e < k ? e * e : 2 * k * e - k * k;
          ++n;
        }
        return n > 0 && n > all / 2 ? sum / n : INFINITY;
      };
      // Straight: frame j = a (t - t_mid) + j_mid + d, about the middle of its detections, so that
      // the rate and the offset are searched apart.
      const double all_lo = -INFINITY, all_hi = INFINITY;
      const double j_mid = 0.5 * (mine.front()->frame + mine.back()->frame);
      const double a0 = s.alpha, b0 = s.beta, t_mid = (j_mid - s.beta) / s.alpha;
      auto straight = [&](double a, double d) { return [=](double j) { return (j - j_mid - d) / a + t_mid; }; };
      double best_a = a0, best_d = 0, best = cost(straight(a0, 0), all_lo, all_hi);
      auto search = [&](double rel_range, int steps, double d_range, double d_step) {
        const double ac = best_a, dc = best_d;
        for (int ia = -steps; ia <= steps; ++ia)
          for (double d = -d_range; d <= d_range + 1e-9; d += d_step) {
            const double a = ac * (1 + rel_range * ia / steps), e = cost(straight(a, dc + d), all_lo, all_hi);
            if (e < best) best = e, best_a = a, best_d = dc + d;
          }
      };
      search(2e-3, 8, 2.0, 0.25);
      search(2.5e-4, 10, 0.25, 0.05);
      s.alpha = best_a;
      s.beta = j_mid + best_d - best_a * t_mid;
      say("time of " + views_[c].id + ": alpha " + format_fixed(a0, 6) + " -> " + format_fixed(s.alpha, 6) + ", beta " +
          format_fixed(b0, 2) + " -> " + format_fixed(s.beta, 2));
      bend_time(c, mine, cost);
    }
    for (auto& ob : obs_) ob.t = to_ref(ob.camera, ob.frame);
  }

  // A variable frame rate: an offset per `time_segment_s` of the camera's video on top of its
  // straight map, kept when it lowers the camera's error by 10 % or more.
  template <class Cost>
  void bend_time(int c, const std::vector<const Observation*>& mine, const Cost& cost) {
    auto& cr = result_.cameras[c];
    bend_[c].clear();
    if (!(o_.time_segment_s > 0) || !(tracks_[c].fps > 0)) return;
    const double length = o_.time_segment_s * tracks_[c].fps;
    const double j0 = mine.front()->frame, j1 = mine.back()->frame + 1;
    const int n = static_cast<int>(std::ceil((j1 - j0) / length));
    if (n < 2) return;
    const auto& s = cr.sync;
    auto shifted = [&](double d) { return [&s, d](double j) { return (j - s.beta - d) / s.alpha; }; };
    std::vector<std::pair<double, double>> b;
    double largest = 0;
    for (int q = 0; q < n; ++q) {
      const double from = j0 + q * length, to = std::min(j1, from + length);
      const auto in = std::count_if(mine.begin(), mine.end(), [&](const Observation* o) {
        return o->frame >= from && o->frame < to;
      });
      double best_d = 0, best = cost(shifted(0), from, to);
      if (in < 50 || !std::isfinite(best)) continue;  // too few to place an offset: its neighbours' serve
      for (double d = -3; d <= 3 + 1e-9; d += 0.1) {
        const double e = cost(shifted(d), from, to);
        if (e < best) best = e, best_d = d;
      }
      b.emplace_back(0.5 * (from + to), best_d);
      largest = std::max(largest, std::abs(best_d));
    }
    const double inf = INFINITY, before = cost(shifted(0), -inf, inf);
    bend_[c] = b;
    const double after = cost([&](double j) { return to_ref(c, j); }, -inf, inf);
    if (b.size() < 2 || !(after < 0.9 * before)) {
      bend_[c].clear();
      return;
    }
    cr.time_segments = static_cast<int>(b.size());
    cr.time_bend_frames = largest;
    say("time of " + views_[c].id + ": bent, an offset every " + format_fixed(o_.time_segment_s, 0) + " s (" +
        std::to_string(b.size()) + " segments, up to " + format_fixed(largest, 1) +
        " frames): a variable frame rate; robust error " + format_fixed(std::sqrt(before), 2) + " -> " +
        format_fixed(std::sqrt(after), 2) + " px");
  }

  // Each posed camera's reprojection RMS (px) over its detections on the trajectory; NaN when none.
  std::vector<double> camera_rms(std::vector<int>* counts = nullptr) const {
    std::vector<double> sum(views_.size(), 0);
    std::vector<int> n(views_.size(), 0);
    for (const auto& ob : obs_) {
      Eigen::Vector3d X;
      if (!is_posed(ob.camera) || !knots_.at(ob.t, &X)) continue;
      const Pose& p = poses_[ob.camera];
      double r[2];
      ray_residual(ob, p.aa, p.c, p.fs, X.data(), r);
      sum[ob.camera] += r[0] * r[0] + r[1] * r[1];
      ++n[ob.camera];
    }
    std::vector<double> rms(views_.size(), NAN);
    for (std::size_t c = 0; c < views_.size(); ++c)
      if (n[c]) rms[c] = std::sqrt(sum[c] / n[c]);
    if (counts) *counts = n;
    return rms;
  }

  // A camera above max_camera_rms_px after the adjustment is left out, the worst first, and the
  // rest adjusted again. The reference cannot be; nor may fewer than two cameras remain.
  void leave_out_bad_cameras() {
    if (!(o_.max_camera_rms_px > 0)) return;
    for (;;) {
      const std::vector<double> rms = camera_rms();
      int worst = -1;
      double w = o_.max_camera_rms_px;
      for (int c : posed_)
        if (rms[c] > w) w = rms[c], worst = c;
      if (worst < 0) return;
      if (worst == ref_ || posed_.size() <= 2) {
        std::string list;
        for (int c : posed_) list += (list.empty() ? "" : ", ") + views_[c].id + " " + format_fixed(rms[c], 1) + " px";
        throw Error("the bundle adjustment does not fit the detections: reprojection RMS per camera " + list +
                    ", above max_camera_rms_px " + format_fixed(o_.max_camera_rms_px, 1) + "; " +
                    (worst == ref_ ? "the reference camera '" + views_[ref_].id +
                                         "' is among them (check its calibration and labels, or set another reference)"
                                   : "leaving the worst out would leave fewer than two cameras") +
                    ". Check the calibrations' resolution and fps, and that every labels file is its own camera's");
      }
      auto& cr = result_.cameras[worst];
      cr.why = "left out: reprojection " + format_fixed(w, 1) + " px RMS after the adjustment, above max_camera_rms_px " +
               format_fixed(o_.max_camera_rms_px, 1) + " (its labels, calibration or time map do not fit the others)";
      say("camera " + views_[worst].id + ": " + cr.why);
      posed_.erase(std::find(posed_.begin(), posed_.end(), worst));
      if (worst == second_) regauge();
      triangulate_knots();
      adjust(false, o_.ba_iterations);
    }
  }

  // Knots more than 20 camera layouts from the cameras: no two rays fix them (nearly parallel
  // rays, a bridge over a gap that the loose motion prior let drift); not part of the result.
  void drop_wild_knots() {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int c : posed_) mean += poses_[c].centre();
    mean /= static_cast<double>(posed_.size());
    const double far = 20 * layout_size();
    int n = 0;
    for (std::size_t k = 0; k < knots_.x.size(); ++k)
      if (knots_.valid[k] && (knots_.x[k] - mean).norm() > far) knots_.valid[k] = 0, ++n;
    if (n) say(std::to_string(n) + " knots more than 20 camera layouts from the cameras left out (no two rays fix them)");
  }

  // A solution that explains little of what the cameras saw, or that puts two cameras at one
  // place (one camera's labels under two names), is not a reconstruction of the scene.
  void refuse_degenerate() const {
    std::vector<int> used;
    camera_rms(&used);
    long seen = 0, explained = 0;
    for (int c : posed_) seen += static_cast<long>(tracks_[c].seen_frames().size()), explained += used[c];
    if (seen > 0 && explained < o_.min_explained * static_cast<double>(seen))
      throw Error("the reconstruction explains " + std::to_string(explained) + " of the " + std::to_string(seen) +
                  " detections of its " + std::to_string(posed_.size()) + " posed cameras (" +
                  format_fixed(100.0 * explained / seen, 0) + " %, min_explained " +
                  format_fixed(100 * o_.min_explained, 0) +
                  " %): the cameras' detections do not describe one trajectory. Check that every labels file is "
                  "its own camera's, and the frame rates");
    const double size = layout_size();
    for (std::size_t i = 0; i < posed_.size(); ++i)
      for (std::size_t j = i + 1; j < posed_.size(); ++j) {
        const double d = (poses_[posed_[i]].centre() - poses_[posed_[j]].centre()).norm();
        if (d < 0.01 * size)
          throw Error("cameras '" + views_[posed_[i]].id + "' and '" + views_[posed_[j]].id + "' come out at one place (" +
                      format_fixed(100 * d / size, 2) +
                      " % of the camera layout apart): are their labels one camera's under two names?");
      }
  }

  // The gauge's second camera left out: the posed camera farthest from the reference takes its
  // place, everything scaled so that its baseline is 1 again (the reference is at the origin).
  void regauge() {
    double far = 0;
    for (int c : posed_)
      if (c != ref_ && poses_[c].centre().norm() > far) far = poses_[c].centre().norm(), second_ = c;
    const double s = 1 / std::max(1e-12, far);
    for (int c : posed_) poses_[c].set(poses_[c].q(), s * poses_[c].centre());
    for (auto& x : knots_.x) x *= s;
  }

  bool is_posed(int c) const { return std::find(posed_.begin(), posed_.end(), c) != posed_.end(); }

  // Bundle adjustment over the posed cameras and the valid knots.
  void adjust(bool surveyed, int iterations) {
    ceres::Problem problem;
    const double inv_sigma = 1.0 / o_.detection_sigma_px;
    auto* loss = new ceres::HuberLoss(o_.huber_px / o_.detection_sigma_px);
    int used = 0;
    for (const auto& ob : obs_) {
      if (!is_posed(ob.camera)) continue;
      std::size_t a;
      double w;
      if (!knots_.bracket(ob.t, &a, &w)) continue;
      Pose& p = poses_[ob.camera];
      if (w < 1e-9) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RayAtKnot, 2, 3, 3, 1, 3>(new RayAtKnot{ob, inv_sigma}),
                                 loss, p.aa, p.c, p.fs, knots_.x[a].data());
      } else {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<RayBetweenKnots, 2, 3, 3, 1, 3, 3>(new RayBetweenKnots{ob, w, inv_sigma}),
            loss, p.aa, p.c, p.fs, knots_.x[a].data(), knots_.x[a + 1].data());
      }
      ++used;
    }
    // The motion prior, in units of the camera layout.
    const double dt = knots_.step / (tracks_[ref_].fps > 0 ? tracks_[ref_].fps : 30.0);
    const double inv = 1.0 / (o_.accel_sigma * layout_size() * dt * dt);
    for (std::size_t k = 1; k + 1 < knots_.x.size(); ++k) {
      if (!knots_.valid[k - 1] || !knots_.valid[k] || !knots_.valid[k + 1]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccelPrior, 3, 3, 3, 3>(new AccelPrior{inv}), nullptr,
                               knots_.x[k - 1].data(), knots_.x[k].data(), knots_.x[k + 1].data());
    }
    if (surveyed) {
      for (int c : posed_)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CentrePrior, 3, 3>(
                                     new CentrePrior{surveyed_[c], 1.0 / o_.surveyed_sigma_m}),
                                 nullptr, poses_[c].c);
    } else {
      // The gauge: the reference camera fixed, the first pair's baseline of unit length.
      problem.SetParameterBlockConstant(poses_[ref_].aa);
      problem.SetParameterBlockConstant(poses_[ref_].c);
      problem.SetManifold(poses_[second_].c, new ceres::SphereManifold<3>());
    }
    // The focal lengths: the calibrations' until every camera is posed, then (refine_focal)
    // free within 30 % under a prior of focal_sigma.
    for (int c : posed_) {
      double* fs = poses_[c].fs;
      if (!problem.HasParameterBlock(fs)) continue;
      if (o_.refine_focal && refine_focal_) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FocalPrior, 1, 1>(new FocalPrior{1 / o_.focal_sigma}),
                                 nullptr, fs);
        problem.SetParameterLowerBound(fs, 0, 0.7);
        problem.SetParameterUpperBound(fs, 0, 1.3);
      } else {
        problem.SetParameterBlockConstant(fs);
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = iterations;
    so.num_threads = 2;
    so.function_tolerance = 1e-7;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    say("bundle adjustment: " + std::to_string(posed_.size()) + " cameras, " + std::to_string(used) + " detections, " +
        std::to_string(summary.iterations.size()) + " iterations, cost " + format_fixed(summary.initial_cost, 1) +
        " -> " + format_fixed(summary.final_cost, 1));
  }

  double layout_size() const {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int c : posed_) mean += poses_[c].centre();
    mean /= static_cast<double>(posed_.size());
    double s = 0;
    for (int c : posed_) s += (poses_[c].centre() - mean).squaredNorm();
    return std::max(1e-9, std::sqrt(s / posed_.size()));
  }

  // RMS of the posed centres after the best similarity onto survey rows `rows[c]`.
  double survey_fit(const std::vector<int>& rows, Eigen::Matrix4d* T_out) const {
    Eigen::Matrix3Xd from(3, posed_.size()), to(3, posed_.size());
    for (std::size_t k = 0; k < posed_.size(); ++k) {
      from.col(k) = poses_[posed_[k]].centre();
      to.col(k) = o_.surveyed_centres[rows[posed_[k]]];
    }
    const Eigen::Matrix4d T = Eigen::umeyama(from, to, true);
    if (T_out) *T_out = T;
    return std::sqrt(
        ((T.block<3, 3>(0, 0) * from).colwise() + T.block<3, 1>(0, 3) - to).colwise().squaredNorm().mean());
  }

  // Onto the surveyed centres: a similarity from the posed cameras (three or more), then the
  // adjustment again with each centre held to its survey.
  void to_surveyed_frame() {
    if (o_.surveyed_centres.size() != views_.size())
      throw Error("surveyed centres: " + std::to_string(o_.surveyed_centres.size()) + " for " +
                  std::to_string(views_.size()) + " cameras");
    if (posed_.size() < 3) {
      say("surveyed centres not used: fewer than 3 cameras posed");
      return;
    }
    // Which survey row is which camera: the file order, unless another assignment fits a
    // similarity far better (dataset 3's campos.txt does not follow cameras.txt).
    std::vector<int> rows(views_.size());
    std::iota(rows.begin(), rows.end(), 0);
    const double as_given = survey_fit(rows, nullptr);
    std::vector<int> best_rows = rows;
    double best = as_given;
    if (posed_.size() >= 4 && views_.size() <= 8) {
      std::vector<int> perm = rows;
      while (std::next_permutation(perm.begin(), perm.end())) {
        const double e = survey_fit(perm, nullptr);
        if (e < best) best = e, best_rows = perm;
      }
    }
    if (best_rows != rows && best < 0.5 * as_given) {
      std::string map;
      for (std::size_t c = 0; c < views_.size(); ++c)
        map += (c ? ", " : "") + views_[c].id + " = row " + std::to_string(best_rows[c] + 1);
      say("surveyed centres: the rows do not follow the camera order (" + format_fixed(as_given, 2) +
          " m RMS as given, " + format_fixed(best, 2) + " m reassigned); using " + map);
    }
    result_.survey_rows = best_rows;
    std::vector<Eigen::Vector3d> survey(views_.size());
    for (std::size_t c = 0; c < views_.size(); ++c) survey[c] = o_.surveyed_centres[best_rows[c]];
    surveyed_ = survey;
    Eigen::Matrix4d T;
    survey_fit(best_rows, &T);
    const double s = T.block<3, 1>(0, 0).norm();
    const Eigen::Matrix3d R = T.block<3, 3>(0, 0) / s;
    const Eigen::Vector3d tr = T.block<3, 1>(0, 3);
    for (int c : posed_) poses_[c].set(Eigen::Quaterniond(R) * poses_[c].q(), s * R * poses_[c].centre() + tr);
    for (std::size_t k = 0; k < knots_.x.size(); ++k)
      if (knots_.valid[k]) knots_.x[k] = s * R * knots_.x[k] + tr;
    double rms = 0;
    for (int c : posed_) rms += (poses_[c].centre() - surveyed_[c]).squaredNorm();
    say("onto the surveyed centres: scale " + format_fixed(s, 3) + ", centres " +
        format_fixed(std::sqrt(rms / posed_.size()), 2) + " m RMS before adjustment");
    adjust(true, o_.ba_iterations);
    result_.metric = true;
  }

  void finish() {
    std::vector<int> n;
    const std::vector<double> rms = camera_rms(&n);
    double total = 0;
    int count = 0;
    for (std::size_t c = 0; c < views_.size(); ++c) {
      auto& cr = result_.cameras[c];
      cr.posed = is_posed(static_cast<int>(c));
      if (!cr.posed) continue;
      cr.q_world_camera = poses_[c].q();
      cr.centre = poses_[c].centre();
      cr.observations = n[c];
      cr.reprojection_rms_px = rms[c];
      cr.focal_scale = poses_[c].fs[0];
      if (n[c]) total += rms[c] * rms[c] * n[c], count += n[c];
    }
    result_.observations = count;
    result_.reprojection_rms_px = count ? std::sqrt(total / count) : NAN;
    const double fps = tracks_[ref_].fps;
    for (std::size_t k = 0; k < knots_.x.size(); ++k) {
      if (!knots_.valid[k]) continue;
      result_.frames.push_back(knots_.time(k));
      result_.times_s.push_back(fps > 0 ? (knots_.time(k) - 1) / fps : NAN);  // frame 1 at 0 s
      result_.points.push_back(knots_.x[k]);
    }
  }

  const std::vector<MultiviewView>& views_;
  MultiviewOptions o_;
  std::vector<FrameTrack> tracks_;
  std::vector<Pose> poses_;
  std::vector<int> posed_;
  std::vector<char> tried_;
  std::set<int> trajectory_tried_;
  std::vector<std::vector<std::pair<double, double>>> bend_;  // per camera: (frame, offset in frames)
  std::vector<Observation> obs_;
  std::vector<Eigen::Vector3d> surveyed_;  // per camera, after the row assignment
  Knots knots_;
  int ref_ = 0, second_ = 1;
  bool refine_focal_ = false;
  MultiviewResult result_;
};

}  // namespace

MultiviewResult reconstruct_multiview(const std::vector<MultiviewView>& views, const MultiviewOptions& o) {
  return Reconstruction(views, o).run();
}

}  // namespace skyfix
