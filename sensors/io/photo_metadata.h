// Photo metadata: what a drone photo's EXIF and XMP say about where and how it was taken.
//
//   PhotoMetadata m = read_photo_metadata("DJI_0020.JPG");
//   if (m.lat_deg) ... *m.lat_deg, *m.gimbal_pitch_deg ...
//
// Read through exiv2. Vendor XMP understood:
//   DJI (drone-dji):   RelativeAltitude, AbsoluteAltitude, Gimbal{Yaw,Pitch,Roll}Degree,
//                      Flight{Yaw,Pitch,Roll}Degree
//   senseFly:          Height, AltitudeWGS84, AltitudeAMSL, Heading, PitchAngle, RollAngle,
//                      Latitude, Longitude, GroundSpeed
// Angles are degrees as the vendor writes them; yaw/heading is a compass heading.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "skyfix/core/base/time.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct PhotoMetadata {
  std::optional<Timestamp> capture_time;  // DateTimeOriginal + SubSec, camera clock read as UTC
  std::optional<double> lat_deg, lon_deg, alt_m;  // EXIF GPS (alt above the reference in GPSAltitudeRef)
  std::optional<double> relative_alt_m;           // above take-off (DJI RelativeAltitude, senseFly Height)
  std::optional<double> gimbal_yaw_deg, gimbal_pitch_deg, gimbal_roll_deg;
  std::optional<double> flight_yaw_deg, flight_pitch_deg, flight_roll_deg;
  std::optional<double> ground_speed_mps;
  std::optional<double> exposure_s;
  std::string make, model;
  ExifOptics optics;
};

// Throws Error when the file cannot be read; missing tags are left empty.
PhotoMetadata read_photo_metadata(const std::filesystem::path& file);
// The same from a file's bytes in memory; `name` stands for the file in messages.
PhotoMetadata read_photo_metadata(const std::uint8_t* data, std::size_t size, const std::string& name);

// A position to write into a photo's EXIF GPS block.
struct GeoTag {
  double lat_deg = 0, lon_deg = 0, alt_m = 0;  // WGS84; alt ellipsoidal (GPSAltitudeRef 0)
  std::optional<double> direction_deg;         // GPSImgDirection (true north), when known
};

// Copies `source` to `target` and writes `tag` into the copy's EXIF (GPSLatitude/Longitude as
// degrees, minutes and seconds with 1e-6 arcsec resolution, GPSAltitude in millimetres,
// GPSMapDatum WGS-84). Every other EXIF and XMP field of the photo is kept. The source is
// never opened for writing; `target` must not be `source`. Throws Error naming the file.
void write_geotagged_copy(const std::filesystem::path& source, const std::filesystem::path& target, const GeoTag& tag);

}  // namespace skyfix
