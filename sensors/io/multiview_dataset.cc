#include "skyfix/sensors/io/multiview_dataset.h"

#include <opencv2/core/persistence.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"

namespace skyfix {
namespace fs = std::filesystem;
namespace {

const Eigen::Vector2d kUnseen = Eigen::Vector2d::Constant(NAN);

std::string where(const fs::path& f, int line) { return f.string() + ":" + std::to_string(line) + ": "; }

// Rows of whitespace- or comma-separated numbers; '#' comments and a non-numeric header are skipped.
std::vector<std::vector<double>> read_numbers(const fs::path& file, std::size_t columns) {
  std::ifstream in(file);
  if (!in) throw Error("cannot open '" + file.string() + "'");
  std::vector<std::vector<double>> rows;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::replace(line.begin(), line.end(), ',', ' ');
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::istringstream s(t);
    std::vector<double> v(columns);
    bool ok = true;
    for (auto& x : v) ok = ok && static_cast<bool>(s >> x);
    if (!ok) {
      if (rows.empty() && !std::isdigit(static_cast<unsigned char>(t[0])) && t[0] != '-') continue;  // header
      throw Error(where(file, n) + "expected " + std::to_string(columns) + " numbers, got '" + t + "'");
    }
    rows.push_back(std::move(v));
  }
  return rows;
}

std::vector<std::vector<double>> read_sync_table(const fs::path& file, const std::vector<MultiviewCamera>& cams) {
  std::ifstream in(file);
  if (!in) return {};
  std::vector<std::string> header;
  std::vector<std::vector<double>> table(cams.size(), std::vector<double>(cams.size(), NAN));
  auto index = [&](const std::string& id) {
    for (std::size_t i = 0; i < cams.size(); ++i)
      if (cams[i].id == id) return static_cast<int>(i);
    return -1;
  };
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    auto cells = split(trim(line), ',');
    if (cells.empty() || trim(cells[0]).empty()) continue;
    for (auto& c : cells) c = trim(c);
    if (header.empty()) {
      header = cells;
      continue;
    }
    const int r = index(cells[0]);
    if (r < 0) throw Error(where(file, n) + "camera '" + cells[0] + "' is not in cameras.txt");
    for (std::size_t k = 1; k < cells.size() && k < header.size(); ++k) {
      const int c = index(header[k]);
      if (c < 0) throw Error(where(file, 1) + "camera '" + header[k] + "' is not in cameras.txt");
      try {
        table[r][c] = std::stod(cells[k]);
      } catch (const std::exception&) {
        throw Error(where(file, n) + "'" + cells[k] + "' is not a number");
      }
    }
  }
  return table;
}

// The calibration files of one device, in name order: DEVICE.json first, then DEVICE_*.json.
std::vector<fs::path> calibration_candidates(const fs::path& root, const std::string& device) {
  std::vector<fs::path> out;
  const fs::path dir = root / device;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string stem = e.path().stem().string();
    if (e.path().extension() == ".json" && (stem == device || stem.rfind(device + "_", 0) == 0))
      out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

double read_fps(const fs::path& file) {
  cv::FileStorage fs(file.string(), cv::FileStorage::READ);
  if (!fs.isOpened() || fs["fps"].empty()) return 0;
  return static_cast<double>(fs["fps"]);
}

}  // namespace

void read_reference_track(const fs::path& file, std::vector<Eigen::Vector3d>* track, std::vector<double>* times_s) {
  std::ifstream in(file);
  if (!in) throw Error("cannot open '" + file.string() + "'");
  track->clear();
  times_s->clear();
  std::string line;
  std::size_t columns = 0;
  int first_row = 0;
  for (int n = 1; std::getline(in, line); ++n) {
    std::replace(line.begin(), line.end(), ',', ' ');
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::istringstream s(t);
    std::vector<double> v;
    std::string cell;
    bool numbers = true;
    while (s >> cell) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(cell, &used));
        numbers = numbers && used == cell.size();
      } catch (const std::exception&) {
        numbers = false;
      }
    }
    if (!numbers) {
      if (!columns && track->empty()) continue;  // a header
      throw Error(where(file, n) + "expected numbers, got '" + t + "'");
    }
    if (!columns) {
      if (v.size() != 3 && v.size() != 4)
        throw Error(where(file, n) + std::to_string(v.size()) +
                    " columns; a reference track has 3 (E N U, metres) or 4 (t E N U: seconds, then metres)");
      columns = v.size();
      first_row = n;
    } else if (v.size() != columns) {
      throw Error(where(file, n) + std::to_string(v.size()) + " columns where line " + std::to_string(first_row) +
                  " has " + std::to_string(columns));
    }
    const std::size_t o = columns - 3;
    if (o) {
      if (!times_s->empty() && !(v[0] > times_s->back()))
        throw Error(where(file, n) + "time " + format_fixed(v[0], 3) + " s does not follow " +
                    format_fixed(times_s->back(), 3) + " s (4 columns are read as t E N U, t increasing)");
      times_s->push_back(v[0]);
    }
    track->emplace_back(v[o], v[o + 1], v[o + 2]);
  }
}

int MultiviewCamera::seen() const {
  return static_cast<int>(
      std::count_if(pixels.begin(), pixels.end(), [](const auto& p) { return std::isfinite(p.x()); }));
}

std::vector<Eigen::Vector2d> read_frame_labels(const fs::path& file, int* first_frame, int* skipped) {
  const auto rows = read_numbers(file, 3);
  if (rows.empty()) throw Error(file.string() + ": no labels");
  std::vector<Eigen::Vector2d> px;
  int first = 0, repeated = 0;
  for (const auto& r : rows) {
    const long frame = std::lround(r[0]);
    if (frame < 0 || std::abs(r[0] - frame) > 1e-6)
      throw Error(file.string() + ": frame '" + std::to_string(r[0]) + "' is not a frame number");
    if (px.empty()) first = static_cast<int>(frame);
    const long k = frame - first;
    const bool seen = std::isfinite(r[1]) && std::isfinite(r[2]) && !(r[1] == 0 && r[2] == 0);
    if (k < static_cast<long>(px.size())) {  // a frame again (or earlier): the first label of it stays
      ++repeated;
      if (k >= 0 && seen && !std::isfinite(px[k].x())) px[k] = {r[1], r[2]};
      continue;
    }
    px.resize(k + 1, kUnseen);
    px[k] = seen ? Eigen::Vector2d(r[1], r[2]) : kUnseen;
  }
  if (first_frame) *first_frame = first;
  if (skipped) *skipped = repeated;
  return px;
}

MultiviewDataset read_multiview_dataset(const fs::path& dir, const fs::path& calibration_dir) {
  MultiviewDataset d;
  d.dir = dir;
  const fs::path list = dir / "cameras.txt";
  std::ifstream in(list);
  if (!in)
    throw Error("'" + list.string() +
                "' does not exist: a multi-camera data set lists its cameras there, one "
                "'ID - DEVICE' per line (see sensors/io/multiview_dataset.h)");
  std::vector<fs::path> roots;
  if (!calibration_dir.empty()) roots.push_back(calibration_dir);
  roots.push_back(dir / "calibration");
  roots.push_back(dir.parent_path() / "calibration");
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto dash = t.find(" - ");
    MultiviewCamera c;
    c.id = trim(t.substr(0, dash));
    c.device = dash == std::string::npos ? c.id : trim(t.substr(dash + 3));
    if (c.id.empty() || c.device.empty()) throw Error(where(list, n) + "expected 'ID - DEVICE', got '" + t + "'");
    const fs::path labels = dir / "detections" / (c.id + ".txt");
    if (!fs::exists(labels))
      throw Error(where(list, n) + "camera '" + c.id + "' has no labels '" + labels.string() + "'");
    c.pixels = read_frame_labels(labels, &c.first_frame, &c.repeated_rows);
    double max_x = 0, max_y = 0;
    for (const auto& p : c.pixels)
      if (std::isfinite(p.x())) max_x = std::max(max_x, p.x()), max_y = std::max(max_y, p.y());
    std::vector<std::string> searched;
    for (const auto& root : roots) {
      if (!c.camera) {
        for (const auto& f : calibration_candidates(root, c.device)) {
          auto cam = load_opencv_calibration(f);
          if (max_x > 1.02 * cam->width() || max_y > 1.02 * cam->height()) continue;  // a few px out: noise
          c.camera = std::move(cam);
          c.calibration_file = f;
          c.fps = read_fps(f);
          break;
        }
      }
      searched.push_back((root / c.device).string());
    }
    if (!c.camera)
      throw Error(where(list, n) + "no calibration for device '" + c.device +
                  "' whose resolution holds its labels (up to " + std::to_string(static_cast<int>(max_x)) + " x " +
                  std::to_string(static_cast<int>(max_y)) + " px); looked in " + join(searched, ", ") +
                  "; set the calibration folder");
    d.cameras.push_back(std::move(c));
  }
  if (d.cameras.empty()) throw Error(list.string() + ": no cameras");
  for (std::size_t a = 0; a < d.cameras.size(); ++a)
    for (std::size_t b = a + 1; b < d.cameras.size(); ++b) {
      const auto& A = d.cameras[a];
      const auto& B = d.cameras[b];
      if (A.first_frame != B.first_frame || A.pixels.size() != B.pixels.size() || A.seen() == 0) continue;
      bool same = true;
      for (std::size_t k = 0; same && k < A.pixels.size(); ++k)
        same = (!std::isfinite(A.pixels[k].x()) && !std::isfinite(B.pixels[k].x())) || A.pixels[k] == B.pixels[k];
      if (same)
        throw Error(list.string() + ": cameras '" + A.id + "' and '" + B.id + "' have the same labels, frame for " +
                    "frame (detections/" + A.id + ".txt and detections/" + B.id +
                    ".txt): one camera's labels copied under another's name?");
    }
  if (fs::exists(dir / "trajectory" / "rtk.txt"))
    read_reference_track(dir / "trajectory" / "rtk.txt", &d.reference_track, &d.reference_times_s);
  const fs::path campos = dir / "camera-locations" / "campos.txt";
  if (fs::exists(campos)) {
    for (const auto& r : read_numbers(campos, 3)) d.surveyed_centres.emplace_back(r[0], r[1], r[2]);
    if (d.surveyed_centres.size() != d.cameras.size())
      throw Error(campos.string() + ": " + std::to_string(d.surveyed_centres.size()) + " rows for " +
                  std::to_string(d.cameras.size()) + " cameras (one per camera, in cameras.txt order)");
  }
  d.sync_alpha = read_sync_table(dir / "sync_alpha.csv", d.cameras);
  d.sync_beta = read_sync_table(dir / "sync_beta.csv", d.cameras);
  return d;
}

}  // namespace skyfix
