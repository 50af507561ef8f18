// The ground stereo tracker paper's comparison on the simulated cage (sensors/sim/cage.h): an SVR per axis trained
// on synchronized pixel pairs and motion capture, against triangulation of the same pairs, on
// the seed's 20 % test split. 1 px of detection noise.
#include "skyfix/estimators/ground/svr_mapper.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "skyfix/core/base/diagnostics.h"

#include "skyfix/estimators/ground/triangulation.h"
#include "skyfix/sensors/sim/cage.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

struct Pairs {
  std::vector<Eigen::VectorXd> pixels;
  std::vector<Eigen::Vector3d> truth;
  std::vector<std::vector<TriangulationView>> views;
};

// Camera 0's frames with camera 1's detection at the same time (its clock offset known, as the
// sync gives it), linear between its two frames; truth from motion capture at camera 0's
// nominal time (the exposure jitter is in it, as it would be).
Pairs synced_pairs(const sim::CageSim& s) {
  std::vector<const sim::CageFrame*> c0, c1;
  for (const auto& f : s.frames) (f.camera == 0 ? c0 : c1).push_back(&f);
  std::sort(c1.begin(), c1.end(), [](auto a, auto b) { return a->t_s < b->t_s; });
  const double offset = s.options.clock_offset_s[1] - s.options.clock_offset_s[0];
  Pairs p;
  for (const auto* f : c0) {
    if (!std::isfinite(f->pixel.x())) continue;
    const double t1 = f->t_s + offset;  // camera 1's clock
    const auto it = std::lower_bound(c1.begin(), c1.end(), t1, [](auto a, double t) { return a->t_s < t; });
    if (it == c1.begin() || it == c1.end()) continue;
    const auto* b = *it;
    const auto* a = *(it - 1);
    if (!std::isfinite(a->pixel.x()) || !std::isfinite(b->pixel.x())) continue;
    const double w = (t1 - a->t_s) / (b->t_s - a->t_s);
    const Eigen::Vector2d px1 = (1 - w) * a->pixel + w * b->pixel;
    Eigen::VectorXd x(4);
    x << f->pixel, px1;
    p.pixels.push_back(x);
    p.truth.push_back(s.position(f->t_s - s.options.clock_offset_s[0]));
    std::vector<TriangulationView> v(2);
    v[0].camera = s.cameras[0].model, v[0].centre = s.cameras[0].centre, v[0].pixel = f->pixel;
    v[1].camera = s.cameras[1].model, v[1].centre = s.cameras[1].centre, v[1].pixel = px1;
    p.views.push_back(v);
  }
  return p;
}

// Measured (docs/results.md): the seed's C = 1000 gives 12.4 mm where triangulation gives
// 10.6 mm; C = 100 gives 10.7 mm. At 1 px the geometry itself (0.72 m baseline, f = 360 px, up
// to 1.7 m) leaves about 10 mm: the seed's 10 mm is not reached here at this noise.
TEST(SvrMapper, SeedProtocolOnTheSimulatedCageComesWithinAThirdOfTriangulation) {
  sim::CageOptions o;
  o.duration_s = 60;  // 1800 frames per camera (training takes about 25 s)
  const sim::CageSim s = sim::simulate_cage(o);
  const Pairs p = synced_pairs(s);
  ASSERT_GT(p.pixels.size(), 1500u);
  SvrMapper model;
  const MapperEvaluation e = evaluate_80_20(p.pixels, p.truth, {}, 1, &model);
  EXPECT_EQ(e.test, static_cast<int>(p.pixels.size()) - e.train);
  // Triangulation of the same test pairs.
  double se = 0;
  int n = 0;
  for (std::size_t k : e.test_indices) {
    const TriangulatedPoint t = triangulate(p.views[k]);
    if (!t.ok) continue;
    se += (t.position - p.truth[k]).squaredNorm();
    ++n;
  }
  const double tri = std::sqrt(se / n);
  std::printf("SVR RMSE %.1f mm (x %.1f, y %.1f, z %.1f) on %d test pairs; triangulation %.1f mm\n", 1e3 * e.rmse_m,
              1e3 * e.rmse_axis_m.x(), 1e3 * e.rmse_axis_m.y(), 1e3 * e.rmse_axis_m.z(), e.test, 1e3 * tri);
  EXPECT_EQ(n, e.test);
  EXPECT_LT(tri, 0.015);
  EXPECT_LT(e.rmse_m, 1.33 * tri);
}

TEST(SvrMapper, AModelSavedAndLoadedPredictsTheSame) {
  sim::CageOptions o;
  o.duration_s = 10;
  const sim::CageSim s = sim::simulate_cage(o);
  const Pairs p = synced_pairs(s);
  const SvrMapper m = SvrMapper::train(p.pixels, p.truth);
  testing::TempDir dir("svr");
  m.save(dir / "m.yml");
  const SvrMapper n = SvrMapper::load(dir / "m.yml");
  for (std::size_t k = 0; k < p.pixels.size(); k += 50)
    EXPECT_LT((m.predict(p.pixels[k]) - n.predict(p.pixels[k])).norm(), 1e-9);
  std::ofstream(dir / "bad.yml") << "%YAML:1.0\nkind: other\n";
  EXPECT_THROW(SvrMapper::load(dir / "bad.yml"), Error);
}

}  // namespace
}  // namespace skyfix
