// How well a swarm held its formation, from each agent's truth (and its own estimate), for
// `skyfix swarm`'s report and plot.
//
// Tracks are CSV files with timestamp_ns, east_m, north_m (UTM, one zone) and heading_deg:
// what vehicle_sim's `truth` output and a csv_sink write. A follower's reference is its slot
// by eq. 3 with the leader's true position and heading (estimators/swarm/formation.h), the
// leader interpolated at the follower's sample times. Per follower:
//   distance error  = | |X_F - X_L| - |slot offset| |   (the paper's formation distance error)
//   slot error      = |X_F - slot|                      (includes the lag behind a turning slot)
//   separation      = min over samples of the distance to the leader and to every other follower
// Only samples after `from` (the leader's take-off) count.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/estimators/swarm/formation.h"

namespace skyfix {

class GeoRaster;

struct AgentSample {
  Timestamp t = 0;
  Eigen::Vector2d en = Eigen::Vector2d::Zero();  // UTM east, north
  double heading_deg = NAN;
  double pitch_deg = NAN, roll_deg = NAN;
};

// Reads timestamp_ns, east_m, north_m and (when present) heading_deg, pitch_deg, roll_deg; rows
// whose status is not "ok" are skipped. Throws Error naming the file.
std::vector<AgentSample> read_agent_track(const std::filesystem::path& file);

struct AgentTracks {
  std::string name;
  std::vector<AgentSample> truth, estimate;  // estimate: the agent's own localization (may be empty)
  FormationOptions slot;                     // followers: their place in the formation
};

// An agent's own estimate against its truth, at the estimate's times: the position error and
// the tilt error (the hypotenuse of the pitch and roll errors, where both carry them).
struct OwnFixError {
  double p50_m = NAN, p90_m = NAN;
  double tilt_p50_deg = NAN, tilt_p90_deg = NAN;
  std::string json() const;
  std::string text() const;
};

struct FollowerFormation {
  std::string name;
  int samples = 0;
  double distance_rms_m = NAN, distance_max_m = NAN;
  double slot_rms_m = NAN, slot_p50_m = NAN, slot_max_m = NAN;
  OwnFixError fix;
};

struct FormationReport {
  Timestamp from = 0;
  OwnFixError leader_fix;
  double min_separation_m = NAN;
  std::string min_separation_between;
  std::vector<FollowerFormation> followers;
  std::string to_json() const;
  std::string to_text() const;
};

// `from`: the first time that counts (kTimestampMin: all).
FormationReport evaluate_formation(const AgentTracks& leader, const std::vector<AgentTracks>& followers,
                                   Timestamp from = kTimestampMin);

// The paper's Fig. 11: every agent's true path (solid) and its own estimate (thin), over `map`
// when given, with a scale bar and the figures of `report`.
cv::Mat plot_formation(const AgentTracks& leader, const std::vector<AgentTracks>& followers,
                       const FormationReport& report, const GeoRaster* map = nullptr, int size_px = 1200);

}  // namespace skyfix
