#include "skyfix/estimators/ground/frame_sync.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace skyfix {
namespace {

const Eigen::Vector3d kNoRay = Eigen::Vector3d::Constant(NAN);

double sampson(const cv::Matx33d& F, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Vec3d x1(a.x, a.y, 1), x2(b.x, b.y, 1);
  const cv::Vec3d Fx1 = F * x1, Ftx2 = F.t() * x2;
  const double e = x2.dot(Fx1);
  const double d = Fx1[0] * Fx1[0] + Fx1[1] * Fx1[1] + Ftx2[0] * Ftx2[0] + Ftx2[1] * Ftx2[1];
  return d > 0 ? e * e / d : INFINITY;
}

// Per-frame values at a fractional frame: linear between the two frames around it, both seen
// (finite), or exactly a seen frame.
template <class V>
bool interpolate_at(const std::vector<V>& v, int first_frame, double frame, V* out) {
  const double k = frame - first_frame;
  const double k0 = std::floor(k), w = k - k0;
  const auto i = static_cast<long>(k0);
  if (i < 0 || i >= static_cast<long>(v.size()) || !std::isfinite(v[i].x())) return false;
  if (w < 1e-9) {
    *out = v[i];
    return true;
  }
  if (i + 1 >= static_cast<long>(v.size()) || !std::isfinite(v[i + 1].x())) return false;
  *out = (1 - w) * v[i] + w * v[i + 1];
  return true;
}

struct Score {
  int pairs = 0, inliers = 0;
  double sampson_rms_px = NAN;
};

// The pairs of `a_frames` at (alpha, beta) as image-plane points of both cameras.
struct PlanePairs {
  std::vector<double> frames;
  std::vector<cv::Point2d> a, b;
};
// The pairs of the frames `a_frames` of a at (alpha, beta): those where b sees too.
FramePairs pairs_at(const FrameTrack& a, const FrameTrack& b, const std::vector<int>& a_frames, double alpha,
                    double beta) {
  FramePairs p;
  Eigen::Vector3d rb;
  for (int i : a_frames) {
    if (!b.ray_at(alpha * i + beta, &rb)) continue;
    p.frames_a.push_back(i);
    p.rays_a.push_back(a.rays[i - a.first_frame]);
    p.rays_b.push_back(rb);
  }
  return p;
}

PlanePairs plane_pairs(const FrameTrack& a, const FrameTrack& b, const std::vector<int>& a_frames, double alpha,
                       double beta) {
  const FramePairs r = pairs_at(a, b, a_frames, alpha, beta);
  PlanePairs p;
  cv::Point2d pa, pb;
  for (std::size_t k = 0; k < r.frames_a.size(); ++k) {
    if (!image_plane_point(r.rays_a[k], a.focal_px, &pa) || !image_plane_point(r.rays_b[k], b.focal_px, &pb))
      continue;
    p.frames.push_back(r.frames_a[k]);
    p.a.push_back(pa);
    p.b.push_back(pb);
  }
  return p;
}

// At most n of `frames`, evenly spread.
std::vector<int> even_sample(const std::vector<int>& frames, std::size_t n) {
  if (frames.size() <= n) return frames;
  std::vector<int> s;
  for (std::size_t k = 0; k < n; ++k) s.push_back(frames[k * frames.size() / n]);
  return s;
}

Score score_pairs(const PlanePairs& p, double threshold_px, int iterations, int min_pairs, cv::Matx33d* F_out = nullptr,
                  std::vector<uchar>* mask_out = nullptr) {
  Score s;
  s.pairs = static_cast<int>(p.frames.size());
  if (s.pairs < std::max(min_pairs, 8)) return s;
  std::vector<uchar> mask;
  cv::Mat F = cv::findFundamentalMat(p.a, p.b, cv::FM_RANSAC, threshold_px, 0.99, iterations, mask);
  if (F.rows != 3 || F.cols != 3) return s;  // several solutions or none
  const cv::Matx33d Fm(F);
  double sum = 0;
  for (std::size_t k = 0; k < mask.size(); ++k) {
    if (!mask[k]) continue;
    ++s.inliers;
    sum += sampson(Fm, p.a[k], p.b[k]);
  }
  if (s.inliers) s.sampson_rms_px = std::sqrt(sum / s.inliers);
  if (F_out) *F_out = Fm;
  if (mask_out) *mask_out = std::move(mask);
  return s;
}

struct Candidate {
  double alpha = NAN, beta = NAN;
  Score score;
};

// Stages 1 and 2 for one alpha.
Candidate search_beta(const FrameTrack& a, const FrameTrack& b, const std::vector<int>& a_frames, double alpha,
                      const SyncOptions& o) {
  const double fps_b = b.fps;  // known: estimate_sync refuses an unknown rate
  double lo = b.first_frame - alpha * a.last_frame(), hi = b.last_frame() - alpha * a.first_frame;
  if (o.max_offset_s > 0) lo = std::max(lo, -o.max_offset_s * fps_b), hi = std::min(hi, o.max_offset_s * fps_b);
  const double step = std::max(1.0, o.coarse_step_s * fps_b);
  std::vector<Candidate> coarse;
  for (double beta = lo; beta <= hi; beta += step) {
    Candidate c{alpha, std::round(beta), {}};
    c.score = score_pairs(plane_pairs(a, b, a_frames, alpha, c.beta), o.coarse_threshold_px, 200, o.min_pairs);
    coarse.push_back(c);
  }
  // Local maxima of the inlier count, best first.
  std::vector<Candidate> peaks;
  for (std::size_t k = 0; k < coarse.size(); ++k) {
    const int s = coarse[k].score.inliers;
    if (s == 0) continue;
    if ((k > 0 && coarse[k - 1].score.inliers > s) || (k + 1 < coarse.size() && coarse[k + 1].score.inliers >= s))
      continue;
    peaks.push_back(coarse[k]);
  }
  std::sort(peaks.begin(), peaks.end(), [](const auto& x, const auto& y) { return x.score.inliers > y.score.inliers; });
  if (static_cast<int>(peaks.size()) > o.peaks) peaks.resize(o.peaks);
  Candidate best;
  for (const auto& p : peaks) {
    for (double beta = p.beta - std::ceil(step); beta <= p.beta + std::ceil(step); beta += 1) {
      Candidate c{alpha, beta, {}};
      c.score = score_pairs(plane_pairs(a, b, a_frames, alpha, beta), o.threshold_px, 500, o.min_pairs);
      if (c.score.inliers > best.score.inliers) best = c;
    }
  }
  return best;
}

// Stage 3: the sub-frame offset. The frames of the inliers at the integer offset are held
// fixed; at each tenth of a frame the geometry is refitted to them (8-point) and the truncated
// mean Sampson error (MSAC) scored; a parabola through the minimum and its neighbours.
double subframe_beta(const FrameTrack& a, const FrameTrack& b, const Candidate& c, const SyncOptions& o) {
  cv::Matx33d F;
  std::vector<uchar> mask;
  const PlanePairs base = plane_pairs(a, b, a.seen_frames(), c.alpha, c.beta);  // every pair: the finest offset
  if (score_pairs(base, o.threshold_px, 1000, o.min_pairs, &F, &mask).inliers < 8) return c.beta;
  std::vector<int> frames;
  for (std::size_t k = 0; k < mask.size(); ++k)
    if (mask[k]) frames.push_back(static_cast<int>(base.frames[k]));
  const double t2 = o.threshold_px * o.threshold_px;
  std::vector<double> betas, costs;
  for (int k = -10; k <= 10; ++k) {
    const double beta = c.beta + 0.1 * k;
    PlanePairs p = plane_pairs(a, b, frames, c.alpha, beta);
    if (p.frames.size() < 0.9 * frames.size() || p.frames.size() < 8) continue;
    cv::Mat Fk = cv::findFundamentalMat(p.a, p.b, cv::FM_8POINT);
    if (Fk.rows != 3) continue;
    const cv::Matx33d Fm(Fk);
    double cost = 0;
    for (std::size_t n = 0; n < p.a.size(); ++n) cost += std::min(sampson(Fm, p.a[n], p.b[n]), t2);
    betas.push_back(beta);
    costs.push_back(cost / p.a.size());
  }
  if (costs.size() < 3) return c.beta;
  const auto m = static_cast<std::size_t>(std::min_element(costs.begin(), costs.end()) - costs.begin());
  if (m == 0 || m + 1 == costs.size()) return betas[m];
  const double d = costs[m - 1] - 2 * costs[m] + costs[m + 1];
  const double shift = d > 0 ? 0.5 * (costs[m - 1] - costs[m + 1]) / d : 0;
  return betas[m] + std::clamp(shift, -0.5, 0.5) * (betas[m + 1] - betas[m]);
}

}  // namespace

bool image_plane_point(const Eigen::Vector3d& ray, double f, cv::Point2d* p) {
  if (!(ray.z() > 0.05)) return false;
  *p = {f * ray.x() / ray.z(), f * ray.y() / ray.z()};
  return true;
}

std::vector<int> FrameTrack::seen_frames() const {
  std::vector<int> out;
  for (std::size_t k = 0; k < pixels.size(); ++k)
    if (std::isfinite(pixels[k].x())) out.push_back(first_frame + static_cast<int>(k));
  return out;
}

bool FrameTrack::ray_at(double frame, Eigen::Vector3d* ray) const {
  if (!interpolate_at(rays, first_frame, frame, ray)) return false;
  ray->normalize();
  return true;
}

bool FrameTrack::pixel_at(double frame, Eigen::Vector2d* px) const {
  return interpolate_at(pixels, first_frame, frame, px);
}

FrameTrack make_frame_track(const CameraModel& camera, int first_frame, const std::vector<Eigen::Vector2d>& pixels,
                            double fps) {
  FrameTrack t;
  t.first_frame = first_frame;
  t.fps = fps;
  t.focal_px = 0.5 * (camera.fx() + camera.fy());
  t.pixels = pixels;
  t.rays.resize(pixels.size(), kNoRay);
  for (std::size_t k = 0; k < pixels.size(); ++k)
    if (std::isfinite(pixels[k].x())) t.rays[k] = camera.unproject(pixels[k]);
  return t;
}

FramePairs frame_pairs(const FrameTrack& a, const FrameTrack& b, double alpha, double beta) {
  return pairs_at(a, b, a.seen_frames(), alpha, beta);
}

SyncEstimate estimate_sync(const FrameTrack& a, const FrameTrack& b, const SyncOptions& o) {
  SyncEstimate e;
  // A fixed, even sample of the first camera's frames: enough that every offset finds pairs.
  std::vector<int> a_frames = a.seen_frames();
  if (a_frames.size() < 8 || b.seen_frames().size() < 8) {
    e.why = "fewer than 8 detections in one of the cameras";
    return e;
  }
  // A fixed sample: a short overlap finds few partners for it, so that it cannot win by fitting
  // a short stretch of the track (which any geometry explains).
  a_frames = even_sample(a_frames, o.samples);
  if (!(a.fps > 0) || !(b.fps > 0)) {
    e.why = "a frame rate is unknown (the calibration's fps); the ratio alpha is the ratio of the rates";
    return e;
  }
  const Candidate best = search_beta(a, b, a_frames, b.fps / a.fps, o);
  if (best.score.inliers < std::max(8, o.min_pairs / 2)) {
    e.why = "no offset where the two views agree (best: " + std::to_string(best.score.inliers) +
            " pairs fit one geometry); do the cameras see the object at the same time?";
    return e;
  }
  e.alpha = best.alpha;
  e.beta = subframe_beta(a, b, best, o);
  const Score s = score_pairs(plane_pairs(a, b, a_frames, e.alpha, e.beta), o.threshold_px, 1000, o.min_pairs);
  e.pairs = s.pairs;
  e.inliers = s.inliers;
  e.sampson_rms_px = s.sampson_rms_px;
  e.ok = true;
  return e;
}

}  // namespace skyfix
