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

TEST(AContrario, TooFewMatchesAreNeverMeaningful) {
  EXPECT_TRUE(std::isinf(a_contrario_nfa({0.1, 0.1, 0.1, 0.1}, 4, 1, 1e5, 1).log10_nfa));
  EXPECT_TRUE(std::isinf(a_contrario_nfa({}, 4, 1, 1e5, 1).log10_nfa));
}

}  // namespace skyfix
