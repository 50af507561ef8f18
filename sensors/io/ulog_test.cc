// Expected values come from the data set's README (shared/data/px4-ulog), which states them
// as read "with an independent minimal ULog reader", and from physics (a stationary vehicle).
#include "skyfix/sensors/io/ulog.h"

#include <gtest/gtest.h>

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/test/kit/data.h"

namespace skyfix {

TEST(ULog, RealCubeOrangeLogTopicCountsAndFirstValues) {
  SKYFIX_REQUIRE_DATA(data, "px4-ulog");
  const ULog log = ULog::read(data / "sample_log_small.ulg");
  EXPECT_EQ(log.info().at("ver_hw"), "CUBEPILOT_CUBEORANGE");
  ASSERT_NE(log.topic("vehicle_attitude"), nullptr);
  EXPECT_EQ(log.topic("vehicle_attitude")->size(), 1298u);
  EXPECT_EQ(log.topic("sensor_combined")->size(), 1298u);
  EXPECT_EQ(log.topic("vehicle_local_position")->size(), 636u);
  const ULog::Topic* gps = log.topic("vehicle_gps_position");
  ASSERT_NE(gps, nullptr);
  EXPECT_EQ(gps->size(), 32u);
  // The README's fix (63.41705 N, 10.40823 E, ~63 m, 14 satellites, eph 2.5 m) is the last,
  // converged one, to every decimal it prints.
  const std::size_t last = gps->size() - 1;
  EXPECT_NEAR(gps->value(last, "lat") * 1e-7, 63.41705, 5e-6);
  EXPECT_NEAR(gps->value(last, "lon") * 1e-7, 10.40823, 5e-6);
  EXPECT_NEAR(gps->value(last, "alt") * 1e-3, 63, 0.5);
  EXPECT_EQ(gps->value(last, "satellites_used"), 14);
  EXPECT_NEAR(gps->value(last, "eph"), 2.5, 0.05);
  for (std::size_t i = 0; i < gps->size(); ++i) EXPECT_EQ(gps->value(i, "fix_type"), 3) << "3D fix throughout";
  // The vehicle is "essentially stationary": the first fix is within a few metres of the last.
  const double dn = (gps->value(0, "lat") - gps->value(last, "lat")) * 1e-7 * 111320;
  const double de = (gps->value(0, "lon") - gps->value(last, "lon")) * 1e-7 * 111320 * std::cos(63.417 * M_PI / 180);
  EXPECT_LT(std::hypot(dn, de), 5.0);
  // Data lies in the README's boot-time window (20.3 s to 26.8 s).
  EXPECT_GE(log.topic("vehicle_attitude")->timestamp_us(0), 20000000u);
  EXPECT_LE(log.topic("vehicle_attitude")->timestamp_us(1297), 27000000u);
  // Physics: unit quaternions; a vehicle at rest feels 1 g.
  const ULog::Topic* att = log.topic("vehicle_attitude");
  const ULog::Topic* imu = log.topic("sensor_combined");
  for (std::size_t i = 0; i < att->size(); i += 100) {
    const double n = std::sqrt(std::pow(att->value(i, "q[0]"), 2) + std::pow(att->value(i, "q[1]"), 2) +
                               std::pow(att->value(i, "q[2]"), 2) + std::pow(att->value(i, "q[3]"), 2));
    EXPECT_NEAR(n, 1.0, 1e-5);
    const double g = std::sqrt(std::pow(imu->value(i, "accelerometer_m_s2[0]"), 2) +
                               std::pow(imu->value(i, "accelerometer_m_s2[1]"), 2) +
                               std::pow(imu->value(i, "accelerometer_m_s2[2]"), 2));
    EXPECT_NEAR(g, 9.81, 0.3);
  }
}

TEST(ULog, SitlLogWithGroundTruthTopics) {
  SKYFIX_REQUIRE_DATA(data, "px4-ulog");
  const ULog log = ULog::read(data / "sample_logging_tagged_and_default_params.ulg");
  EXPECT_EQ(log.info().at("ver_hw"), "PX4_SITL");
  EXPECT_EQ(log.topic("vehicle_attitude_groundtruth")->size(), 1078u);
  EXPECT_EQ(log.topic("vehicle_local_position_groundtruth")->size(), 540u);
  EXPECT_EQ(log.topic("vehicle_global_position_groundtruth")->size(), 109u);
  EXPECT_EQ(log.topic("vehicle_attitude")->size(), 1730u);
  EXPECT_EQ(log.topic("vehicle_local_position")->size(), 1268u);
  EXPECT_EQ(log.topic("vehicle_gps_position")->size(), 190u);
  EXPECT_EQ(log.topic("sensor_gps")->size(), 11u);
  const ULog::Topic* gt = log.topic("vehicle_global_position_groundtruth");
  EXPECT_NEAR(gt->value(0, "lat"), 47.39774, 5e-6);
  EXPECT_NEAR(gt->value(0, "lon"), 8.54559, 5e-6);
  const ULog::Topic* gps = log.topic("vehicle_gps_position");
  EXPECT_NEAR(gps->value(0, "alt") * 1e-3, 488, 2);
  EXPECT_THROW(gps->value(0, "latitude_deg_typo"), Error);
}

TEST(ULog, RejectsAFileThatIsNotULog) {
  EXPECT_THROW(ULog::read(std::string(SKYFIX_SOURCE_DIR) + "/README.md"), Error);
}

}  // namespace skyfix
