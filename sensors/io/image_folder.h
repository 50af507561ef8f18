// Image folders: the files of a directory in natural order, and capture times from EXIF.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "skyfix/core/base/time.h"

namespace skyfix {

// Files in `dir` whose extension (case-insensitive, with the dot) is in `extensions`, in
// natural order ("img2.jpg" before "img10.jpg"). Throws Error when `dir` is not a directory.
std::vector<std::filesystem::path> list_images(const std::filesystem::path& dir,
                                               const std::vector<std::string>& extensions);

// An image file read and checked. `problem` is empty when `pixels` can be used, else one of
// "cannot read file", "empty file", "undecodable image" or "truncated image". A truncated JPEG
// (no end-of-image marker after its last scan) or PNG (no IEND chunk) often decodes, with the
// missing rows gray, so the file's end is checked as well as the decoder's result.
struct ImageFile {
  cv::Mat pixels;
  std::string problem;
};
// `imread_flags`: cv::IMREAD_COLOR, cv::IMREAD_GRAYSCALE, ...
ImageFile read_image_file(const std::filesystem::path& file, int imread_flags);
// The truncation check alone, on a file's bytes: "" or "truncated image".
std::string image_truncation(const std::vector<unsigned char>& bytes);

// Natural-order comparison of file names: digit runs compare as numbers.
bool natural_less(const std::string& a, const std::string& b);

// EXIF DateTimeOriginal (+ SubSecTimeOriginal) as nanoseconds since the Unix epoch, reading
// the camera's clock as UTC (EXIF stores no zone). nullopt when the file has no such tag.
std::optional<Timestamp> exif_capture_time(const std::filesystem::path& file);

// "YYYY:MM:DD HH:MM:SS" (EXIF form) plus an optional fraction "123" (SubSec digits) as UTC ns.
std::optional<Timestamp> parse_exif_datetime(const std::string& datetime, const std::string& subsec = "");

}  // namespace skyfix
