#include "skyfix/sensors/io/photo_metadata.h"

#include <gtest/gtest.h>

#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/data.h"

namespace skyfix {

// The data set's exif_xmp.csv was written by exiftool from the same files: an independent reader.
TEST(PhotoMetadata, BrightonBeachGpsGimbalAndRelativeAltitudeEqualTheDataSetCsv) {
  SKYFIX_REQUIRE_DATA(data, "brighton-beach");
  const CsvTable t = CsvTable::read(data / "exif_xmp.csv");
  ASSERT_EQ(t.rows(), 18u);
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const auto file = data / t.cell(r, t.require_column("SourceFile"));
    SCOPED_TRACE(file.string());
    const PhotoMetadata m = read_photo_metadata(file);
    auto col = [&](const char* c) { return *t.number(r, t.require_column(c)); };
    ASSERT_TRUE(m.lat_deg && m.lon_deg && m.alt_m && m.relative_alt_m);
    EXPECT_NEAR(*m.lat_deg, col("GPSLatitude"), 1e-9);
    EXPECT_NEAR(*m.lon_deg, col("GPSLongitude"), 1e-9);
    EXPECT_NEAR(*m.alt_m, col("GPSAltitude"), 1e-3);
    EXPECT_NEAR(*m.relative_alt_m, col("RelativeAltitude"), 1e-9);
    EXPECT_NEAR(*m.gimbal_yaw_deg, col("GimbalYawDegree"), 1e-9);
    EXPECT_NEAR(*m.gimbal_pitch_deg, col("GimbalPitchDegree"), 1e-9);
    EXPECT_NEAR(*m.gimbal_roll_deg, col("GimbalRollDegree"), 1e-9);
    EXPECT_NEAR(*m.flight_yaw_deg, col("FlightYawDegree"), 1e-9);
    EXPECT_NEAR(*m.flight_pitch_deg, col("FlightPitchDegree"), 1e-9);
    EXPECT_NEAR(*m.flight_roll_deg, col("FlightRollDegree"), 1e-9);
    EXPECT_NEAR(*m.exposure_s, col("ExposureTime"), 1e-6);
    EXPECT_EQ(m.model, "FC300S");
  }
}

TEST(PhotoMetadata, SenecaSenseFlyAttitudeAndHeightEqualTheDataSetCsv) {
  SKYFIX_REQUIRE_DATA(data, "seneca");
  const CsvTable t = CsvTable::read(data / "exif_xmp.csv");
  ASSERT_GE(t.rows(), 60u);
  for (std::size_t r = 0; r < t.rows(); r += 7) {
    const PhotoMetadata m = read_photo_metadata(data / t.cell(r, t.require_column("SourceFile")));
    auto col = [&](const char* c) { return *t.number(r, t.require_column(c)); };
    EXPECT_NEAR(*m.relative_alt_m, col("Height"), 1e-9);
    EXPECT_NEAR(*m.flight_yaw_deg, col("Heading"), 1e-9);
    EXPECT_NEAR(*m.flight_pitch_deg, col("PitchAngle"), 1e-9);
    EXPECT_NEAR(*m.flight_roll_deg, col("RollAngle"), 1e-9);
    EXPECT_NEAR(*m.lat_deg, col("Latitude"), 1e-6);
    EXPECT_NEAR(*m.lon_deg, col("Longitude"), 1e-6);
    // Intrinsics from EXIF for the downscaled 1200 px frames (README: ~833 px).
    EXPECT_NEAR(camera_from_exif(m.optics, 1200, 900)->fx(), 833.0, 1.0);
  }
}

}  // namespace skyfix
