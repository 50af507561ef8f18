// Multi-camera reconstruction on drone-tracking dataset 3 (../shared/data/drone-tracking):
// six unsynchronized consumer cameras with unknown poses, manual 2D labels, an RTK track with no
// time stamps. From the labels and intrinsics only; the survey of the camera centres used in one
// run and not in the other. Figures in docs/results.md ("Ground stereo tracker").
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>

#include "skyfix/estimators/ground/multiview_job.h"
#include "skyfix/test/kit/data.h"

namespace skyfix {
namespace {

MultiviewJobResult run(const MultiviewDataset& d, const std::string& surveyed, const std::vector<SyncEstimate>& sync) {
  MultiviewJobOptions o;
  o.surveyed = surveyed;
  o.reconstruction.given_sync = sync;
  static const auto t0 = std::chrono::steady_clock::now();
  o.reconstruction.progress = [](const std::string& s) {
    std::printf("  %6.1f s  %s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                s.c_str());
  };
  MultiviewJobResult r = run_multiview_job(d, o);
  std::printf("%s", multiview_report_json(d, r).c_str());
  return r;
}

TEST(MultiviewData, Dataset3FromTheLabelsAloneWithAndWithoutTheSurvey) {
  SKYFIX_REQUIRE_DATA(root, "drone-tracking");
  const MultiviewDataset d = read_multiview_dataset(root / "dataset3");
  ASSERT_EQ(d.cameras.size(), 6u);
  ASSERT_FALSE(d.sync_beta.empty());

  const MultiviewJobResult with = run(d, "on", {});
  const auto& m = with.reconstruction;
  std::vector<SyncEstimate> searched;
  for (std::size_t c = 0; c < d.cameras.size(); ++c) {
    const auto& cam = m.cameras[c];
    ASSERT_TRUE(cam.sync.ok) << cam.id << ": " << cam.sync.why;
    EXPECT_TRUE(cam.posed) << cam.id << ": " << cam.why;
    searched.push_back(cam.sync);
    if (static_cast<int>(c) == m.reference) continue;
    searched.back().alpha = cam.searched_alpha, searched.back().beta = cam.searched_beta;
    // Compared at the middle of the frames where the camera sees the drone: the tables give
    // alpha to 4 decimals, which alone is up to a frame at the ends of a 20000-frame video.
    // The pairwise search, from two views: within a frame for every camera that follows one
    // linear time map (how far its map had to bend says so). The Mate 7, which recorded at a
    // variable frame rate (upstream's warning), bends to the 3-frame limit, and its pairwise
    // search comes out about 2 frames off.
    const SyncTableError s =
        sync_table_error(d.cameras[c], searched.back(), d.sync_alpha[m.reference][c], d.sync_beta[m.reference][c]);
    if (cam.time_bend_frames < 2.5) {
      EXPECT_LT(std::abs(s.middle), 1.0) << cam.id;
    }
    // Refined against the trajectory of all six: within one frame, every camera.
    const SyncTableError e =
        sync_table_error(d.cameras[c], cam.sync, d.sync_alpha[m.reference][c], d.sync_beta[m.reference][c]);
    EXPECT_LT(std::abs(e.middle), 1.0) << cam.id;
    std::printf("%s: sync against the table at the middle: search %+.2f, refined %+.2f frames\n", cam.id.c_str(),
                s.middle, e.middle);
  }
  // The survey's rows are not in cameras.txt order: the fit finds which row is which camera.
  ASSERT_TRUE(m.metric);
  for (std::size_t c = 0; c < d.cameras.size(); ++c) EXPECT_LT(with.surveyed_error_m[c], 1.0) << m.cameras[c].id;
  ASSERT_TRUE(with.aligned);
  EXPECT_LT(with.alignment.median_m, 0.5);
  EXPECT_LT(with.alignment.p90_m, 1.0);
  EXPECT_NEAR(with.alignment.scale, 1.0, 0.02);  // metric already: the alignment hardly scales
  EXPECT_GT(with.points.size(), 15000u);

  const MultiviewJobResult without = run(d, "off", searched);
  ASSERT_FALSE(without.reconstruction.metric);
  ASSERT_TRUE(without.aligned);
  EXPECT_LT(without.alignment.median_m, 0.5);
  EXPECT_LT(without.alignment.p90_m, 1.0);
}

// Another camera set, as a researcher brings one: dataset 3 without its survey, with each one of
// its cameras removed in turn (so the reference, the first pair and the variable-rate Mate 7
// change), and with every calibration perturbed. Measured against the RTK track, across it
// (the track has no time stamps). Figures in docs/results.md.
MultiviewJobResult run_quiet(const MultiviewDataset& d) {
  MultiviewJobOptions o;
  o.surveyed = "off";
  return run_multiview_job(d, o);
}

// Parameter: the camera removed (0-5), or 6 for none. One test each, so that ctest runs them side
// by side.
class Dataset3WithoutTheSurvey : public ::testing::TestWithParam<int> {};

TEST_P(Dataset3WithoutTheSurvey, AndWithAnyOneCameraRemoved) {
  SKYFIX_REQUIRE_DATA(root, "drone-tracking");
  MultiviewDataset d = read_multiview_dataset(root / "dataset3");
  d.surveyed_centres.clear();
  d.sync_alpha.clear(), d.sync_beta.clear();
  const auto drop = static_cast<std::size_t>(GetParam());
  std::string what = "all six cameras";
  if (drop < d.cameras.size()) {
    what = "without " + d.cameras[drop].id;
    d.cameras.erase(d.cameras.begin() + static_cast<long>(drop));
  }
  const MultiviewJobResult r = run_quiet(d);
  ASSERT_TRUE(r.aligned) << what << ": " << r.refused;
  int posed = 0;
  for (const auto& c : r.reconstruction.cameras) posed += c.posed;
  std::printf("dataset 3 %-14s no survey: %d of %zu cameras posed, reprojection %.2f px, distance to the track "
              "median %.3f m, p90 %.3f m (%.0f s)\n",
              what.c_str(), posed, d.cameras.size(), r.reconstruction.reprojection_rms_px, r.alignment.median_m,
              r.alignment.p90_m, r.seconds);
  EXPECT_EQ(posed, static_cast<int>(d.cameras.size())) << what;
  EXPECT_LT(r.alignment.median_m, 0.12) << what;  // measured 0.067-0.094 m; the issue asks 0.2 m
  EXPECT_LT(r.reconstruction.reprojection_rms_px, 3.0) << what;
}

INSTANTIATE_TEST_SUITE_P(MultiviewData, Dataset3WithoutTheSurvey, ::testing::Range(0, 7));

TEST(MultiviewData, Dataset3WithEveryCalibrationPerturbed) {
  SKYFIX_REQUIRE_DATA(root, "drone-tracking");
  MultiviewDataset d = read_multiview_dataset(root / "dataset3");
  d.surveyed_centres.clear();
  // What a calibration from another session may be off by: focal length 2 %, the principal
  // point 10 px, k1 by 0.02; each camera a different way.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& c : d.cameras) {
    const auto& m = *c.camera;
    auto dist = m.distortion();
    if (!dist.empty()) dist[0] += 0.02 * u(rng);
    const double s = 1 + 0.02 * u(rng);
    c.camera = make_camera(m.model(), m.width(), m.height(), s * m.fx(), s * m.fy(), m.cx() + 10 * u(rng),
                           m.cy() + 10 * u(rng), dist);
  }
  const MultiviewJobResult r = run_quiet(d);
  for (const auto& c : r.reconstruction.cameras)
    std::printf("  %s: %s, reprojection %.2f px, focal %.4f of the perturbed calibration's %s\n", c.id.c_str(),
                c.posed ? "posed" : "not posed", c.reprojection_rms_px, c.focal_scale, c.why.c_str());
  ASSERT_TRUE(r.aligned) << r.refused;
  std::printf("dataset 3, calibrations perturbed, no survey: reprojection %.2f px, distance to the track median "
              "%.3f m, p90 %.3f m\n",
              r.reconstruction.reprojection_rms_px, r.alignment.median_m, r.alignment.p90_m);
  for (const auto& c : r.reconstruction.cameras) EXPECT_TRUE(c.posed) << c.id << ": " << c.why;
  EXPECT_LT(r.alignment.median_m, 0.15);  // measured 0.116 m; the issue asks 0.2 m
}

}  // namespace
}  // namespace skyfix
