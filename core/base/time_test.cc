#include "skyfix/core/base/time.h"

#include <gtest/gtest.h>

namespace skyfix {
namespace {

TEST(Time, UtcCalendarTimesAndIso8601) {
  EXPECT_EQ(utc_ns(1970, 1, 1), 0);
  EXPECT_EQ(utc_ns(2000, 3, 1) / 1000000000, 951868800);  // after a leap day of a century year
  EXPECT_EQ(*parse_iso8601_utc("2026-06-01T10:00:00Z"), utc_ns(2026, 6, 1, 10));
  EXPECT_EQ(*parse_iso8601_utc("2026-06-01T10:00:00.25Z"), utc_ns(2026, 6, 1, 10) + 250000000);
  EXPECT_EQ(*parse_iso8601_utc("2026-06-01T10:00:00+00:00"), utc_ns(2026, 6, 1, 10));
  for (const char* bad : {"2026-06-01 10:00:00", "2026-06-01T10:00:00", "2026-06-01T10:00:00+02:00",
                          "2026-13-01T10:00:00Z", "2026-06-01T10:00:00.Z", "yesterday"})
    EXPECT_FALSE(parse_iso8601_utc(bad)) << bad;
}

TEST(Time, GpsWeekTimeBothWays) {
  // pymavlink's test log (test/data/dataflash): GWk 1973, GMS 6448000 with 18 leap seconds is
  // 2017-10-29T01:47:10Z (1980-01-06 + 1973 weeks = 2017-10-29T00:00:00 GPS; + 6448 s - 18 s).
  EXPECT_EQ(utc_from_gps_week(1973, 6'448'000), utc_ns(2017, 10, 29, 1, 47, 10));
  const GpsWeekTime g = gps_week_time(utc_ns(2017, 10, 29, 1, 47, 10));
  EXPECT_EQ(g.week, 1973);
  EXPECT_EQ(g.ms, 6'448'000);
  EXPECT_EQ(gps_week_time(utc_ns(1980, 1, 6), 0).week, 0);
}

}  // namespace
}  // namespace skyfix
