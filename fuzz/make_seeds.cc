// Writes the binary seeds of the fuzz corpora (fuzz/corpus/<target>/): valid inputs each
// target starts from. Text seeds (TOML, CSV, NMEA) are written by hand in the corpus folders.
//
//   build/bin/fuzz_make_seeds fuzz/corpus
#include <exiv2/exiv2.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/sensors/io/link_auth.h"
#include "skyfix/sensors/io/link_datagram.h"
#include "skyfix/sensors/io/mavlink_frame.h"
#include "skyfix/sensors/io/mavlink_sensors.h"

namespace fs = std::filesystem;
using namespace skyfix;

namespace {

void write(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}

template <class T>
std::string datagram(const T& value, std::uint32_t seq, Timestamp t, bool sign) {
  const MessageType* type = message_type<T>();
  std::string d = encode_link_header(sign, LinkKind::kData, seq, type->name, t);
  type->serialize(&value, d);
  if (sign) LinkSigner(LinkKey(std::string(32, 'k')), 7).sign(d, t);
  return d;
}

// A ULog of one topic: header, format, subscription, three samples, with the PX4 framing
// (u16 size, u8 type, body).
std::string ulog() {
  std::string b("ULog\x01\x12\x35\x01", 8);
  const std::uint64_t start = 1000;
  b.append(reinterpret_cast<const char*>(&start), 8);
  auto msg = [&](char type, const std::string& body) {
    const std::uint16_t n = static_cast<std::uint16_t>(body.size());
    b.append(reinterpret_cast<const char*>(&n), 2);
    b.push_back(type);
    b += body;
  };
  msg('I', std::string("\x0f") + "char[3] sys_nam" + "px4");
  msg('F', "sensor_combined:uint64_t timestamp;float[3] gyro_rad;float[3] accelerometer_m_s2;uint8_t[4] _padding0");
  msg('A', std::string("\x00\x01\x00", 3) + "sensor_combined");
  for (int i = 0; i < 3; ++i) {
    std::string d("\x01\x00", 2);
    const std::uint64_t t = 1000 + 4000 * i;
    d.append(reinterpret_cast<const char*>(&t), 8);
    const float v[6] = {0.01f * i, 0.02f, 0.03f, 0.1f, 0.2f, -9.8f};
    d.append(reinterpret_cast<const char*>(v), sizeof v);
    msg('D', d);
  }
  msg('L', std::string("\x36", 1) + std::string(8, '\0') + "takeoff");
  return b;
}

void photo(const fs::path& p) {
  fs::create_directories(p.parent_path());
  cv::imwrite(p.string(), cv::Mat(16, 16, CV_8UC3, cv::Scalar(40, 90, 160)));
  auto img = Exiv2::ImageFactory::open(p.string());
  img->readMetadata();
  auto& e = img->exifData();
  e["Exif.Image.Make"] = "DJI";
  e["Exif.Photo.DateTimeOriginal"] = "2021:05:04 10:11:12";
  e["Exif.Photo.SubSecTimeOriginal"] = "25";
  e["Exif.Photo.FocalLength"] = Exiv2::URational(88, 10);
  e["Exif.Photo.FocalLengthIn35mmFilm"] = uint16_t(24);
  e["Exif.GPSInfo.GPSLatitudeRef"] = "N";
  e["Exif.GPSInfo.GPSLatitude"] = "50/1 49/1 1234/100";
  e["Exif.GPSInfo.GPSLongitudeRef"] = "W";
  e["Exif.GPSInfo.GPSLongitude"] = "0/1 8/1 5678/100";
  e["Exif.GPSInfo.GPSAltitude"] = Exiv2::URational(12345, 100);
  Exiv2::XmpProperties::registerNs("http://www.dji.com/drone-dji/1.0/", "drone-dji");
  auto& x = img->xmpData();
  x["Xmp.drone-dji.RelativeAltitude"] = "+60.20";
  x["Xmp.drone-dji.GimbalYawDegree"] = "-12.5";
  x["Xmp.drone-dji.GimbalPitchDegree"] = "-90.0";
  img->writeMetadata();
}

}  // namespace

// MAVLink seeds: the first byte is the fuzz target's chunk size (and datagram flag).
std::string mavlink_stream(bool sign) {
  using namespace skyfix::mavlink;
  Signer signer(SigningKey::from_passphrase("fuzz"), 1);
  Signer* s = sign ? &signer : nullptr;
  const std::int64_t t = 1'780'000'000'000'000'000;
  Message imu = Message::make("HIGHRES_IMU");
  imu.set_uint("time_usec", 1'000'000);
  imu.set("zacc", -9.81);
  imu.set("fields_updated", 0x3f);
  Message gps = Message::make("GPS_RAW_INT");
  gps.set("lat", 470000000);
  gps.set("lon", 90000000);
  gps.set("alt_ellipsoid", 450000);
  gps.set("fix_type", 3);
  Message att = Message::make("ATTITUDE_QUATERNION");
  att.set("q1", 1);
  std::string out(1, static_cast<char>(sign ? 7 : 0x85));
  out += encode_frame(heartbeat_onboard_controller(), {0, 1, 1}, s, t);
  out += encode_frame(imu, {1, 1, 1}, s, t);
  out += encode_frame(gps, {2, 1, 1}, s, t);
  out += encode_frame(att, {3, 1, 1}, s, t);
  return out;
}

// A DataFlash log: FMT of FMT, FMT of GPS, two GPS records.
std::string dataflash() {
  auto fmt = [](std::uint8_t type, std::uint8_t length, const char* name, const char* format, const char* columns) {
    std::string r = {'\xA3', '\x95', '\x80', static_cast<char>(type), static_cast<char>(length)};
    std::string n(4, '\0'), f(16, '\0'), c(64, '\0');
    std::memcpy(n.data(), name, std::strlen(name));
    std::memcpy(f.data(), format, std::strlen(format));
    std::memcpy(c.data(), columns, std::strlen(columns));
    return r + n + f + c;
  };
  std::string out = fmt(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns");
  out += fmt(130, 3 + 8 + 1 + 4 + 2 + 4 + 4 + 4, "GPS", "QBIHLLf", "TimeUS,Status,GMS,GWk,Lat,Lng,Alt");
  for (int k = 0; k < 2; ++k) {
    std::string r = {'\xA3', '\x95', '\x82'};
    auto put = [&r](const void* p, std::size_t n) { r.append(static_cast<const char*>(p), n); };
    const std::uint64_t us = 1'000'000 + k * 200'000;
    const std::uint8_t status = 3;
    const std::uint32_t gms = 6'448'000 + k * 200;
    const std::uint16_t week = 1973;
    const std::int32_t lat = -353626277, lng = 1491653034;
    const float alt = 588.8f;
    put(&us, 8), put(&status, 1), put(&gms, 4), put(&week, 2), put(&lat, 4), put(&lng, 4), put(&alt, 4);
    out += r;
  }
  return out;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds CORPUS_DIR (fuzz/corpus)\n";
    return 2;
  }
  const fs::path root = argv[1];
  msg::PoseEstimate pose;
  pose.status = msg::FixStatus::kOk;
  pose.lat_deg = 47.1;
  pose.lon_deg = -97.2;
  pose.alt_m = 300;
  pose.source = "vgps";
  write(root / "link" / "scalar.bin", datagram(msg::Scalar{1.5}, 0, 1000000000, false));
  write(root / "link" / "pose_signed.bin", datagram(pose, 3, 2000000000, true));
  write(root / "link" / "end.bin", encode_link_header(false, LinkKind::kEnd, 9, "", 0));
  write(root / "ulog" / "small.ulg", ulog());
  write(root / "mavlink" / "stream.bin", mavlink_stream(false));
  write(root / "mavlink" / "signed.bin", mavlink_stream(true));
  write(root / "dataflash" / "gps.bin", dataflash());
  photo(root / "photo_metadata" / "dji.jpg");
  std::cout << "seeds written under " << root << "\n";
  return 0;
}
