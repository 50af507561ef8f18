// A pipeline's trajectory CSV scored against a simulated dataset's truth.csv (tests linking
// skyfix::estimators).
#pragma once

#include <filesystem>

#include "skyfix/estimators/evaluation/trajectory.h"

namespace skyfix::testing {

inline TrajectoryMetrics score(const std::filesystem::path& dataset, const std::filesystem::path& estimate) {
  int zone = 0;
  const auto truth = read_trajectory_csv(dataset / "truth.csv", zone);
  return evaluate_trajectory(truth, read_trajectory_csv(estimate, zone));
}

}  // namespace skyfix::testing
