// image_folder: the images of a directory as a camera stream.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <map>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/io/photo_metadata.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::io {
namespace {

class ImageFolder final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    std::vector<std::string> extensions = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp"};
    std::string timestamps = "rate";
    double rate_hz = 10;
    double start_s = 0;
    std::filesystem::path timestamps_csv;
    std::string csv_image_column = "image";
    std::string csv_time_column = "timestamp_ns";
    std::string camera_id = "camera";
    bool grayscale = false;
    int max_frames = 0;
    int max_size_px = 0;
    double exposure_s = 0;
    bool metadata = true;
    std::string attitude_from = "gimbal";
    double focal_px = 0;

    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).reads_dir().required().doc("directory holding the images");
      s.param("extensions", &Options::extensions).doc("file extensions to read (case-insensitive)");
      s.param("timestamps", &Options::timestamps)
          .choices({"rate", "csv", "exif"})
          .doc("where frame times come from: a fixed rate from start_s, a CSV (image,timestamp_ns), or EXIF "
               "DateTimeOriginal+SubSecTimeOriginal read as UTC");
      s.param("rate_hz", &Options::rate_hz).range(1e-3, 1e4).unit("Hz").doc("frame rate when timestamps = \"rate\"");
      s.param("start_s", &Options::start_s).min(0).unit("s").doc("time of the first frame when timestamps = \"rate\"");
      s.param("timestamps_csv", &Options::timestamps_csv).reads_file()
          .doc("CSV with one row per image when timestamps = \"csv\" (relative to the config file)");
      s.param("csv_image_column", &Options::csv_image_column).doc("column of timestamps_csv holding file names");
      s.param("csv_time_column", &Options::csv_time_column)
          .doc("column of timestamps_csv holding times in nanoseconds");
      s.param("camera_id", &Options::camera_id).doc("camera id stamped on every frame (matches the rig file)");
      s.param("grayscale", &Options::grayscale).doc("decode as 8-bit gray instead of BGR");
      s.param("max_frames", &Options::max_frames).min(0).doc("stop after this many frames (0: all)");
      s.param("max_size_px", &Options::max_size_px)
          .min(0)
          .unit("px")
          .doc("downscale frames whose longer side exceeds this (area filter; 0: keep full size). Intrinsics from "
               "a rig scale with the image: CameraModel::scaled");
      s.param("exposure_s", &Options::exposure_s)
          .min(0)
          .unit("s")
          .doc("exposure time stamped on frames (0: EXIF ExposureTime when present, else unknown)");
      s.param("metadata", &Options::metadata)
          .doc("read each photo's EXIF/XMP for the gnss, attitude and height outputs");
      s.param("attitude_from", &Options::attitude_from)
          .choices({"gimbal", "flight"})
          .doc("attitude output from the gimbal angles (DJI: the gimbal head's frame, the camera looking along "
               "its x axis) or the airframe angles (senseFly: a fixed camera, looking along the airframe's z axis); "
               "falls back to the other when absent");
      s.param("focal_px", &Options::focal_px)
          .range(0, 1e6)
          .unit("px")
          .doc("focal length of the files' pixels, stamped on every frame (0: from each photo's EXIF focal length "
               "and pixel pitch, sensor width or 35 mm equivalent, when present)");
    }
    void validate(std::vector<std::string>& problems) const {
      if (timestamps == "csv" && timestamps_csv.empty())
        problems.push_back("timestamps = \"csv\" needs timestamps_csv = \"file.csv\"");
    }
    // The folder holds images, and a timestamps CSV has its two columns.
    void check_files(FileProblems& p) const {
      try {
        if (list_images(path, extensions).empty())
          p.add("path", "no images in '" + path.string() + "' with the extensions given (`extensions`)");
        if (timestamps == "csv") {
          const auto h = CsvTable::read_header(timestamps_csv);
          for (const auto& c : {csv_image_column, csv_time_column})
            if (std::find(h.begin(), h.end(), c) == h.end())
              p.add("timestamps_csv", "no column '" + c + "' in " + timestamps_csv.string());
        }
      } catch (const Error& e) {
        p.add("path", e.what());
      }
    }
  };
  static constexpr const char* kType = "image_folder";
  static void declare(ContractBuilder& c) {
    c.doc("reads the images of a folder, in natural file-name order, as a camera stream")
        .output<msg::Image>("image", "one frame per file, timestamped by `timestamps`")
        .output<msg::GnssFix>("gnss", "the photo's EXIF GPS position, at the frame's timestamp")
        .output<msg::Attitude>("attitude", "gimbal or airframe attitude from XMP (see attitude_from), as q_world_body")
        .output<msg::BaroSample>("height", "height above take-off from XMP (DJI RelativeAltitude, senseFly Height)");
  }

  ImageFolder(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), bad_(ctx.bad_input) {
    ensure_gdal_registered();  // decoding may register GDAL on a source thread: do it here, once
  }

  void open() override {
    auto files = list_images(o_.path, o_.extensions);
    if (files.empty())
      throw Error("no images in '" + o_.path.string() + "' with extensions " + join_ext() +
                  "; set `extensions` or check `path`");
    if (o_.timestamps == "csv") {
      const CsvTable t = CsvTable::read(o_.timestamps_csv);
      const int ci = t.require_column(o_.csv_image_column), ct = t.require_column(o_.csv_time_column);
      std::map<std::string, Timestamp> times;
      for (std::size_t r = 0; r < t.rows(); ++r) {
        auto v = t.number(r, ct);
        if (v) times[std::filesystem::path(t.cell(r, ci)).filename().string()] = static_cast<Timestamp>(*v);
      }
      for (const auto& f : files) {
        auto it = times.find(f.filename().string());
        if (it == times.end()) {
          bad_->report("no row in timestamps_csv " + o_.timestamps_csv.string(), f.string());
          continue;
        }
        frames_.push_back({f, it->second});
      }
    } else if (o_.timestamps == "exif") {
      for (const auto& f : files) {
        auto t = exif_capture_time(f);
        if (!t) {
          bad_->report("no EXIF DateTimeOriginal (timestamps = \"exif\")", f.string());
          continue;
        }
        frames_.push_back({f, *t});
      }
    } else {
      const Timestamp t0 = seconds_to_ns(o_.start_s);
      for (std::size_t k = 0; k < files.size(); ++k)
        frames_.push_back({files[k], t0 + static_cast<Timestamp>(double(k) * 1e9 / o_.rate_hz + 0.5)});
    }
    std::stable_sort(frames_.begin(), frames_.end(), [](const Frame& a, const Frame& b) { return a.t < b.t; });
    if (o_.max_frames > 0 && frames_.size() > static_cast<std::size_t>(o_.max_frames)) frames_.resize(o_.max_frames);
  }

  bool produce(Outputs& out) override {
    while (next_ < frames_.size()) {
      const Frame& f = frames_[next_++];
      if (last_t_ && f.t <= *last_t_) {
        bad_->report("repeated timestamp", f.file.string());
        continue;
      }
      ImageFile file = read_image_file(f.file, o_.grayscale ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
      if (!file.problem.empty()) {
        bad_->report(file.problem, f.file.string());
        continue;
      }
      last_t_ = f.t;
      msg::Image img;
      img.pixels = std::move(file.pixels);
      img.camera_id = o_.camera_id;
      img.exposure_s = o_.exposure_s;
      img.source = f.file.filename().string();
      img.focal_px = o_.focal_px;
      if (o_.metadata) emit_metadata(f, img, out);  // before resizing: EXIF focal length is for the decoded size
      const int longer = std::max(img.pixels.cols, img.pixels.rows);
      if (o_.max_size_px > 0 && longer > o_.max_size_px) {
        const double k = double(o_.max_size_px) / longer;
        cv::resize(img.pixels, img.pixels, cv::Size(), k, k, cv::INTER_AREA);
        img.focal_px *= k;
      }
      out.emit("image", f.t, std::move(img));
      return next_ < frames_.size();
    }
    return false;
  }

 private:
  struct Frame {
    std::filesystem::path file;
    Timestamp t;
  };
  void emit_metadata(const Frame& f, msg::Image& img, Outputs& out) const {
    PhotoMetadata m;
    try {
      m = read_photo_metadata(f.file);
    } catch (const Error&) {
      return;  // formats without EXIF (PNG, BMP): no metadata, not an error
    }
    if (img.exposure_s == 0 && m.exposure_s) img.exposure_s = *m.exposure_s;
    if (img.focal_px == 0) {
      try {
        img.focal_px = camera_from_exif(m.optics, img.pixels.cols, img.pixels.rows)->fx();
      } catch (const Error&) {
        // no focal length in EXIF: stays unknown
      }
    }
    if (m.lat_deg && m.lon_deg) {
      msg::GnssFix g;
      g.lat_deg = *m.lat_deg;
      g.lon_deg = *m.lon_deg;
      g.alt_m = m.alt_m.value_or(0);
      out.emit("gnss", f.t, g);
    }
    const bool gimbal = m.gimbal_yaw_deg && m.gimbal_pitch_deg;
    const bool flight = m.flight_yaw_deg && m.flight_pitch_deg;
    if (gimbal && (o_.attitude_from == "gimbal" || !flight))
      out.emit("attitude", f.t,
               msg::Attitude{geo::attitude_from_ypr_deg(*m.gimbal_yaw_deg, *m.gimbal_pitch_deg, m.gimbal_roll_deg.value_or(0))});
    else if (flight)
      out.emit("attitude", f.t,
               msg::Attitude{geo::attitude_from_ypr_deg(*m.flight_yaw_deg, *m.flight_pitch_deg, m.flight_roll_deg.value_or(0))});
    if (m.relative_alt_m) out.emit("height", f.t, msg::BaroSample{*m.relative_alt_m, 0});
  }
  std::string join_ext() const {
    std::string s;
    for (const auto& e : o_.extensions) s += (s.empty() ? "" : " ") + e;
    return s;
  }
  Options o_;
  std::string name_;
  std::shared_ptr<BadInputLog> bad_;
  std::vector<Frame> frames_;
  std::size_t next_ = 0;
  std::optional<Timestamp> last_t_;  // the last frame emitted
};

}  // namespace

NodeType image_folder_type() { return make_node_type<ImageFolder>(); }

}  // namespace skyfix::io
