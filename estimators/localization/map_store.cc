#include "skyfix/estimators/localization/map_store.h"

#include <chrono>
#include <thread>
#include <list>
#include <mutex>
#include <unordered_map>
#include <opencv2/imgcodecs.hpp>
#include <sqlite3.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <type_traits>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

constexpr int kFormat = 2;  // written; 1 and 2 are read

// A minimal RAII layer over the SQLite C API.
class Db {
 public:
  Db(const std::filesystem::path& file, int flags) : file_(file.string()) {
    if (sqlite3_open_v2(file_.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
      const std::string e = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw Error(file_ + ": cannot open tile database: " + e);
    }
    sqlite3_busy_timeout(db_, 5000);
  }
  ~Db() { sqlite3_close(db_); }
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  void exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string e = err ? err : "?";
      sqlite3_free(err);
      throw Error(file_ + ": " + e + " (in: " + sql.substr(0, 60) + ")");
    }
  }
  sqlite3* get() const { return db_; }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  sqlite3* db_ = nullptr;
};

class Stmt {
 public:
  Stmt(Db& db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db.get(), sql.c_str(), -1, &s_, nullptr) != SQLITE_OK)
      throw Error(db.file() + ": " + sqlite3_errmsg(db.get()) + " (in: " + sql.substr(0, 60) + ")");
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, long long v) { return check(sqlite3_bind_int64(s_, i, v)); }
  Stmt& bind(int i, double v) { return check(sqlite3_bind_double(s_, i, v)); }
  Stmt& bind(int i, const std::string& v) { return check(sqlite3_bind_text(s_, i, v.c_str(), -1, SQLITE_TRANSIENT)); }
  Stmt& bind_blob(int i, const void* p, std::size_t n) {
    return check(sqlite3_bind_blob64(s_, i, n ? p : "", n, SQLITE_TRANSIENT));
  }
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Error(db_.file() + ": " + sqlite3_errmsg(db_.get()));
  }
  void reset() { sqlite3_reset(s_), sqlite3_clear_bindings(s_); }
  long long i64(int c) const { return sqlite3_column_int64(s_, c); }
  double f64(int c) const { return sqlite3_column_double(s_, c); }
  std::string text(int c) const {
    const auto* t = sqlite3_column_text(s_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  std::pair<const unsigned char*, std::size_t> blob(int c) const {
    return {static_cast<const unsigned char*>(sqlite3_column_blob(s_, c)),
            static_cast<std::size_t>(sqlite3_column_bytes(s_, c))};
  }

 private:
  Stmt& check(int rc) {
    if (rc != SQLITE_OK) throw Error(db_.file() + ": " + sqlite3_errmsg(db_.get()));
    return *this;
  }
  Db& db_;
  sqlite3_stmt* s_ = nullptr;
};

std::map<std::string, std::string> read_meta(Db& db) {
  std::map<std::string, std::string> m;
  Stmt s(db, "SELECT key, value FROM meta");
  while (s.step()) m[s.text(0)] = s.text(1);
  return m;
}

bool has_table(Db& db, const char* name) {
  Stmt s(db, "SELECT 1 FROM sqlite_master WHERE name = ?");
  s.bind(1, std::string(name));
  return s.step();
}

bool has_column(Db& db, const char* table, const char* column) {
  Stmt s(db, std::string("SELECT 1 FROM pragma_table_info('") + table + "') WHERE name = ?");
  s.bind(1, std::string(column));
  return s.step();
}

// An encoded picture column (JPEG, PNG); empty for an empty blob. Throws `what` when the blob
// holds bytes that do not decode.
cv::Mat decode_blob(const std::pair<const unsigned char*, std::size_t>& blob, int flags, const std::string& what) {
  const auto [p, n] = blob;
  if (!n) return {};
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, static_cast<int>(n), CV_8U, const_cast<unsigned char*>(p)), flags);
  } catch (const cv::Exception&) {
  }
  if (m.empty()) throw Error(what);
  return m;
}

void put_meta(Db& db, const std::string& k, const std::string& v) {
  Stmt s(db, "INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)");
  s.bind(1, k).bind(2, v);
  s.step();
}

void create_schema(Db& db) {
  db.exec(
      "CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
      "CREATE TABLE IF NOT EXISTS sources(id INTEGER PRIMARY KEY, name TEXT NOT NULL, width INTEGER, height INTEGER);"
      "CREATE TABLE IF NOT EXISTS tiles(id INTEGER PRIMARY KEY, source INTEGER NOT NULL, x INTEGER, y INTEGER,"
      " w INTEGER, h INTEGER, affine BLOB NOT NULL, gsd_m REAL, extractor TEXT, n_features INTEGER,"
      " keypoints BLOB, desc_type INTEGER, desc_cols INTEGER, descriptors BLOB, image BLOB, data_cells BLOB,"
      " desc_scale REAL);"
      "CREATE VIRTUAL TABLE IF NOT EXISTS tile_rtree USING rtree(id, min_e, max_e, min_n, max_n);"
      "CREATE TABLE IF NOT EXISTS views(id INTEGER PRIMARY KEY, name TEXT NOT NULL, lat_deg REAL, lon_deg REAL,"
      " alt_m REAL, heading_deg REAL, height_m REAL, gsd_m REAL, georeference TEXT);");
}

void create_index_schema(Db& db) {
  db.exec(
      "CREATE TABLE IF NOT EXISTS global_index(key TEXT PRIMARY KEY, value BLOB NOT NULL);"
      "CREATE TABLE IF NOT EXISTS global_words(id INTEGER PRIMARY KEY, words BLOB NOT NULL);");
}

// ---- keypoints and descriptors as stored ----

// Positions in 1/q px from -1, q as large as a uint16 allows for the tile's size.
double position_steps(cv::Size tile) { return std::floor(65535.0 / (std::max(tile.width, tile.height) + 2)); }

std::vector<unsigned char> pack_keypoints(const std::vector<cv::KeyPoint>& kps, cv::Size tile) {
  std::vector<unsigned char> out(kps.size() * kPackedKeypointBytes);
  const double q = position_steps(tile);
  auto u16 = [](double v) { return static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L)); };
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const cv::KeyPoint& k = kps[i];
    const std::uint16_t u[4] = {u16((k.pt.x + 1) * q), u16((k.pt.y + 1) * q), u16(k.size * 16.0),
                                k.angle < 0 ? std::uint16_t(65535)
                                            : static_cast<std::uint16_t>(std::lround(std::fmod(k.angle, 360.0) / 360.0 * 65535) % 65535)};
    const float r = k.response;
    const std::int32_t o = k.octave;
    unsigned char* p = &out[i * kPackedKeypointBytes];
    std::memcpy(p, u, 8);
    std::memcpy(p + 8, &r, 4);
    std::memcpy(p + 12, &o, 4);
  }
  return out;
}

std::vector<cv::KeyPoint> unpack_keypoints(const unsigned char* p, std::size_t n, int format, cv::Size tile,
                                           const std::string& where) {
  const std::size_t each = format >= 2 ? kPackedKeypointBytes : 28;
  if (n % each != 0)
    throw Error(where + " has a keypoint blob of " + std::to_string(n) + " bytes (not " + std::to_string(each) +
                " per point)");
  std::vector<cv::KeyPoint> kps(n / each);
  const double q = position_steps(tile);
  for (std::size_t i = 0; i < kps.size(); ++i, p += each) {
    if (format >= 2) {
      std::uint16_t u[4];
      float r;
      std::int32_t o;
      std::memcpy(u, p, 8);
      std::memcpy(&r, p + 8, 4);
      std::memcpy(&o, p + 12, 4);
      kps[i] = cv::KeyPoint(static_cast<float>(u[0] / q - 1), static_cast<float>(u[1] / q - 1), u[2] / 16.f,
                            u[3] == 65535 ? -1.f : static_cast<float>(u[3] * (360.0 / 65535)), r, o, -1);
    } else {
      float f[5];
      std::int32_t k[2];
      std::memcpy(f, p, 20);
      std::memcpy(k, p + 20, 8);
      kps[i] = cv::KeyPoint(f[0], f[1], f[2], f[3], f[4], k[0], k[1]);
    }
  }
  return kps;
}

// Descriptors as one byte a value: CV_8U as they are (scale 0); float rows of whole numbers in
// 0..255 (SIFT's) exactly (scale 1); other float rows in steps of max / 255.
std::vector<unsigned char> pack_descriptors(const cv::Mat& d, double* scale) {
  const cv::Mat c = d.isContinuous() ? d : d.clone();
  std::vector<unsigned char> out(c.total());
  *scale = 0;
  if (c.empty()) return {};
  if (c.type() == CV_8U) {
    std::memcpy(out.data(), c.data, c.total());
    return out;
  }
  const float* f = c.ptr<float>();
  bool whole = true;
  float top = 0;
  for (std::size_t i = 0; i < c.total(); ++i) {
    whole = whole && f[i] >= 0 && f[i] <= 255 && f[i] == std::floor(f[i]);
    top = std::max(top, std::abs(f[i]));
  }
  *scale = whole ? 1.0 : (top > 0 ? top / 255.0 : 1.0);
  for (std::size_t i = 0; i < c.total(); ++i)
    out[i] = static_cast<unsigned char>(std::clamp(std::lround(std::max(0.f, f[i]) / *scale), 0L, 255L));
  return out;
}

cv::Mat unpack_descriptors(const unsigned char* p, std::size_t n, int rows, std::int64_t type, std::int64_t cols,
                           double scale, int format, const std::string& where) {
  if (rows == 0) return {};
  if ((type != CV_32F && type != CV_8U) || cols < 1 || cols > 4096)
    throw Error(where + " has descriptors of an unknown form (type " + std::to_string(type) + ", " +
                std::to_string(cols) + " columns)");
  const std::size_t want = std::size_t(rows) * cols * (format >= 2 || type == CV_8U ? 1 : sizeof(float));
  if (n != want) throw Error(where + " has descriptors of the wrong size");
  if (format < 2 || type == CV_8U) {
    cv::Mat d(rows, static_cast<int>(cols), static_cast<int>(type));
    std::memcpy(d.data, p, n);
    return d;
  }
  if (!(scale > 0) || !std::isfinite(scale)) throw Error(where + " has descriptors with no scale");
  cv::Mat b(rows, static_cast<int>(cols), CV_8U, const_cast<unsigned char*>(p)), d;
  b.convertTo(d, CV_32F, scale);
  return d;
}

void write_tile(Db& db, const MapTile& t, bool with_image, const ReferenceView* view) {
  const std::vector<unsigned char> kp = pack_keypoints(t.features.keypoints, t.rect.size());
  double desc_scale = 0;
  const std::vector<unsigned char> desc = pack_descriptors(t.features.descriptors, &desc_scale);
  std::vector<unsigned char> jpg;
  if (with_image && !t.image.empty()) cv::imencode(".jpg", t.image, jpg, {cv::IMWRITE_JPEG_QUALITY, 92});
  std::vector<unsigned char> cells;  // PNG of the 0/1 cells; empty: all of the tile has data
  if (!t.data_cells.empty()) cv::imencode(".png", t.data_cells, cells);
  // 6 float64 (the affine), or 9 (a projective georeference, row-major 3x3).
  double aff[9];
  std::size_t n_aff = 6;
  if (t.px_to_utm_projective) {
    n_aff = 9;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) aff[r * 3 + c] = (*t.px_to_utm_projective)(r, c);
  } else {
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) aff[r * 3 + c] = t.px_to_utm(r, c);
  }
  db.exec("BEGIN");
  {
    Stmt s(db,
           "INSERT OR REPLACE INTO tiles(id, source, x, y, w, h, affine, gsd_m, extractor, n_features, keypoints,"
           " desc_type, desc_cols, descriptors, image, data_cells, desc_scale) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    s.bind(1, (long long)t.id).bind(2, (long long)t.source).bind(3, (long long)t.rect.x).bind(4, (long long)t.rect.y);
    s.bind(5, (long long)t.rect.width).bind(6, (long long)t.rect.height).bind_blob(7, aff, n_aff * sizeof(double));
    s.bind(8, t.gsd_m).bind(9, t.features.extractor).bind(10, (long long)t.features.keypoints.size());
    s.bind_blob(11, kp.data(), kp.size()).bind(12, (long long)t.features.descriptors.type());
    s.bind(13, (long long)t.features.descriptors.cols);
    s.bind_blob(14, desc.data(), desc.size()).bind_blob(15, jpg.data(), jpg.size());
    s.bind_blob(16, cells.data(), cells.size()).bind(17, desc_scale);
    s.step();
    Stmt r(db, "INSERT OR REPLACE INTO tile_rtree(id, min_e, max_e, min_n, max_n) VALUES (?,?,?,?,?)");
    r.bind(1, (long long)t.id).bind(2, t.bounds.min().x()).bind(3, t.bounds.max().x());
    r.bind(4, t.bounds.min().y()).bind(5, t.bounds.max().y());
    r.step();
    if (view) {
      Stmt v(db,
             "INSERT OR REPLACE INTO views(id, name, lat_deg, lon_deg, alt_m, heading_deg, height_m, gsd_m,"
             " georeference) VALUES (?,?,?,?,?,?,?,?,?)");
      v.bind(1, (long long)t.id).bind(2, view->name).bind(3, view->lat_deg).bind(4, view->lon_deg);
      v.bind(5, view->alt_m).bind(6, view->heading_deg).bind(7, view->height_m).bind(8, view->gsd_m);
      v.bind(9, view->georeference);
      v.step();
    }
  }
  db.exec("COMMIT");
}

// A meta value as a number; Error naming the file and the key when it is not one (a corrupt
// or hand-edited database).
template <class T>
T meta_number(const std::filesystem::path& file, std::map<std::string, std::string>& meta, const std::string& key) {
  const std::string& v = meta[key];
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || errno != 0 || !std::isfinite(x) ||
      (std::is_integral_v<T> && (x != std::floor(x) || std::abs(x) > 9e15)))
    throw Error(file.string() + ": corrupt tile database: meta '" + key + "' is '" + v + "', not a number");
  return static_cast<T>(x);
}

// The columns a tile read selects, in this order (tile_from_row).
std::string tile_columns(Db& db, bool with_images) {
  return std::string("id, source, x, y, w, h, affine, gsd_m, extractor, keypoints, desc_type, desc_cols, descriptors, ") +
         (with_images ? "image" : "NULL") + (has_column(db, "tiles", "data_cells") ? ", data_cells" : ", NULL") +
         (has_column(db, "tiles", "desc_scale") ? ", desc_scale" : ", NULL");
}

// A tile's georeference from its row (columns 0-7 of tile_columns).
MapTile header_from_row(const Stmt& s, const std::string& file) {
  MapTile t;
  t.id = static_cast<int>(s.i64(0));
  t.source = static_cast<int>(s.i64(1));
  t.rect = cv::Rect(int(s.i64(2)), int(s.i64(3)), int(s.i64(4)), int(s.i64(5)));
  const std::string tile = file + ": tile " + std::to_string(t.id);
  if (t.rect.width <= 0 || t.rect.height <= 0 || t.rect.width > 65536 || t.rect.height > 65536)
    throw Error(tile + " has an empty extent");
  auto [ap, an] = s.blob(6);
  if (an != 6 * sizeof(double) && an != 9 * sizeof(double)) throw Error(tile + " has a bad affine");
  double aff[9];
  std::memcpy(aff, ap, an);
  if (an == 9 * sizeof(double)) {
    Eigen::Matrix3d H;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H(r, c) = aff[r * 3 + c];
    t.set_projective(H);
  } else {
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) t.px_to_utm(r, c) = aff[r * 3 + c];
  }
  t.gsd_m = s.f64(7);
  t.update_bounds();
  return t;
}

MapTile tile_from_row(const Stmt& s, int format, bool with_images, const std::string& file) {
  MapTile t = header_from_row(s, file);
  const std::string tile = file + ": tile " + std::to_string(t.id);
  t.features.extractor = s.text(8);
  auto [kp, kn] = s.blob(9);
  t.features.keypoints = unpack_keypoints(kp, kn, format, t.rect.size(), tile);
  auto [dp, dn] = s.blob(12);
  t.features.descriptors = unpack_descriptors(dp, dn, static_cast<int>(t.features.keypoints.size()), s.i64(10),
                                              s.i64(11), s.f64(15), format, tile);
  t.features.image_size = t.rect.size();
  if (with_images) t.image = decode_blob(s.blob(13), cv::IMREAD_UNCHANGED, tile + " has an image that does not decode");
  t.data_cells = decode_blob(s.blob(14), cv::IMREAD_GRAYSCALE, tile + " has data cells that do not decode");
  return t;
}

// What a reader needs of a file's header, checked: the format, completeness and the MapInfo.
struct Header {
  int format = 1;
  int tiles = 0;
  std::size_t largest_tile_bytes = 0, largest_feature_bytes = 0;
  MapInfo info;
  bool images = false;
};

Header read_header(Db& db, const std::filesystem::path& file) {
  if (!has_table(db, "meta") || !has_table(db, "tiles"))
    throw Error(file.string() + ": an SQLite file, but not a skyfix tile database (no meta/tiles tables)");
  auto meta = read_meta(db);
  Header h;
  if (meta["format"].empty() || meta_number<int>(file, meta, "format") > kFormat)
    throw Error(file.string() + ": tile database format " + meta["format"] + " is newer than this skyfix reads (" +
                std::to_string(kFormat) + ")");
  h.format = meta_number<int>(file, meta, "format");
  if (meta.count("shard"))
    throw Error(file.string() + ": part " + meta["shard"] + " of a map (db build --shard), not a whole map; join " +
                "every part with `skyfix db merge PART... --out MAP.db`");
  if (meta["complete"] != "1") {
    long long have = 0;
    Stmt s(db, "SELECT COUNT(*) FROM tiles");
    if (s.step()) have = s.i64(0);
    throw Error(file.string() + ": unfinished build (" + std::to_string(have) +
                " tiles so far); run the same `skyfix db build` (or `db prepare`) command again to resume it");
  }
  MapInfo& m = h.info;
  m.utm_zone = meta_number<int>(file, meta, "utm_zone");
  m.north = meta["north"] == "1";
  m.extractor = meta["extractor"];
  m.build.tile_px = meta_number<int>(file, meta, "tile_px");
  m.build.overlap = meta_number<double>(file, meta, "overlap");
  m.build.features.kind = meta["features"];
  if (meta.count("n_features")) m.build.features.n_features = meta_number<int>(file, meta, "n_features");
  m.build.features.rootsift = meta["rootsift"] == "1";
  if (meta.count("feature_params")) {
    m.feature_type = meta["features"];
    m.feature_params = meta["feature_params"];
    m.descriptor_params = meta["descriptor_params"];
  }
  h.images = meta["keep_images"] == "1";
  m.build.keep_images = h.images;
  m.max_affine_error_m = meta.count("max_affine_error_m") ? meta_number<double>(file, meta, "max_affine_error_m") : 0;
  m.map_sigma_m = meta.count("map_sigma_m") ? meta_number<double>(file, meta, "map_sigma_m") : NAN;
  m.kind = meta.count("kind") ? meta["kind"] : "raster";
  {
    Stmt s(db, "SELECT id, name, width, height FROM sources ORDER BY id");
    while (s.step()) m.sources.push_back({s.text(1), static_cast<int>(s.i64(2)), static_cast<int>(s.i64(3))});
  }
  if (meta.count("tiles")) {
    h.tiles = meta_number<int>(file, meta, "tiles");
  } else {  // a format 1 file written before the count was kept
    Stmt s(db, "SELECT COUNT(*) FROM tiles");
    if (s.step()) h.tiles = static_cast<int>(s.i64(0));
  }
  if (h.tiles < 0) throw Error(file.string() + ": corrupt tile database: a negative tile count");
  if (meta.count("largest_tile_bytes"))
    h.largest_tile_bytes = meta_number<std::size_t>(file, meta, "largest_tile_bytes");
  if (meta.count("largest_feature_bytes"))
    h.largest_feature_bytes = meta_number<std::size_t>(file, meta, "largest_feature_bytes");
  return h;
}

std::string mb(std::size_t bytes) { return fmt::format("{:.1f} MB", bytes / 1e6); }

// Trains the vocabulary on tiles spread over the map, then writes every tile's words, in
// batches quantized in parallel (global_index.h).
double write_global_index(Db& db, const std::filesystem::path& file, int format, int n_tiles,
                          const GlobalIndexOptions& o, int threads, const StoreProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string why = o.validate(); !why.empty()) throw Error("global index: " + why);
  create_index_schema(db);
  const bool scaled = has_column(db, "tiles", "desc_scale");
  Stmt read(db, std::string("SELECT w, h, keypoints, n_features, desc_type, desc_cols, descriptors, ") +
                    (scaled ? "desc_scale" : "NULL") + " FROM tiles WHERE id = ?");
  auto features = [&](int id) {
    read.reset();
    read.bind(1, (long long)id);
    const std::string where = file.string() + ": tile " + std::to_string(id);
    if (!read.step()) throw Error(where + " is missing");
    msg::Features f;
    auto [kp, kn] = read.blob(2);
    f.keypoints = unpack_keypoints(kp, kn, format, cv::Size(int(read.i64(0)), int(read.i64(1))), where);
    auto [p, n] = read.blob(6);
    f.descriptors = unpack_descriptors(p, n, static_cast<int>(f.keypoints.size()), read.i64(4), read.i64(5),
                                       read.f64(7), format, where);
    return f;
  };
  db.exec("BEGIN");
  db.exec("DELETE FROM global_words; DELETE FROM global_index; DELETE FROM meta WHERE key = 'global_index';");
  db.exec("COMMIT");
  // The vocabulary: an even share of rows from each sampled tile, its strongest first.
  const std::vector<int> sample = spread_sample(n_tiles, o.train_tiles);
  const int per_tile = std::max(1, (o.train_descriptors + static_cast<int>(sample.size()) - 1) / std::max<int>(1, sample.size()));
  std::vector<cv::Mat> rows;
  for (std::size_t k = 0; k < sample.size(); ++k) {
    const msg::Features f = features(sample[k]);
    for (int r : spread_sample(f.descriptors.rows, per_tile)) rows.push_back(f.descriptors.row(r));
    if (progress) progress("global index: vocabulary", static_cast<int>(k + 1), static_cast<int>(sample.size()));
  }
  cv::Mat all;
  if (!rows.empty()) cv::vconcat(rows, all);
  rows.clear();
  if (n_tiles < 2 || all.rows < o.branching) return 0;  // too small to rank: every tile is verified
  const Vocabulary vocabulary = Vocabulary::train(all, o);
  all.release();
  const int batch = 64;
  for (int b = 0; b < n_tiles; b += batch) {
    const int n = std::min(batch, n_tiles - b);
    std::vector<msg::Features> f(n);
    for (int k = 0; k < n; ++k) f[k] = features(b + k);
    std::vector<std::string> words(n);
    parallel_tiles(n, threads, [&](int k) { words[k] = encode_words(tile_words(vocabulary, f[k], o.index_features)); });
    db.exec("BEGIN");
    Stmt w(db, "INSERT OR REPLACE INTO global_words(id, words) VALUES (?, ?)");
    for (int k = 0; k < n; ++k) {
      w.reset();
      w.bind(1, (long long)(b + k)).bind_blob(2, words[k].data(), words[k].size());
      w.step();
    }
    db.exec("COMMIT");
    if (progress) progress("global index: words", b + n, n_tiles);
  }
  const std::string v = vocabulary.serialize();
  Stmt w(db, "INSERT OR REPLACE INTO global_index(key, value) VALUES ('vocabulary', ?)");
  w.bind_blob(1, v.data(), v.size());
  w.step();
  put_meta(db, "global_index", o.str() + fmt::format(" words={}", vocabulary.words()));
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int default_threads(int threads) {
  return threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace

std::size_t tile_memory_bytes(const MapTile& t) {
  return sizeof(MapTile) + t.features.keypoints.size() * sizeof(cv::KeyPoint) +
         t.features.descriptors.total() * t.features.descriptors.elemSize() + t.image.total() * t.image.elemSize() +
         t.data_cells.total();
}

std::optional<std::pair<int, int>> parse_shard(const std::string& text) {
  int k = 0, n = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &k, &n, &rest) != 2 || n < 1 || k < 0 || k >= n) return std::nullopt;
  return std::make_pair(k, n);
}

std::string shard_text(int k, int n) { return std::to_string(k) + "/" + std::to_string(n); }

MapStoreBuildReport build_map_store(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o,
                                    const std::filesystem::path& out, const MapStoreWrite& w) {
  if (rasters.empty()) throw Error("db build: no rasters");
  return write_map_store(raster_build_plan(rasters, o), o, out, w);
}

MapStoreBuildReport write_map_store(const MapBuildPlan& plan, const MapBuildOptions& o, const std::filesystem::path& out,
                                    const MapStoreWrite& w) {
  if (w.shards < 1 || w.shard < 0 || w.shard >= w.shards)
    throw Error("db build: part " + shard_text(w.shard, w.shards) +
                ": give K/N with 0 <= K < N");
  const bool force = w.force;
  const auto& progress = w.progress;
  std::map<std::string, std::string> want = plan.settings;
  want["kind"] = plan.kind;
  want["format"] = std::to_string(kFormat);
  if (w.shards > 1) want["shard"] = shard_text(w.shard, w.shards);
  if (std::filesystem::exists(out)) {
    if (!is_map_database(out))
      throw Error(out.string() + ": exists and is not a tile database; choose another --out (nothing was written)");
    Db probe(out, SQLITE_OPEN_READWRITE);
    const bool ours = has_table(probe, "meta");
    auto have = ours ? read_meta(probe) : std::map<std::string, std::string>{};
    if (ours && have["kind"].empty()) have["kind"] = "raster";  // files from before reference views
    std::string diff;
    // A long value (the list of sources) is shortened: the key names what changed.
    auto shown = [](const std::string& v) { return v.size() <= 80 ? v : v.substr(0, 60) + "... (" + std::to_string(v.size()) + " characters)"; };
    for (const auto& [k, v] : want)
      if (have[k] != v)
        diff += " " + k + " (file: " + (have[k].empty() ? "none" : shown(have[k])) + ", now: " + shown(v) + ")";
    if (!diff.empty()) {
      if (!force)
        throw Error(out.string() + ": was built with other settings:" + diff +
                    "; pass --force to rebuild it, or choose another --out");
      std::filesystem::remove(out);
    }
  }
  Db db(out, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  db.exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
  create_schema(db);

  db.exec("BEGIN");
  for (const auto& [k, v] : want) put_meta(db, k, v);
  put_meta(db, "utm_zone", std::to_string(plan.utm_zone));
  put_meta(db, "north", plan.north ? "1" : "0");
  if (!o.stage) put_meta(db, "extractor", extractor_name(o.features));  // a stage's: from its first tile
  put_meta(db, "complete", "0");
  for (std::size_t i = 0; i < plan.sources.size(); ++i) {
    Stmt s(db, "INSERT OR REPLACE INTO sources(id, name, width, height) VALUES (?,?,?,?)");
    s.bind(1, (long long)i).bind(2, plan.sources[i].name).bind(3, (long long)plan.sources[i].width);
    s.bind(4, (long long)plan.sources[i].height);
    s.step();
  }
  db.exec("COMMIT");

  std::set<int> present;
  {
    Stmt s(db, "SELECT id FROM tiles");
    while (s.step()) present.insert(static_cast<int>(s.i64(0)));
  }
  MapStoreBuildReport rep;
  // This part's tiles (all of them for a whole map), by id.
  const int first = static_cast<int>(static_cast<long long>(plan.tiles) * w.shard / w.shards);
  const int last = static_cast<int>(static_cast<long long>(plan.tiles) * (w.shard + 1) / w.shards);
  rep.tiles = last - first;
  std::vector<int> todo;
  for (int i = first; i < last; ++i)
    if (present.count(i)) ++rep.reused;
    else todo.push_back(i);
  int done = rep.reused;
  if (progress) progress(done, rep.tiles);
  auto meta = read_meta(db);
  double worst = meta.count("max_affine_error_m") ? std::stod(meta["max_affine_error_m"]) : 0;
  std::size_t largest = meta.count("largest_tile_bytes") ? std::stoull(meta["largest_tile_bytes"]) : 0;
  std::size_t largest_features = meta.count("largest_feature_bytes") ? std::stoull(meta["largest_feature_bytes"]) : 0;
  // Batches of tiles extracted in parallel, each tile then committed on its own.
  const int threads = default_threads(o.threads);
  const std::size_t batch = static_cast<std::size_t>(2 * threads);
  for (std::size_t b = 0; b < todo.size(); b += batch) {
    const std::size_t n = std::min(batch, todo.size() - b);
    std::vector<MapTile> tiles(n);
    std::vector<double> err(n, 0);
    std::vector<ReferenceView> views(n);
    parallel_tiles(static_cast<int>(n), threads, [&](int k) {
      const ImageFeaturesFn ex = map_extractor(o);
      const int id = todo[b + k];
      tiles[k] = plan.make(id, ex, &err[k], &views[k]);
      tiles[k].id = id;
    });
    if (o.stage && b == 0 && n > 0) put_meta(db, "extractor", tiles[0].features.extractor);  // once: the stage's tag
    for (std::size_t k = 0; k < n; ++k) {
      write_tile(db, tiles[k], o.keep_images, plan.kind == "views" ? &views[k] : nullptr);
      worst = std::max(worst, err[k]);
      if (!o.keep_images) tiles[k].image.release();
      largest = std::max(largest, tile_memory_bytes(tiles[k]));
      tiles[k].image.release();
      largest_features = std::max(largest_features, tile_memory_bytes(tiles[k]));
      ++done;
      if (progress) progress(done, rep.tiles);
    }
    db.exec("BEGIN");
    put_meta(db, "max_affine_error_m", std::to_string(worst));
    put_meta(db, "largest_tile_bytes", std::to_string(largest));
    put_meta(db, "largest_feature_bytes", std::to_string(largest_features));
    db.exec("COMMIT");
  }
  {
    Stmt s(db, "SELECT COALESCE(SUM(n_features), 0) FROM tiles");
    if (s.step()) rep.features = static_cast<std::size_t>(s.i64(0));
  }
  put_meta(db, "tiles", std::to_string(plan.tiles));
  if (w.shards > 1) put_meta(db, "shard_tiles", std::to_string(rep.tiles));
  if (std::isfinite(o.map_sigma_m)) put_meta(db, "map_sigma_m", fmt::format("{}", o.map_sigma_m));
  if (w.shards == 1) rep.index_s = write_global_index(db, out, kFormat, rep.tiles, w.index, threads, w.index_progress);
  put_meta(db, "complete", "1");
  db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  return rep;
}

double index_map_store(const std::filesystem::path& file, const GlobalIndexOptions& o, const StoreProgress& progress) {
  if (!std::filesystem::exists(file)) throw Error(file.string() + ": no such tile database");
  if (!is_map_database(file)) throw Error(file.string() + ": not a tile database (not an SQLite file)");
  Db db(file, SQLITE_OPEN_READWRITE);
  const Header h = read_header(db, file);
  db.exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
  const double s = write_global_index(db, file, h.format, h.tiles, o, 0, progress);
  db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  return s;
}

MapStoreBuildReport merge_map_stores(const std::vector<std::filesystem::path>& parts, const std::filesystem::path& out,
                                     bool force, const GlobalIndexOptions& index, const StoreProgress& progress) {
  if (parts.empty()) throw Error("db merge: no parts given");
  // Keys a part has of its own; every other meta key is a setting the parts must share.
  const std::set<std::string> own{"shard", "shard_tiles", "complete", "max_affine_error_m", "largest_tile_bytes",
                                  "largest_feature_bytes", "global_index"};
  struct Part {
    std::filesystem::path file;
    std::map<std::string, std::string> meta;
    int k = 0, n = 0;
  };
  std::vector<Part> got;
  for (const auto& f : parts) {
    if (!std::filesystem::exists(f)) throw Error(f.string() + ": no such part");
    if (!is_map_database(f)) throw Error(f.string() + ": not a tile database (not an SQLite file)");
    if (std::filesystem::exists(out) && std::filesystem::equivalent(f, out))
      throw Error(f.string() + ": is also --out; write the merged map to another file");
    Db db(f, SQLITE_OPEN_READONLY);
    if (!has_table(db, "meta")) throw Error(f.string() + ": not a skyfix tile database");
    Part p{f, read_meta(db)};
    const std::string& shard = p.meta["shard"];
    const auto kn = parse_shard(shard);
    if (!kn) throw Error(f.string() + ": a whole map, not a part of one (parts come from `skyfix db build ... --shard K/N`)");
    std::tie(p.k, p.n) = *kn;
    if (p.meta["complete"] != "1")
      throw Error(f.string() + ": part " + shard + " is unfinished; run its `skyfix db build ... --shard " + shard +
                  "` again to resume it");
    got.push_back(std::move(p));
  }
  const Part& ref = got.front();
  std::vector<const Part*> by_k(ref.n, nullptr);
  for (const Part& p : got) {
    if (p.n != ref.n)
      throw Error(p.file.string() + ": part " + p.meta.at("shard") + ", but " + ref.file.string() + " is part " +
                  ref.meta.at("shard") + ": the parts of one build share N");
    if (by_k[p.k])
      throw Error(p.file.string() + ": part " + p.meta.at("shard") + " given twice (also " + by_k[p.k]->file.string() + ")");
    by_k[p.k] = &p;
    std::set<std::string> keys;
    for (const auto& [k, v] : ref.meta) keys.insert(k);
    for (const auto& [k, v] : p.meta) keys.insert(k);
    for (const std::string& k : keys) {
      if (own.count(k)) continue;
      const auto a = ref.meta.find(k), b = p.meta.find(k);
      const std::string va = a == ref.meta.end() ? "none" : a->second, vb = b == p.meta.end() ? "none" : b->second;
      if (va != vb)
        throw Error(p.file.string() + ": built with other settings than " + ref.file.string() + ": " + k + " (" +
                    (vb.size() > 80 ? vb.substr(0, 60) + "..." : vb) + " against " +
                    (va.size() > 80 ? va.substr(0, 60) + "..." : va) + "); build every part with the same command");
    }
  }
  for (int k = 0; k < ref.n; ++k)
    if (!by_k[k])
      throw Error("db merge: part " + shard_text(k, ref.n) + " is missing (build it with " +
                  "`skyfix db build ... --shard " + shard_text(k, ref.n) + "`)");
  if (std::filesystem::exists(out)) {
    if (!force) throw Error(out.string() + ": exists; pass --force to replace it, or choose another --out");
    std::filesystem::remove(out);
  }
  const std::filesystem::path tmp = out.string() + ".merging";
  std::filesystem::remove(tmp);
  MapStoreBuildReport rep;
  try {
    Db db(tmp, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    db.exec("PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;");
    create_schema(db);
    double worst = 0;
    std::size_t largest = 0, largest_features = 0;
    for (int k = 0; k < ref.n; ++k) {
      const Part& p = *by_k[k];
      Stmt attach(db, "ATTACH DATABASE ? AS part");
      attach.bind(1, p.file.string());
      attach.step();
      db.exec("BEGIN");
      if (k == 0) db.exec("INSERT INTO meta SELECT * FROM part.meta; INSERT INTO sources SELECT * FROM part.sources;");
      db.exec("INSERT INTO tiles SELECT * FROM part.tiles; INSERT INTO tile_rtree SELECT * FROM part.tile_rtree;");
      if (has_table(db, "views")) db.exec("INSERT INTO views SELECT * FROM part.views;");
      db.exec("COMMIT");
      db.exec("DETACH DATABASE part");
      auto m = p.meta;
      if (m.count("max_affine_error_m")) worst = std::max(worst, std::stod(m["max_affine_error_m"]));
      if (m.count("largest_tile_bytes")) largest = std::max<std::size_t>(largest, std::stoull(m["largest_tile_bytes"]));
      if (m.count("largest_feature_bytes"))
        largest_features = std::max<std::size_t>(largest_features, std::stoull(m["largest_feature_bytes"]));
      if (progress) progress("parts", k + 1, ref.n);
    }
    db.exec("DELETE FROM meta WHERE key IN ('shard', 'shard_tiles', 'global_index')");
    put_meta(db, "complete", "0");
    put_meta(db, "max_affine_error_m", std::to_string(worst));
    put_meta(db, "largest_tile_bytes", std::to_string(largest));
    put_meta(db, "largest_feature_bytes", std::to_string(largest_features));
    auto meta = read_meta(db);
    rep.tiles = meta_number<int>(tmp, meta, "tiles");
    {
      Stmt s(db, "SELECT COUNT(*), COALESCE(MIN(id), 0), COALESCE(MAX(id), -1), COALESCE(SUM(n_features), 0) FROM tiles");
      s.step();
      if (s.i64(0) != rep.tiles || s.i64(1) != 0 || s.i64(2) != rep.tiles - 1)
        throw Error("db merge: the parts hold " + std::to_string(s.i64(0)) + " tiles (ids " + std::to_string(s.i64(1)) +
                    ".." + std::to_string(s.i64(2)) + "), the map has " + std::to_string(rep.tiles));
      rep.features = static_cast<std::size_t>(s.i64(3));
    }
    rep.index_s = write_global_index(db, tmp, kFormat, rep.tiles, index, 0, progress);
    put_meta(db, "complete", "1");
  } catch (...) {
    std::filesystem::remove(tmp);
    throw;
  }
  std::filesystem::rename(tmp, out);
  return rep;
}

// ---- MapStore ----

struct MapStore::Impl {
  Impl(const std::filesystem::path& f, const MapStoreOptions& o)
      : file(f), db(f, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX), options(o) {}
  std::filesystem::path file;
  mutable std::mutex mu;  // the connection and the cache
  Db db;
  MapStoreOptions options;
  Header header;
  std::string columns;
  bool images = false;  // tile() reads the pixels too
  bool views = false;   // a views map: tile() reads each view's ground height too
  std::size_t budget = 0;
  // LRU: most recent at the front.
  mutable std::list<int> order;
  struct Entry {
    std::shared_ptr<const MapTile> tile;
    std::list<int>::iterator at;
    std::size_t bytes;
  };
  mutable std::unordered_map<int, Entry> cache;
  mutable CacheStats stats;
  mutable std::once_flag index_once;
  mutable std::unique_ptr<GlobalIndex> index;

  MapTile read(int id) const {  // under mu
    Stmt s(const_cast<Db&>(db), "SELECT " + columns + " FROM tiles WHERE id = ?");
    s.bind(1, (long long)id);
    if (!s.step()) throw Error(file.string() + ": tile " + std::to_string(id) + " is missing");
    MapTile t = tile_from_row(s, header.format, images, file.string());
    if (views) {  // a reference view's ground: its camera's altitude less its height above it
      Stmt v(const_cast<Db&>(db), "SELECT alt_m - height_m FROM views WHERE id = ?");
      v.bind(1, (long long)id);
      if (v.step()) t.ground_alt_m = v.f64(0);
    }
    return t;
  }

  void load_index() const {
    Db& d = const_cast<Db&>(db);
    std::lock_guard<std::mutex> lock(mu);
    if (!has_table(d, "global_index") || !has_table(d, "global_words")) return;
    const std::string rebuild = "; run `skyfix db index " + file.string() + "` to rebuild it";
    std::string bytes;
    {
      Stmt s(d, "SELECT value FROM global_index WHERE key = 'vocabulary'");
      if (!s.step()) return;
      auto [p, n] = s.blob(0);
      bytes.assign(reinterpret_cast<const char*>(p), n);
    }
    auto gi = std::make_unique<GlobalIndex>();
    try {
      gi->vocabulary = Vocabulary::deserialize(bytes);
    } catch (const Error& e) {
      throw Error(file.string() + ": " + e.what() + rebuild);
    }
    gi->index = InvertedIndex(gi->vocabulary.words());
    Stmt s(d, "SELECT id, words FROM global_words ORDER BY id");
    int expect = 0;
    while (s.step()) {
      auto [p, n] = s.blob(1);
      if (s.i64(0) != expect) break;
      try {
        gi->index.add(expect, decode_words(std::string(reinterpret_cast<const char*>(p), n)));
      } catch (const Error& e) {
        throw Error(file.string() + ": tile " + std::to_string(expect) + "'s words: " + e.what() + rebuild);
      }
      ++expect;
    }
    if (expect != header.tiles)
      throw Error(file.string() + ": the global index holds " + std::to_string(expect) + " of " +
                  std::to_string(header.tiles) + " tiles" + rebuild);
    gi->index.finish();
    gi->settings = read_meta(d)["global_index"];
    index = std::move(gi);
  }
};

MapStore::MapStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MapStore::~MapStore() = default;

std::shared_ptr<MapStore> MapStore::open(const std::filesystem::path& file, const MapStoreOptions& o) {
  if (!std::filesystem::exists(file)) throw Error(file.string() + ": no such tile database");
  if (!is_map_database(file)) throw Error(file.string() + ": not a tile database (not an SQLite file)");
  if (!(o.cache_mb > 0)) throw Error(file.string() + ": cache_mb must be above 0");
  auto impl = std::make_unique<Impl>(file, o);
  impl->header = read_header(impl->db, file);
  impl->images = impl->header.images && o.images;
  impl->columns = tile_columns(impl->db, impl->images);
  impl->views = impl->header.info.kind == "views" && has_table(impl->db, "views");
  impl->budget = static_cast<std::size_t>(o.cache_mb * 1e6);
  impl->stats.budget = impl->budget;
  const std::size_t largest = impl->images ? impl->header.largest_tile_bytes : impl->header.largest_feature_bytes;
  if (largest > impl->budget)
    throw Error(file.string() + ": its largest tile takes " + mb(largest) + " in memory, more than cache_mb (" +
                mb(impl->budget) + "); give cache_mb at least " + std::to_string(static_cast<long long>(std::ceil(largest / 1e6))) +
                (impl->images ? " (or read no tile images)" : ""));
  return std::shared_ptr<MapStore>(new MapStore(std::move(impl)));
}

const MapInfo& MapStore::info() const { return impl_->header.info; }
int MapStore::size() const { return impl_->header.tiles; }
bool MapStore::has_images() const { return impl_->header.images; }

cv::Mat MapStore::tile_image(int id) const {
  Impl& m = *impl_;
  if (id < 0 || id >= m.header.tiles)
    throw Error(m.file.string() + ": no tile " + std::to_string(id) + " (the map has " + std::to_string(m.header.tiles) + ")");
  if (!m.header.images) return {};
  std::vector<unsigned char> bytes;
  {
    std::lock_guard<std::mutex> lock(m.mu);
    if (auto it = m.cache.find(id); it != m.cache.end() && !it->second.tile->image.empty()) return it->second.tile->image;
    Stmt s(m.db, "SELECT image FROM tiles WHERE id = ?");
    s.bind(1, (long long)id);
    if (!s.step()) throw Error(m.file.string() + ": tile " + std::to_string(id) + " is missing");
    const auto [p, n] = s.blob(0);
    bytes.assign(p, p + n);
  }
  return decode_blob({bytes.data(), bytes.size()}, cv::IMREAD_UNCHANGED,
                     m.file.string() + ": tile " + std::to_string(id) + " has an image that does not decode");
}
const std::filesystem::path& MapStore::file() const { return impl_->file; }
int MapStore::format() const { return impl_->header.format; }
std::size_t MapStore::largest_tile_bytes() const {
  return impl_->images ? impl_->header.largest_tile_bytes : impl_->header.largest_feature_bytes;
}

MapStore::CacheStats MapStore::cache_stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->stats;
}

std::shared_ptr<const MapTile> MapStore::tile(int id) const {
  Impl& m = *impl_;
  if (id < 0 || id >= m.header.tiles)
    throw Error(m.file.string() + ": no tile " + std::to_string(id) + " (the map has " + std::to_string(m.header.tiles) + ")");
  std::lock_guard<std::mutex> lock(m.mu);
  if (auto it = m.cache.find(id); it != m.cache.end()) {
    m.order.splice(m.order.begin(), m.order, it->second.at);
    ++m.stats.hits;
    return it->second.tile;
  }
  auto t = std::make_shared<const MapTile>(m.read(id));
  ++m.stats.reads;
  const std::size_t bytes = tile_memory_bytes(*t);
  while (!m.order.empty() && m.stats.bytes + bytes > m.budget) {
    const int victim = m.order.back();
    m.order.pop_back();
    m.stats.bytes -= m.cache[victim].bytes;
    m.cache.erase(victim);
    ++m.stats.evictions;
  }
  m.order.push_front(id);
  m.cache[id] = Impl::Entry{t, m.order.begin(), bytes};
  m.stats.bytes += bytes;
  return t;
}

MapTile MapStore::tile_header(int id) const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  Stmt s(impl_->db, "SELECT id, source, x, y, w, h, affine, gsd_m FROM tiles WHERE id = ?");
  s.bind(1, (long long)id);
  if (!s.step()) throw Error(impl_->file.string() + ": tile " + std::to_string(id) + " is missing");
  return header_from_row(s, impl_->file.string());
}

std::vector<int> MapStore::tiles_near(const Eigen::Vector2d& utm, double radius_m) const {
  // The R*Tree's boxes are float32 (rounded outwards): candidates from it, exact extents from
  // the tiles' georeferences (their rows' first columns: no blob of features is read).
  std::vector<std::pair<int, Eigen::AlignedBox2d>> boxes;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    Stmt q(impl_->db,
           "SELECT t.id, t.source, t.x, t.y, t.w, t.h, t.affine, t.gsd_m FROM tile_rtree r JOIN tiles t ON t.id = r.id"
           " WHERE r.max_e >= ? AND r.min_e <= ? AND r.max_n >= ? AND r.min_n <= ?");
    q.bind(1, utm.x() - radius_m - 1).bind(2, utm.x() + radius_m + 1);
    q.bind(3, utm.y() - radius_m - 1).bind(4, utm.y() + radius_m + 1);
    while (q.step()) {
      const MapTile h = header_from_row(q, impl_->file.string());
      boxes.emplace_back(h.id, h.bounds);
    }
  }
  return nearest_tiles(boxes, utm, radius_m);
}

const GlobalIndex* MapStore::global_index() const {
  std::call_once(impl_->index_once, [this] { impl_->load_index(); });
  return impl_->index.get();
}

MapDatabase load_map_store(const std::filesystem::path& file, bool with_images) {
  MapStoreOptions o;
  o.images = with_images;
  o.cache_mb = 1e12;  // read tile by tile below, not through the cache
  const auto store = MapStore::open(file, o);
  MapDatabase m;
  static_cast<MapInfo&>(m) = store->info();
  m.build.keep_images = store->has_images() && with_images;
  Db db(file, SQLITE_OPEN_READONLY);
  if (m.kind == "views" && has_table(db, "views")) {
    Stmt v(db, "SELECT name, lat_deg, lon_deg, alt_m, heading_deg, height_m, gsd_m, georeference FROM views ORDER BY id");
    while (v.step())
      m.views.push_back({v.text(0), v.f64(1), v.f64(2), v.f64(3), v.f64(4), v.f64(5), v.f64(6), v.text(7)});
  }
  const bool images = store->has_images() && with_images;
  Stmt s(db, "SELECT " + tile_columns(db, images) + " FROM tiles ORDER BY id");
  while (s.step()) m.tiles.push_back(tile_from_row(s, store->format(), images, file.string()));
  for (std::size_t i = 0; i < m.views.size() && i < m.tiles.size(); ++i)
    m.tiles[i].ground_alt_m = m.views[i].alt_m - m.views[i].height_m;
  if (store->size() != static_cast<int>(m.tiles.size()))
    throw Error(file.string() + ": holds " + std::to_string(m.tiles.size()) + " tiles, its header says " +
                std::to_string(store->size()));
  for (std::size_t i = 0; i < m.tiles.size(); ++i)
    if (m.tiles[i].id != static_cast<int>(i)) throw Error(file.string() + ": tile ids are not 0..N-1");
  return m;
}

std::vector<int> query_map_store(const std::filesystem::path& file, double min_e, double min_n, double max_e,
                                 double max_n) {
  Db db(file, SQLITE_OPEN_READONLY);
  Stmt s(db, "SELECT id FROM tile_rtree WHERE max_e >= ? AND min_e <= ? AND max_n >= ? AND min_n <= ? ORDER BY id");
  s.bind(1, min_e).bind(2, max_e).bind(3, min_n).bind(4, max_n);
  std::vector<int> ids;
  while (s.step()) ids.push_back(static_cast<int>(s.i64(0)));
  return ids;
}

double map_store_ground_resolution_m(const std::filesystem::path& file) {
  Db db(file, SQLITE_OPEN_READONLY);
  if (!has_table(db, "tiles")) throw Error(file.string() + ": not a skyfix tile database");
  std::vector<double> g;
  Stmt s(db, "SELECT gsd_m FROM tiles WHERE gsd_m > 0");
  while (s.step()) g.push_back(s.f64(0));
  if (g.empty()) throw Error(file.string() + ": no tiles with a ground resolution; build the map again (skyfix db build)");
  std::nth_element(g.begin(), g.begin() + g.size() / 2, g.end());
  return g[g.size() / 2];
}

std::string describe_map_store(const std::filesystem::path& file) {
  Db db(file, SQLITE_OPEN_READONLY);
  if (!has_table(db, "meta")) throw Error(file.string() + ": not a skyfix tile database");
  auto meta = read_meta(db);
  std::ostringstream o;
  long long tiles = 0, feats = 0, kp_bytes = 0, desc_bytes = 0, image_bytes = 0;
  {
    Stmt s(db,
           "SELECT COUNT(*), COALESCE(SUM(n_features), 0), COALESCE(SUM(LENGTH(keypoints)), 0),"
           " COALESCE(SUM(LENGTH(descriptors)), 0), COALESCE(SUM(LENGTH(image)), 0) FROM tiles");
    if (s.step()) tiles = s.i64(0), feats = s.i64(1), kp_bytes = s.i64(2), desc_bytes = s.i64(3), image_bytes = s.i64(4);
  }
  long long code_bytes = 0;
  if (has_table(db, "global_words")) {
    Stmt s(db, "SELECT COALESCE(SUM(LENGTH(words)), 0) FROM global_words");
    if (s.step()) code_bytes = s.i64(0);
  }
  o << "file: " << file.string() << "\n";
  o << "tiles: " << tiles << (meta["complete"] == "1" ? "" : " (unfinished build: run it again to resume)") << "\n";
  o << "features: " << feats << "\n";
  o << "file_bytes: " << std::filesystem::file_size(file) << "\n";
  o << "stored_bytes: keypoints " << kp_bytes << ", descriptors " << desc_bytes << ", images " << image_bytes
    << ", global index words " << code_bytes << "\n";
  if (!meta.count("global_index") && meta["complete"] == "1")
    o << "global_index: none (global search reads every tile's descriptors; add one: skyfix db index "
      << file.string() << ")\n";
  for (const auto& [k, v] : meta)
    if (k != "complete" && k != "tiles") o << k << ": " << v << "\n";
  return o.str();
}

}  // namespace skyfix
