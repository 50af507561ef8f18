#include "skyfix/sensors/io/image_folder.h"

#include <exiv2/exiv2.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"

namespace fs = std::filesystem;

namespace skyfix {

std::string image_truncation(const std::vector<unsigned char>& b) {
  const std::size_t n = b.size();
  if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) {
    // JPEG: in entropy-coded data 0xFF is followed only by 0x00 or a restart marker, so the
    // last SOS (FF DA) is the main image's last scan and an EOI (FF D9) must follow it. An
    // EXIF thumbnail's own SOS and EOI come earlier and do not count.
    std::size_t last_sos = 0;
    for (std::size_t i = 0; i + 1 < n; ++i)
      if (b[i] == 0xFF && b[i + 1] == 0xDA) last_sos = i;
    for (std::size_t i = last_sos; i + 1 < n; ++i)
      if (b[i] == 0xFF && b[i + 1] == 0xD9) return "";
    return "truncated image";
  }
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (n >= 8 && std::memcmp(b.data(), kPng, 8) == 0) {
    // PNG: the IEND chunk (length 0, "IEND", CRC) ends the file; allow trailing bytes after it.
    const std::size_t from = n > 4096 ? n - 4096 : 8;
    for (std::size_t i = n >= 4 ? n - 4 : 0; i + 1 > from; --i)
      if (std::memcmp(b.data() + i, "IEND", 4) == 0) return "";
    return "truncated image";
  }
  return "";
}

ImageFile read_image_file(const fs::path& file, int imread_flags) {
  ImageFile r;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    r.problem = "cannot read file";
    return r;
  }
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    r.problem = "cannot read file";
    return r;
  }
  if (bytes.empty()) {
    r.problem = "empty file";
    return r;
  }
  r.problem = image_truncation(bytes);  // first: a cut file's decoder error says less
  if (!r.problem.empty()) return r;
  try {
    r.pixels = cv::imdecode(bytes, imread_flags);
  } catch (const cv::Exception&) {
    r.pixels.release();
  }
  if (r.pixels.empty()) r.problem = "undecodable image";
  return r;
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string da = a.substr(i, i2 - i), db = b.substr(j, j2 - j);
      da.erase(0, std::min(da.find_first_not_of('0'), da.size() - 1));
      db.erase(0, std::min(db.find_first_not_of('0'), db.size() - 1));
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

std::vector<fs::path> list_images(const fs::path& dir, const std::vector<std::string>& extensions) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("image folder '" + dir.string() + "' is not a directory");
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = to_lower(e.path().extension().string());
    for (const auto& want : extensions) {
      if (ext == to_lower(want)) {
        out.push_back(e.path());
        break;
      }
    }
  }
  std::sort(out.begin(), out.end(),
            [](const fs::path& x, const fs::path& y) { return natural_less(x.filename().string(), y.filename().string()); });
  return out;
}

std::optional<Timestamp> parse_exif_datetime(const std::string& datetime, const std::string& subsec) {
  int Y, M, D, h, m, s;
  if (std::sscanf(datetime.c_str(), "%d:%d:%d %d:%d:%d", &Y, &M, &D, &h, &m, &s) != 6) return std::nullopt;
  // Years outside what nanoseconds since 1970 hold in 64 bits (1678-2262) are no date.
  if (Y < 1900 || Y > 2200 || M < 1 || M > 12 || D < 1 || D > 31 || h < 0 || h > 23 || m < 0 || m > 59 || s < 0 ||
      s > 60)
    return std::nullopt;
  std::int64_t ns = utc_ns(Y, M, D, h, m, s);
  std::string digits;
  for (char c : subsec)
    if (std::isdigit(static_cast<unsigned char>(c))) digits += c;
  if (!digits.empty()) {
    digits = digits.substr(0, 9);
    std::int64_t frac = std::stoll(digits);
    for (std::size_t k = digits.size(); k < 9; ++k) frac *= 10;
    ns += frac;
  }
  return ns;
}

std::optional<Timestamp> exif_capture_time(const fs::path& file) {
  try {
    auto image = Exiv2::ImageFactory::open(file.string());
    if (!image.get()) return std::nullopt;
    image->readMetadata();
    const Exiv2::ExifData& exif = image->exifData();
    auto dt = exif.findKey(Exiv2::ExifKey("Exif.Photo.DateTimeOriginal"));
    if (dt == exif.end()) dt = exif.findKey(Exiv2::ExifKey("Exif.Image.DateTime"));
    if (dt == exif.end()) return std::nullopt;
    std::string sub;
    auto ss = exif.findKey(Exiv2::ExifKey("Exif.Photo.SubSecTimeOriginal"));
    if (ss != exif.end()) sub = ss->toString();
    return parse_exif_datetime(dt->toString(), sub);
  } catch (const Exiv2::AnyError& e) {
    throw Error("cannot read EXIF of '" + file.string() + "': " + e.what());
  }
}

}  // namespace skyfix
