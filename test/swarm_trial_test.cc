// The swarm in the loop, as a user runs it: a simulated mapping flight becomes reference
// views; `skyfix swarm` starts a leader and a follower, one process each, each localized
// visually against the views, joined by signed UDP links on loopback, the follower's
// setpoints flying its own simulated vehicle. A short Z (12 m legs) keeps it under a minute;
// `make swarm-trial` flies the paper's 120 m (docs/results.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix ";
const std::string kConfigs = std::string(SKYFIX_SOURCE_DIR) + "/configs/swarm/";

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

double json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": ([-0-9.]+)"))) return NAN;
  return std::stod(m[1]);
}

}  // namespace

TEST(SwarmTrial, AFollowerHoldsFormationBehindAVisuallyLocalizedLeaderInTheLoop) {
  // The agents publish their poses on DDS too: loopback only, no multicast.
  setenv("CYCLONEDDS_URI",
         "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
         "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer "
         "address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>",
         1);
  testing::TempDir tmp("swarm_trial");
  std::string out;
  const auto mapping = tmp / "mapping";
  const auto db = tmp / "ref.db";
  ASSERT_EQ(testing::sh(kSkyfix + "simulate " + kConfigs + "mapping.toml --set output.path=" + mapping.string(), out),
            0)
      << out;
  ASSERT_EQ(testing::sh(kSkyfix + "db prepare -q " + kConfigs + "db_prepare.toml --set photos.path=" +
                            mapping.string() + " --set output.path=" + db.string(),
                        out),
            0)
      << out;
  const std::string both = "world=" + (mapping / "world.tif").string();
  auto paths = [&](const std::string& who) {
    return "\"vehicle." + both + "\", \"vehicle.rig=" + (mapping / "rig.toml").string() + "\", \"scale.map=" +
           db.string() + "\", \"map.path=" + db.string() + "\"" + (who == "leader" ? ", \"vehicle.length_m=12\", \"vehicle.width_m=12\"" : "");
  };
  const auto config = tmp / "trial.toml";
  std::ofstream(config) << "[swarm]\nleader = \"" << kConfigs << "leader.toml\"\nfollower = \"" << kConfigs
                        << "follower.toml\"\noutput = \"" << (tmp / "run").string() << "\"\nkey_file = \""
                        << (tmp / "swarm.key").string() << "\"\nleader_port = 14710\nfollower_port = 14720\n"
                        << "leader_set = [" << paths("leader") << "]\nfollower_set = [" << paths("follower") << "]\n";
  const testing::ShellResult r = testing::run_shell(kSkyfix + "swarm " + config.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string report = read(tmp / "run" / "formation.json");
  const double rms = json_number(report, "distance_error_rms_m");
  const double min_sep = json_number(report, "min_separation_m");
  std::printf("%s", r.output.c_str());
  EXPECT_LT(rms, 1.0) << report;           // the paper's trial: formation distance error RMS < 1 m
  EXPECT_GT(min_sep, 15.0 / 2) << report;  // never closer than D/2
  // Each agent's own visual fixes, position and the pitch and roll from the homography.
  const std::string follower_report = report.substr(report.find("\"followers\""));
  for (const std::string* agent : {&report, &follower_report}) {  // the leader's comes first
    EXPECT_LT(json_number(*agent, "fix_p90_m"), 0.5) << report;
    EXPECT_LT(json_number(*agent, "tilt_p90_deg"), 0.5) << report;
  }
  EXPECT_TRUE(std::filesystem::exists(tmp / "run" / "formation.png"));
  // The handshake, and links that accepted every agent: nothing forged or unsigned.
  const std::string leader_log = read(tmp / "run" / "leader.log"), follower_log = read(tmp / "run" / "f1.log");
  EXPECT_NE(leader_log.find("'f1' confirmed"), std::string::npos) << leader_log;
  EXPECT_NE(leader_log.find("every follower confirmed: go"), std::string::npos) << leader_log;
  EXPECT_NE(follower_log.find("vehicle: following"), std::string::npos) << follower_log;
  for (const auto* bad : {"forged", "unsigned", "malformed"}) {
    EXPECT_EQ(leader_log.find(bad), std::string::npos) << leader_log;
    EXPECT_EQ(follower_log.find(bad), std::string::npos) << follower_log;
  }
}

}  // namespace skyfix
