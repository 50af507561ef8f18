// The a contrario criterion: random matches are not meaningful (the false-alarm bound holds),
// true ones are, and the test is monotonic in what it should be.
#include "skyfix/estimators/geometry/a_contrario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace skyfix {
namespace {

// Residuals of n matches whose targets are uniform in a w x h image, against a fixed prediction
// that is itself uniform: the null hypothesis, drawn exactly.
std::vector<double> random_residuals(std::mt19937& rng, int n, double w, double h) {
  std::uniform_real_distribution<double> x(0, w), y(0, h);
  std::vector<double> e(n);
  for (auto& v : e) v = std::hypot(x(rng) - x(rng), y(rng) - y(rng));
  return e;
}

}  // namespace

TEST(AContrario, RandomMatchesRarelyPassAndNeverAtTheThousandthBound) {
  std::mt19937 rng(7);
  int below_tenth = 0, below_eps = 0;
  const int trials = 2000;
  for (int i = 0; i < trials; ++i) {
    const auto r = a_contrario_nfa(random_residuals(rng, 200, 512, 512), 4, 1, 512.0 * 512.0, 1);
    below_tenth += r.log10_nfa <= -1;
    below_eps += r.log10_nfa <= -3;
  }
  // NFA <= eps bounds the expected number of false alarms by eps per test.
  EXPECT_LE(below_tenth, trials / 10) << "NFA <= 0.1: at most 0.1 false alarms per test";
  EXPECT_LE(below_eps, 2) << "NFA <= 1e-3: at most 2 of 2000";
}

TEST(AContrario, TwentyInliersAtOnePixelAmongTwoHundredAreMeaningful) {
  std::mt19937 rng(3);
  auto e = random_residuals(rng, 180, 512, 512);
  std::normal_distribution<double> n(0, 0.7);
  for (int i = 0; i < 20; ++i) e.push_back(std::hypot(n(rng), n(rng)));
  const auto r = a_contrario_nfa(e, 4, 1, 512.0 * 512.0, 6);
  EXPECT_LT(r.log10_nfa, -10);
  EXPECT_GE(r.k, 18);
  EXPECT_LE(r.k, 24);
  EXPECT_LT(r.threshold_px, 5);
}

TEST(AContrario, MoreTestsOrMoreMatchesMakeTheSameInliersLessMeaningful) {
  std::vector<double> e(10, 1.0);
  for (int i = 0; i < 90; ++i) e.push_back(100 + 7 * i);  // outliers spread over the tile (up to 723 px)
  const double base = a_contrario_nfa(e, 4, 1, 512.0 * 512.0, 1).log10_nfa;
  EXPECT_NEAR(a_contrario_nfa(e, 4, 1, 512.0 * 512.0, 100).log10_nfa, base + 2, 1e-9) << "N_tests multiplies";
  auto more = e;
  for (int i = 0; i < 400; ++i) more.push_back(300 + i);  // more outliers
  EXPECT_GT(a_contrario_nfa(more, 4, 1, 512.0 * 512.0, 1).log10_nfa, base);
  std::vector<double> tighter(e);
  for (int i = 0; i < 10; ++i) tighter[i] = 0.5;
  EXPECT_LT(a_contrario_nfa(tighter, 4, 1, 512.0 * 512.0, 1).log10_nfa, base);
}

// A frame of which a fifth lies on the map: 200 matches, their targets anywhere in the
// 512 px tile; the model puts 40 frame points on the tile, 10 of them true (0.7 px), and the
// other 160 off it. Counting only the 40 (the matches the model puts where the map has data)
// makes the 10 meaningful; counting all 200 dilutes them. Random matches stay below the bound
// whichever subset counts, as long as the subset is chosen from the frame points alone.
TEST(AContrario, CountingOnlyTheMatchesTheModelPutsOnTheMapKeepsThemMeaningful) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> in(0, 512), off(600, 2500);
  std::normal_distribution<float> noise(0, 0.7f);
  auto draw = [&](int true_matches, std::vector<double>& e, std::vector<cv::Point2f>& targets,
                  std::vector<cv::Point2f>& predicted, std::vector<unsigned char>& counted) {
    e.clear(), targets.clear(), predicted.clear(), counted.clear();
    for (int i = 0; i < 200; ++i) {
      const bool on_map = i < 40;
      const cv::Point2f p = on_map ? cv::Point2f(in(rng), in(rng)) : cv::Point2f(off(rng), in(rng));
      const cv::Point2f t = i < true_matches ? p + cv::Point2f(noise(rng), noise(rng)) : cv::Point2f(in(rng), in(rng));
      predicted.push_back(p);
      targets.push_back(t);
      e.push_back(std::hypot(double(p.x - t.x), double(p.y - t.y)));
      counted.push_back(on_map);
    }
  };
  std::vector<double> e;
  std::vector<cv::Point2f> targets, predicted;
  std::vector<unsigned char> counted;
  draw(10, e, targets, predicted, counted);
  const double area = 512.0 * 512.0;
  const double all = a_contrario_nfa(e, targets, predicted, 4, 1, area, 1).log10_nfa;
  const double on_map = a_contrario_nfa(e, targets, predicted, 4, 1, area, 1, -20, counted).log10_nfa;
  EXPECT_LT(on_map, -3) << "10 true matches among the 40 on the map";
  EXPECT_LT(on_map, all - 2);
  int below_eps = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    draw(0, e, targets, predicted, counted);
    below_eps += a_contrario_nfa(e, targets, predicted, 4, 1, area, 1, -20, counted).log10_nfa <= -3;
  }
  EXPECT_LE(below_eps, 1) << "NFA <= 1e-3: at most 1 of 1000 by chance";
  EXPECT_TRUE(std::isinf(a_contrario_nfa(e, targets, predicted, 4, 1, area, 1, -20,
                                         std::vector<unsigned char>(200, 0)).log10_nfa))
      << "none counted";
}

// Fixed-model (guided) matches in a 12 px disc, judged with their keypoints' agreement: a match
// counts only if it agrees, which under the null hypothesis it does with probability p. Random
// matches whose agreement is drawn at that p stay below the bound; 20 of 40 that land anywhere
// in the disc but agree are meaningful at p = 0.1, and not when they agree no more often than
// chance says (p = 0.4).
TEST(AContrario, KeypointAgreementIsEvidenceOnlyBeyondItsChance) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> disc(-12, 12);
  std::uniform_real_distribution<double> u(0, 1);
  const double area = M_PI * 12 * 12;
  auto draw = [&](int n, double p_agree, int forced_agree, std::vector<double>& e, std::vector<cv::Point2f>& targets,
                  std::vector<cv::Point2f>& predicted) {
    e.clear(), targets.clear(), predicted.clear();
    for (int i = 0; i < n; ++i) {
      cv::Point2f d;
      do d = cv::Point2f(disc(rng), disc(rng)); while (std::hypot(d.x, d.y) > 12);
      const cv::Point2f p(40.0f * i, 0);
      predicted.push_back(p);
      targets.push_back(p + d);
      const bool agrees = i < forced_agree || u(rng) < p_agree;
      e.push_back(agrees ? std::hypot(double(d.x), double(d.y)) : INFINITY);
    }
  };
  std::vector<double> e;
  std::vector<cv::Point2f> targets, predicted;
  int below_eps = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    draw(40, 0.1, 0, e, targets, predicted);
    below_eps += a_contrario_nfa(e, targets, predicted, 0, 1, area, 1, -20, {}, 0.1).log10_nfa <= -3;
  }
  EXPECT_LE(below_eps, 1) << "NFA <= 1e-3: at most 1 of 1000 by chance";
  draw(40, 0, 20, e, targets, predicted);
  EXPECT_LT(a_contrario_nfa(e, targets, predicted, 0, 1, area, 1, -20, {}, 0.1).log10_nfa, -5);
  EXPECT_GT(a_contrario_nfa(e, targets, predicted, 0, 1, area, 1, -20, {}, 0.4).log10_nfa, -3);
}

TEST(AContrario, TooFewMatchesAreNeverMeaningful) {
  EXPECT_TRUE(std::isinf(a_contrario_nfa({0.1, 0.1, 0.1, 0.1}, 4, 1, 1e5, 1).log10_nfa));
  EXPECT_TRUE(std::isinf(a_contrario_nfa({}, 4, 1, 1e5, 1).log10_nfa));
}

}  // namespace skyfix
