#include "skyfix/estimators/localization/map_store.h"

#include <thread>
#include <opencv2/imgcodecs.hpp>
#include <sqlite3.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <type_traits>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

constexpr int kFormat = 1;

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
      " keypoints BLOB, desc_type INTEGER, desc_cols INTEGER, descriptors BLOB, image BLOB, data_cells BLOB);"
      "CREATE VIRTUAL TABLE IF NOT EXISTS tile_rtree USING rtree(id, min_e, max_e, min_n, max_n);"
      "CREATE TABLE IF NOT EXISTS views(id INTEGER PRIMARY KEY, name TEXT NOT NULL, lat_deg REAL, lon_deg REAL,"
      " alt_m REAL, heading_deg REAL, height_m REAL, gsd_m REAL, georeference TEXT);");
}

void write_tile(Db& db, const MapTile& t, bool with_image, const ReferenceView* view) {
  std::vector<unsigned char> kp(t.features.keypoints.size() * 28);
  for (std::size_t i = 0; i < t.features.keypoints.size(); ++i) {
    const auto& k = t.features.keypoints[i];
    const float f[5] = {k.pt.x, k.pt.y, k.size, k.angle, k.response};
    const std::int32_t n[2] = {k.octave, k.class_id};
    std::memcpy(&kp[i * 28], f, 20);
    std::memcpy(&kp[i * 28 + 20], n, 8);
  }
  const cv::Mat d = t.features.descriptors.isContinuous() ? t.features.descriptors : t.features.descriptors.clone();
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
           " desc_type, desc_cols, descriptors, image, data_cells) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    s.bind(1, (long long)t.id).bind(2, (long long)t.source).bind(3, (long long)t.rect.x).bind(4, (long long)t.rect.y);
    s.bind(5, (long long)t.rect.width).bind(6, (long long)t.rect.height).bind_blob(7, aff, n_aff * sizeof(double));
    s.bind(8, t.gsd_m).bind(9, t.features.extractor).bind(10, (long long)t.features.keypoints.size());
    s.bind_blob(11, kp.data(), kp.size()).bind(12, (long long)d.type()).bind(13, (long long)d.cols);
    s.bind_blob(14, d.data, d.total() * d.elemSize()).bind_blob(15, jpg.data(), jpg.size());
    s.bind_blob(16, cells.data(), cells.size());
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

}  // namespace

MapStoreBuildReport build_map_store(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o,
                                    const std::filesystem::path& out, bool force,
                                    const std::function<void(int, int)>& progress) {
  if (rasters.empty()) throw Error("db build: no rasters");
  return write_map_store(raster_build_plan(rasters, o), o, out, force, progress);
}

MapStoreBuildReport write_map_store(const MapBuildPlan& plan, const MapBuildOptions& o, const std::filesystem::path& out,
                                    bool force, const std::function<void(int, int)>& progress) {
  std::map<std::string, std::string> want = plan.settings;
  want["kind"] = plan.kind;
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
  if (!has_column(db, "tiles", "data_cells")) db.exec("ALTER TABLE tiles ADD COLUMN data_cells BLOB");  // resumed older build

  db.exec("BEGIN");
  for (const auto& [k, v] : want) put_meta(db, k, v);
  put_meta(db, "format", std::to_string(kFormat));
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
  rep.tiles = plan.tiles;
  std::vector<int> todo;
  for (int i = 0; i < rep.tiles; ++i)
    if (present.count(i)) ++rep.reused;
    else todo.push_back(i);
  int done = rep.reused;
  if (progress) progress(done, rep.tiles);
  double worst = 0;
  {
    Stmt s(db, "SELECT value FROM meta WHERE key = 'max_affine_error_m'");
    if (s.step()) worst = std::stod(s.text(0));
  }
  // Batches of tiles extracted in parallel, each tile then committed on its own.
  const int threads = o.threads > 0 ? o.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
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
      ++done;
      if (progress) progress(done, rep.tiles);
    }
    put_meta(db, "max_affine_error_m", std::to_string(worst));
  }
  {
    Stmt s(db, "SELECT COALESCE(SUM(n_features), 0) FROM tiles");
    if (s.step()) rep.features = static_cast<std::size_t>(s.i64(0));
  }
  put_meta(db, "tiles", std::to_string(rep.tiles));
  if (std::isfinite(o.map_sigma_m)) put_meta(db, "map_sigma_m", fmt::format("{}", o.map_sigma_m));
  put_meta(db, "complete", "1");
  db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  return rep;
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
      (std::is_integral_v<T> && (x != std::floor(x) || std::abs(x) > 2e9)))
    throw Error(file.string() + ": corrupt tile database: meta '" + key + "' is '" + v + "', not a number");
  return static_cast<T>(x);
}

MapDatabase load_map_store(const std::filesystem::path& file, bool with_images) {
  if (!std::filesystem::exists(file)) throw Error(file.string() + ": no such tile database");
  if (!is_map_database(file)) throw Error(file.string() + ": not a tile database (not an SQLite file)");
  Db db(file, SQLITE_OPEN_READONLY);
  if (!has_table(db, "meta") || !has_table(db, "tiles"))
    throw Error(file.string() + ": an SQLite file, but not a skyfix tile database (no meta/tiles tables)");
  auto meta = read_meta(db);
  if (meta["format"].empty() || meta_number<int>(file, meta, "format") > kFormat)
    throw Error(file.string() + ": tile database format " + meta["format"] + " is newer than this skyfix reads (" +
                std::to_string(kFormat) + ")");
  MapDatabase m;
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
  m.build.keep_images = meta["keep_images"] == "1" && with_images;
  m.max_affine_error_m = meta.count("max_affine_error_m") ? meta_number<double>(file, meta, "max_affine_error_m") : 0;
  m.map_sigma_m = meta.count("map_sigma_m") ? meta_number<double>(file, meta, "map_sigma_m") : NAN;
  m.kind = meta.count("kind") ? meta["kind"] : "raster";
  if (m.kind == "views" && has_table(db, "views")) {
    Stmt v(db, "SELECT name, lat_deg, lon_deg, alt_m, heading_deg, height_m, gsd_m, georeference FROM views ORDER BY id");
    while (v.step())
      m.views.push_back({v.text(0), v.f64(1), v.f64(2), v.f64(3), v.f64(4), v.f64(5), v.f64(6), v.text(7)});
  }
  {
    Stmt s(db, "SELECT id, name, width, height FROM sources ORDER BY id");
    while (s.step()) m.sources.push_back({s.text(1), static_cast<int>(s.i64(2)), static_cast<int>(s.i64(3))});
  }
  Stmt s(db, std::string("SELECT id, source, x, y, w, h, affine, gsd_m, extractor, keypoints, desc_type, desc_cols, "
                         "descriptors, ") +
                 (with_images ? "image" : "NULL") + (has_column(db, "tiles", "data_cells") ? ", data_cells" : ", NULL") +
                 " FROM tiles ORDER BY id");
  while (s.step()) {
    MapTile t;
    t.id = static_cast<int>(s.i64(0));
    t.source = static_cast<int>(s.i64(1));
    t.rect = cv::Rect(int(s.i64(2)), int(s.i64(3)), int(s.i64(4)), int(s.i64(5)));
    auto [ap, an] = s.blob(6);
    if (an != 6 * sizeof(double) && an != 9 * sizeof(double))
      throw Error(file.string() + ": tile " + std::to_string(t.id) + " has a bad affine");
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
    t.features.extractor = s.text(8);
    auto [kp, kn] = s.blob(9);
    t.features.keypoints.resize(kn / 28);
    for (std::size_t i = 0; i < kn / 28; ++i) {
      float f[5];
      std::int32_t n[2];
      std::memcpy(f, kp + i * 28, 20);
      std::memcpy(n, kp + i * 28 + 20, 8);
      t.features.keypoints[i] = cv::KeyPoint(f[0], f[1], f[2], f[3], f[4], n[0], n[1]);
    }
    const std::int64_t type = s.i64(10), cols = s.i64(11);
    auto [dp, dn] = s.blob(12);
    const int rows = static_cast<int>(t.features.keypoints.size());
    const std::string tile = file.string() + ": tile " + std::to_string(t.id);
    if (kn % 28 != 0) throw Error(tile + " has a keypoint blob of " + std::to_string(kn) + " bytes (not 28 per point)");
    if (t.rect.width <= 0 || t.rect.height <= 0) throw Error(tile + " has an empty extent");
    if (rows > 0 && ((type != CV_32F && type != CV_8U) || cols < 1 || cols > 4096))
      throw Error(tile + " has descriptors of an unknown form (type " + std::to_string(type) + ", " +
                  std::to_string(cols) + " columns)");
    if (rows > 0) {
      cv::Mat d(rows, static_cast<int>(cols), static_cast<int>(type));
      if (d.total() * d.elemSize() != dn)
        throw Error(file.string() + ": tile " + std::to_string(t.id) + " has descriptors of the wrong size");
      std::memcpy(d.data, dp, dn);
      t.features.descriptors = d;
    }
    t.features.image_size = t.rect.size();
    if (with_images) t.image = decode_blob(s.blob(13), cv::IMREAD_UNCHANGED, tile + " has an image that does not decode");
    t.data_cells = decode_blob(s.blob(14), cv::IMREAD_GRAYSCALE, tile + " has data cells that do not decode");
    m.tiles.push_back(std::move(t));
  }
  const int expected = meta.count("tiles") ? meta_number<int>(file, meta, "tiles") : -1;
  if (meta["complete"] != "1")
    throw Error(file.string() + ": unfinished build (" + std::to_string(m.tiles.size()) +
                " tiles so far); run the same `skyfix db build` (or `db prepare`) command again to resume it");
  if (expected >= 0 && expected != static_cast<int>(m.tiles.size()))
    throw Error(file.string() + ": holds " + std::to_string(m.tiles.size()) + " tiles, its header says " +
                std::to_string(expected));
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
  long long tiles = 0, feats = 0;
  {
    Stmt s(db, "SELECT COUNT(*), COALESCE(SUM(n_features), 0) FROM tiles");
    if (s.step()) tiles = s.i64(0), feats = s.i64(1);
  }
  o << "file: " << file.string() << "\n";
  o << "tiles: " << tiles << (meta["complete"] == "1" ? "" : " (unfinished build: run it again to resume)") << "\n";
  o << "features: " << feats << "\n";
  for (const auto& [k, v] : meta)
    if (k != "complete" && k != "tiles") o << k << ": " << v << "\n";
  return o.str();
}

}  // namespace skyfix
