#include "skyfix/sensors/io/photo_metadata.h"

#include <exiv2/exiv2.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <mutex>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/image_folder.h"

namespace skyfix {
namespace {

void register_vendor_namespaces() {
  static std::once_flag once;
  std::call_once(once, [] {
    Exiv2::XmpParser::initialize();
    Exiv2::XmpProperties::registerNs("http://www.dji.com/drone-dji/1.0/", "drone-dji");
    Exiv2::XmpProperties::registerNs("http://ns.sensefly.com/sensefly/1.0/", "sensefly");
    // exiv2 keeps registered namespaces until they are unregistered: release them at exit.
    std::atexit([] { Exiv2::XmpProperties::unregisterNs(); });
  });
}

std::optional<double> exif_number(const Exiv2::ExifData& d, const char* key) {
  auto it = d.findKey(Exiv2::ExifKey(key));
  if (it == d.end() || it->count() == 0) return std::nullopt;
  return static_cast<double>(it->toFloat(0));
}

// EXIF GPS degrees/minutes/seconds rationals with an N/S or E/W reference.
std::optional<double> gps_degrees(const Exiv2::ExifData& d, const char* key, const char* ref_key, char negative) {
  auto it = d.findKey(Exiv2::ExifKey(key));
  if (it == d.end() || it->count() < 3) return std::nullopt;
  const double v = it->toFloat(0) + it->toFloat(1) / 60.0 + it->toFloat(2) / 3600.0;
  auto ref = d.findKey(Exiv2::ExifKey(ref_key));
  return (ref != d.end() && !ref->toString().empty() && ref->toString()[0] == negative) ? -v : v;
}

std::optional<double> xmp_number(const Exiv2::XmpData& x, const char* key) {
  auto it = x.findKey(Exiv2::XmpKey(key));
  if (it == x.end()) return std::nullopt;
  try {
    return std::stod(it->toString());
  } catch (...) {
    return std::nullopt;
  }
}

std::string exif_string(const Exiv2::ExifData& d, const char* key) {
  auto it = d.findKey(Exiv2::ExifKey(key));
  return it == d.end() ? std::string() : it->toString();
}

}  // namespace

namespace {
// The tags of an opened image; Exiv2 errors propagate.
PhotoMetadata metadata_of(Exiv2::Image& image) {
  PhotoMetadata m;
  {
    image.readMetadata();
    const Exiv2::ExifData& e = image.exifData();
    const Exiv2::XmpData& x = image.xmpData();

    std::string dt = exif_string(e, "Exif.Photo.DateTimeOriginal");
    if (dt.empty()) dt = exif_string(e, "Exif.Image.DateTime");
    if (!dt.empty()) m.capture_time = parse_exif_datetime(dt, exif_string(e, "Exif.Photo.SubSecTimeOriginal"));

    m.lat_deg = gps_degrees(e, "Exif.GPSInfo.GPSLatitude", "Exif.GPSInfo.GPSLatitudeRef", 'S');
    m.lon_deg = gps_degrees(e, "Exif.GPSInfo.GPSLongitude", "Exif.GPSInfo.GPSLongitudeRef", 'W');
    if (auto alt = exif_number(e, "Exif.GPSInfo.GPSAltitude")) {
      auto ref = exif_number(e, "Exif.GPSInfo.GPSAltitudeRef");
      m.alt_m = (ref && *ref == 1) ? -*alt : *alt;
    }
    m.exposure_s = exif_number(e, "Exif.Photo.ExposureTime");
    m.make = exif_string(e, "Exif.Image.Make");
    m.model = exif_string(e, "Exif.Image.Model");
    m.optics.focal_mm = exif_number(e, "Exif.Photo.FocalLength");
    m.optics.focal_35mm = exif_number(e, "Exif.Photo.FocalLengthIn35mmFilm");
    m.optics.focal_plane_x_res = exif_number(e, "Exif.Photo.FocalPlaneXResolution");
    if (auto u = exif_number(e, "Exif.Photo.FocalPlaneResolutionUnit")) m.optics.focal_plane_unit = static_cast<int>(*u);
    if (auto w = exif_number(e, "Exif.Photo.PixelXDimension")) m.optics.native_width = static_cast<int>(*w);
    if (auto h = exif_number(e, "Exif.Photo.PixelYDimension")) m.optics.native_height = static_cast<int>(*h);

    // DJI
    m.relative_alt_m = xmp_number(x, "Xmp.drone-dji.RelativeAltitude");
    m.gimbal_yaw_deg = xmp_number(x, "Xmp.drone-dji.GimbalYawDegree");
    m.gimbal_pitch_deg = xmp_number(x, "Xmp.drone-dji.GimbalPitchDegree");
    m.gimbal_roll_deg = xmp_number(x, "Xmp.drone-dji.GimbalRollDegree");
    m.flight_yaw_deg = xmp_number(x, "Xmp.drone-dji.FlightYawDegree");
    m.flight_pitch_deg = xmp_number(x, "Xmp.drone-dji.FlightPitchDegree");
    m.flight_roll_deg = xmp_number(x, "Xmp.drone-dji.FlightRollDegree");
    // senseFly: the camera is fixed to the airframe, so flight angles are the camera's.
    if (auto h = xmp_number(x, "Xmp.sensefly.Height")) m.relative_alt_m = h;
    if (auto v = xmp_number(x, "Xmp.sensefly.Heading")) m.flight_yaw_deg = v;
    if (auto v = xmp_number(x, "Xmp.sensefly.PitchAngle")) m.flight_pitch_deg = v;
    if (auto v = xmp_number(x, "Xmp.sensefly.RollAngle")) m.flight_roll_deg = v;
    if (auto v = xmp_number(x, "Xmp.sensefly.GroundSpeed")) m.ground_speed_mps = v;
    if (!m.lat_deg) m.lat_deg = xmp_number(x, "Xmp.sensefly.Latitude");
    if (!m.lon_deg) m.lon_deg = xmp_number(x, "Xmp.sensefly.Longitude");
    if (!m.alt_m) m.alt_m = xmp_number(x, "Xmp.sensefly.AltitudeWGS84");
  }
  return m;
}
}  // namespace

PhotoMetadata read_photo_metadata(const std::filesystem::path& file) {
  register_vendor_namespaces();
  try {
    auto image = Exiv2::ImageFactory::open(file.string());
    return metadata_of(*image);
  } catch (const Exiv2::AnyError& err) {
    throw Error("cannot read metadata of '" + file.string() + "': " + err.what());
  }
}

PhotoMetadata read_photo_metadata(const std::uint8_t* data, std::size_t size, const std::string& name) {
  register_vendor_namespaces();
  try {
    auto image = Exiv2::ImageFactory::open(data, static_cast<long>(size));
    return metadata_of(*image);
  } catch (const Exiv2::AnyError& err) {
    throw Error("cannot read metadata of '" + name + "': " + err.what());
  }
}

namespace {

// Degrees as the three EXIF rationals d/1 m/1 s*1e6/1e6.
Exiv2::URationalValue dms(double degrees) {
  const double a = std::fabs(degrees);
  double d = std::floor(a), m = std::floor((a - d) * 60);
  double s = ((a - d) * 60 - m) * 60;
  std::int64_t micro = std::llround(s * 1e6);
  if (micro >= 60000000) {  // rounding up to a whole minute
    micro -= 60000000;
    if (++m >= 60) m -= 60, ++d;
  }
  Exiv2::URationalValue v;
  v.value_.emplace_back(static_cast<uint32_t>(d), 1);
  v.value_.emplace_back(static_cast<uint32_t>(m), 1);
  v.value_.emplace_back(static_cast<uint32_t>(micro), 1000000);
  return v;
}

}  // namespace

void write_geotagged_copy(const std::filesystem::path& source, const std::filesystem::path& target, const GeoTag& tag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(target) && fs::equivalent(source, target, ec))
    throw Error("geotag: refusing to write into the original '" + source.string() + "'; choose another output folder");
  if (!fs::copy_file(source, target, fs::copy_options::overwrite_existing, ec))
    throw Error("geotag: cannot copy '" + source.string() + "' to '" + target.string() + "': " + ec.message());
  try {
    auto image = Exiv2::ImageFactory::open(target.string());
    image->readMetadata();
    Exiv2::ExifData& e = image->exifData();
    Exiv2::Value::AutoPtr version = Exiv2::Value::create(Exiv2::unsignedByte);
    version->read("2 3 0 0");
    e["Exif.GPSInfo.GPSVersionID"] = *version;
    e["Exif.GPSInfo.GPSLatitudeRef"] = tag.lat_deg < 0 ? "S" : "N";
    e["Exif.GPSInfo.GPSLatitude"] = dms(tag.lat_deg);
    e["Exif.GPSInfo.GPSLongitudeRef"] = tag.lon_deg < 0 ? "W" : "E";
    e["Exif.GPSInfo.GPSLongitude"] = dms(tag.lon_deg);
    Exiv2::Value::AutoPtr ref = Exiv2::Value::create(Exiv2::unsignedByte);
    ref->read(tag.alt_m < 0 ? "1" : "0");
    e["Exif.GPSInfo.GPSAltitudeRef"] = *ref;
    e["Exif.GPSInfo.GPSAltitude"] =
        Exiv2::URational(static_cast<uint32_t>(std::llround(std::fabs(tag.alt_m) * 1000)), 1000);
    e["Exif.GPSInfo.GPSMapDatum"] = "WGS-84";
    if (tag.direction_deg) {
      e["Exif.GPSInfo.GPSImgDirectionRef"] = "T";
      e["Exif.GPSInfo.GPSImgDirection"] =
          Exiv2::URational(static_cast<uint32_t>(std::llround(*tag.direction_deg * 100)), 100);
    }
    image->writeMetadata();
  } catch (const Exiv2::AnyError& err) {
    fs::remove(target, ec);
    throw Error("geotag: cannot write the EXIF of '" + target.string() + "': " + err.what());
  }
}

}  // namespace skyfix
