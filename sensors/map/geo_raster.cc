#include "skyfix/sensors/map/geo_raster.h"

#include <gdal_priv.h>
#include <gdalwarper.h>
#include <ogr_spatialref.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <mutex>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"

namespace fs = std::filesystem;

namespace skyfix {

void ensure_gdal_registered() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetConfigOption("GDAL_PAM_ENABLED", "NO");  // no .aux.xml files beside the user's data
  });
}

namespace {
void init_gdal() { ensure_gdal_registered(); }


std::string wkt_of(const OGRSpatialReference& srs) {
  char* w = nullptr;
  srs.exportToWkt(&w);
  std::string s = w ? w : "";
  CPLFree(w);
  return s;
}

}  // namespace

std::string crs_wkt_from_epsg(int epsg) {
  init_gdal();
  OGRSpatialReference srs;
  if (srs.importFromEPSG(epsg) != OGRERR_NONE) throw Error("unknown CRS EPSG:" + std::to_string(epsg));
  return wkt_of(srs);
}

// Coordinate transformations between the raster's CRS and WGS84 lat/lon (traditional GIS
// axis order: x = lon, y = lat), made once per raster.
struct GeoRaster::Transforms {
  OGRSpatialReference crs, wgs84;
  std::unique_ptr<OGRCoordinateTransformation> to_ll, from_ll;
  bool geographic = false, is_wgs84 = false;
  mutable std::mutex mutex;  // OGR transformations are not reentrant: one caller at a time
};

GeoRaster::GeoRaster(cv::Mat image, cv::Mat mask, GeoTransform gt, std::string crs_wkt)
    : image_(std::move(image)), mask_(std::move(mask)), gt_(gt), wkt_(std::move(crs_wkt)) {
  if (mask_.empty()) mask_ = cv::Mat(image_.size(), CV_8U, cv::Scalar(255));
  width_ = image_.cols, height_ = image_.rows;
  if (!wkt_.empty()) tf_ = make_transforms(wkt_);
}

// A raster opened for windows: its file, opened again for each read, so that a map of many
// files holds no file open between reads.
struct GeoRaster::Window {
  std::filesystem::path file;
};

const cv::Mat& GeoRaster::image() const {
  if (window_)
    throw Error("raster '" + window_->file.string() + "' is read by window (GeoRaster::open): use read_window");
  return image_;
}

const cv::Mat& GeoRaster::mask() const {
  if (window_)
    throw Error("raster '" + window_->file.string() + "' is read by window (GeoRaster::open): use read_window");
  return mask_;
}

std::shared_ptr<const GeoRaster::Transforms> GeoRaster::make_transforms(const std::string& wkt) {
  init_gdal();
  auto t = std::make_shared<Transforms>();
  if (t->crs.importFromWkt(wkt.c_str()) != OGRERR_NONE) throw Error("raster has an unreadable CRS");
  t->crs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  t->wgs84.SetWellKnownGeogCS("WGS84");
  t->wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  t->to_ll.reset(OGRCreateCoordinateTransformation(&t->crs, &t->wgs84));
  t->from_ll.reset(OGRCreateCoordinateTransformation(&t->wgs84, &t->crs));
  if (!t->to_ll || !t->from_ll) throw Error("no transformation from the raster's CRS to WGS84");
  t->geographic = t->crs.IsGeographic();
  t->is_wgs84 = t->geographic && t->crs.IsSame(&t->wgs84);
  return t;
}

const GeoRaster::Transforms& GeoRaster::transforms() const {
  if (!tf_) throw Error("raster has no CRS");
  return *tf_;
}

bool GeoRaster::is_geographic() const { return transforms().geographic; }

namespace {
// The dataset with its geotransform, or null with `problem` (what load() refuses).
std::unique_ptr<GDALDataset> open_georeferenced(const fs::path& file, GeoRaster::GeoTransform& gt, std::string& problem) {
  init_gdal();
  std::unique_ptr<GDALDataset> ds(GDALDataset::Open(file.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) {
    const std::string why = CPLGetLastErrorMsg();
    std::error_code ec;
    problem = "cannot open raster '" + file.string() + "': " +
              (!fs::exists(file, ec) ? std::string("no such file")
               : why.empty()          ? std::string("not a raster format GDAL reads")
                                      : why);
  }
  else if (ds->GetGeoTransform(gt.data()) != CE_None)
    problem = "raster '" + file.string() + "' has no georeference (no geotransform); give its corners instead";
  else if (!ds->GetSpatialRef()) problem = "raster '" + file.string() + "' has no CRS";
  else if (ds->GetRasterCount() < 1) problem = "raster '" + file.string() + "' has no bands";
  if (!problem.empty()) ds.reset();
  return ds;
}
}  // namespace

std::string GeoRaster::probe(const fs::path& file) {
  GeoTransform gt;
  std::string problem;
  open_georeferenced(file, gt, problem);
  return problem;
}

namespace {

// The pixels of `r` from a dataset: bands 1-3 as BGR, or band 1 as gray; an alpha band (or
// NoData) gives the mask. What load() reads whole and read_window() a window at a time.
cv::Mat read_bands(GDALDataset& ds, const cv::Rect& r, const fs::path& file, cv::Mat* mask_out) {
  const int bands = ds.GetRasterCount();
  int alpha = 0;
  for (int b = 1; b <= bands; ++b)
    if (ds.GetRasterBand(b)->GetColorInterpretation() == GCI_AlphaBand) alpha = b;
  const int colour = (bands >= 3 && alpha != 1 && alpha != 2 && alpha != 3) ? 3 : 1;
  std::vector<cv::Mat> planes;
  cv::Mat mask(r.height, r.width, CV_8U, cv::Scalar(255));
  for (int b = 1; b <= colour; ++b) {
    GDALRasterBand* band = ds.GetRasterBand(b);
    cv::Mat plane(r.height, r.width, CV_8U);
    if (band->RasterIO(GF_Read, r.x, r.y, r.width, r.height, plane.data, r.width, r.height, GDT_Byte, 0, 0) != CE_None)
      throw Error("cannot read band " + std::to_string(b) + " of '" + file.string() + "'");
    int has_nodata = 0;
    const double nodata = band->GetNoDataValue(&has_nodata);
    if (has_nodata) mask.setTo(0, plane == static_cast<int>(nodata));
    planes.push_back(plane);
  }
  if (alpha) {
    cv::Mat a(r.height, r.width, CV_8U);
    if (ds.GetRasterBand(alpha)->RasterIO(GF_Read, r.x, r.y, r.width, r.height, a.data, r.width, r.height, GDT_Byte, 0,
                                          0) == CE_None)
      mask.setTo(0, a == 0);
  }
  cv::Mat image;
  if (colour == 3) {
    std::swap(planes[0], planes[2]);  // RGB -> BGR
    cv::merge(planes, image);
  } else {
    image = planes[0];
  }
  if (mask_out) *mask_out = mask;
  return image;
}

}  // namespace

GeoRaster GeoRaster::load(const fs::path& file) {
  GeoTransform gt;
  std::string problem;
  std::unique_ptr<GDALDataset> ds = open_georeferenced(file, gt, problem);
  if (!ds) throw Error(problem);
  cv::Mat mask;
  const cv::Mat image = read_bands(*ds, cv::Rect(0, 0, ds->GetRasterXSize(), ds->GetRasterYSize()), file, &mask);
  return GeoRaster(image, mask, gt, wkt_of(*ds->GetSpatialRef()));
}

GeoRaster GeoRaster::open(const fs::path& file) {
  GeoTransform gt;
  std::string problem;
  const std::unique_ptr<GDALDataset> ds = open_georeferenced(file, gt, problem);
  if (!ds) throw Error(problem);
  GeoRaster r({}, {}, gt, wkt_of(*ds->GetSpatialRef()));
  r.width_ = ds->GetRasterXSize();
  r.height_ = ds->GetRasterYSize();
  r.window_ = std::make_shared<const Window>(Window{file});
  return r;
}

cv::Mat GeoRaster::read_window(const cv::Rect& r, cv::Mat* mask) const {
  if ((r & cv::Rect(0, 0, width_, height_)) != r || r.empty())
    throw Error("read_window: " + std::to_string(r.width) + "x" + std::to_string(r.height) + " at " +
                std::to_string(r.x) + "," + std::to_string(r.y) + " is not within the raster's " +
                std::to_string(width_) + "x" + std::to_string(height_));
  if (!window_) {
    if (mask) *mask = mask_(r);
    return image_(r);
  }
  GeoTransform gt;
  std::string problem;
  const std::unique_ptr<GDALDataset> ds = open_georeferenced(window_->file, gt, problem);  // one per read: thread-safe
  if (!ds) throw Error(problem);
  if (ds->GetRasterXSize() != width_ || ds->GetRasterYSize() != height_)
    throw Error("raster '" + window_->file.string() + "' changed size since it was opened");
  return read_bands(*ds, r, window_->file, mask);
}

GeoRaster GeoRaster::from_corners(cv::Mat image, const geo::LatLon& tl, const geo::LatLon& br) {
  if (image.empty()) throw Error("from_corners: empty image");
  const GeoTransform gt{tl.lon_deg, (br.lon_deg - tl.lon_deg) / image.cols, 0,
                        tl.lat_deg, 0, (br.lat_deg - tl.lat_deg) / image.rows};
  return GeoRaster(image, {}, gt, crs_wkt_from_epsg(4326));
}

GeoRaster GeoRaster::load_with_corners_file(const fs::path& metadata_file, const std::string& image_name) {
  std::ifstream in(metadata_file);
  if (!in) throw Error("cannot open '" + metadata_file.string() + "'");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::istringstream ss(line);
    std::string name;
    double a, b, c, d;
    if (!(ss >> name >> a >> b >> c >> d)) continue;  // the header, or a malformed line
    if (name != image_name) continue;
    const fs::path img = metadata_file.parent_path() / name;
    ensure_gdal_registered();  // before imread, which may register GDAL's drivers itself
    cv::Mat m = cv::imread(img.string(), cv::IMREAD_COLOR);
    if (m.empty()) throw Error(metadata_file.string() + ":" + std::to_string(n) + ": cannot read image '" + img.string() + "'");
    return from_corners(m, {a, b}, {c, d});
  }
  throw Error(metadata_file.string() + ": no line for image '" + image_name + "'");
}

Eigen::Vector2d GeoRaster::pixel_to_crs(const Eigen::Vector2d& px) const {
  const double c = px.x() + 0.5, r = px.y() + 0.5;  // pixel centres -> GDAL pixel-corner coordinates
  return {gt_[0] + c * gt_[1] + r * gt_[2], gt_[3] + c * gt_[4] + r * gt_[5]};
}

Eigen::Vector2d GeoRaster::crs_to_pixel(const Eigen::Vector2d& xy) const {
  const double det = gt_[1] * gt_[5] - gt_[2] * gt_[4];
  const double dx = xy.x() - gt_[0], dy = xy.y() - gt_[3];
  const double c = (gt_[5] * dx - gt_[2] * dy) / det;
  const double r = (-gt_[4] * dx + gt_[1] * dy) / det;
  return {c - 0.5, r - 0.5};
}

geo::LatLon GeoRaster::pixel_to_latlon(const Eigen::Vector2d& px) const {
  Eigen::Vector2d xy = pixel_to_crs(px);
  const auto& t = transforms();
  if (!t.is_wgs84) {
    double x = xy.x(), y = xy.y();
    std::lock_guard<std::mutex> lock(t.mutex);
    if (!t.to_ll->Transform(1, &x, &y)) throw Error("cannot transform a raster coordinate to WGS84");
    xy = {x, y};
  }
  return {xy.y(), xy.x()};
}

Eigen::Vector2d GeoRaster::latlon_to_pixel(const geo::LatLon& p) const {
  double x = p.lon_deg, y = p.lat_deg;
  const auto& t = transforms();
  if (!t.is_wgs84) {
    std::lock_guard<std::mutex> lock(t.mutex);
    if (!t.from_ll->Transform(1, &x, &y)) throw Error("cannot transform a WGS84 coordinate to the raster's CRS");
  }
  return crs_to_pixel({x, y});
}

int GeoRaster::utm_zone() const { return geo::utm_zone(pixel_to_latlon({(width() - 1) / 2.0, (height() - 1) / 2.0})); }

geo::UtmCoord GeoRaster::pixel_to_utm(const Eigen::Vector2d& px, int zone) const {
  return geo::to_utm(pixel_to_latlon(px), zone > 0 ? zone : utm_zone());
}

Eigen::Vector2d GeoRaster::utm_to_pixel(const geo::UtmCoord& u) const { return latlon_to_pixel(geo::from_utm(u)); }

double GeoRaster::gsd_m() const {
  const Eigen::Vector2d c((width() - 1) / 2.0, (height() - 1) / 2.0);
  const int zone = utm_zone();
  const auto a = pixel_to_utm(c, zone), bx = pixel_to_utm(c + Eigen::Vector2d(1, 0), zone),
             by = pixel_to_utm(c + Eigen::Vector2d(0, 1), zone);
  return 0.5 * (std::hypot(bx.easting_m - a.easting_m, bx.northing_m - a.northing_m) +
                std::hypot(by.easting_m - a.easting_m, by.northing_m - a.northing_m));
}

GeoRaster GeoRaster::crop(const cv::Rect& r) const {
  const cv::Rect c = r & cv::Rect(0, 0, width(), height());
  GeoTransform g = gt_;
  g[0] = gt_[0] + c.x * gt_[1] + c.y * gt_[2];
  g[3] = gt_[3] + c.x * gt_[4] + c.y * gt_[5];
  GeoRaster out(image()(c).clone(), mask_(c).clone(), g, "");
  out.wkt_ = wkt_;  // same CRS: share the transforms instead of building them again
  out.tf_ = tf_;
  return out;
}

GeoRaster GeoRaster::warp_to_utm(double gsd) const {
  const int zone = utm_zone();
  const bool north = pixel_to_latlon({(width() - 1) / 2.0, (height() - 1) / 2.0}).lat_deg >= 0;
  const double res = gsd > 0 ? gsd : gsd_m();
  // Bounding box of the raster's outline in UTM.
  double emin = 1e300, emax = -1e300, nmin = 1e300, nmax = -1e300;
  for (int i = 0; i <= 20; ++i)
    for (int side = 0; side < 4; ++side) {
      const double f = i / 20.0;
      const Eigen::Vector2d px = side == 0   ? Eigen::Vector2d(-0.5 + f * width(), -0.5)
                                 : side == 1 ? Eigen::Vector2d(-0.5 + f * width(), height() - 0.5)
                                 : side == 2 ? Eigen::Vector2d(-0.5, -0.5 + f * height())
                                             : Eigen::Vector2d(width() - 0.5, -0.5 + f * height());
      const auto u = pixel_to_utm(px, zone);
      emin = std::min(emin, u.easting_m), emax = std::max(emax, u.easting_m);
      nmin = std::min(nmin, u.northing_m), nmax = std::max(nmax, u.northing_m);
    }
  const int w = static_cast<int>(std::ceil((emax - emin) / res)), h = static_cast<int>(std::ceil((nmax - nmin) / res));
  const GeoTransform g{emin, res, 0, nmax, 0, -res};
  GeoRaster out(cv::Mat(), cv::Mat(), g, crs_wkt_from_epsg(geo::utm_epsg(zone, north)));
  // Per-pixel source coordinates: exact, through lat/lon (cheap enough for map-sized rasters).
  cv::Mat mapx(h, w, CV_32F), mapy(h, w, CV_32F);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const Eigen::Vector2d en = out.pixel_to_crs({double(c), double(r)});
      const Eigen::Vector2d src = utm_to_pixel({en.x(), en.y(), zone, north});
      mapx.at<float>(r, c) = static_cast<float>(src.x());
      mapy.at<float>(r, c) = static_cast<float>(src.y());
    }
  cv::remap(image(), out.image_, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::remap(mask_, out.mask_, mapx, mapy, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  out.width_ = out.image_.cols, out.height_ = out.image_.rows;
  return out;
}

void GeoRaster::save_geotiff(const fs::path& file) const {
  init_gdal();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  const bool masked = cv::countNonZero(mask()) != mask_.rows * mask_.cols;
  const int colour = image_.channels() == 3 ? 3 : 1;
  char** opts = nullptr;
  opts = CSLSetNameValue(opts, "COMPRESS", "DEFLATE");
  opts = CSLSetNameValue(opts, "TILED", "YES");
  if (masked) opts = CSLSetNameValue(opts, "ALPHA", "YES");
  if (colour == 3) opts = CSLSetNameValue(opts, "PHOTOMETRIC", "RGB");
  if (file.has_parent_path()) fs::create_directories(file.parent_path());
  std::unique_ptr<GDALDataset> ds(
      drv->Create(file.c_str(), width(), height(), colour + (masked ? 1 : 0), GDT_Byte, opts));
  CSLDestroy(opts);
  if (!ds) throw Error("cannot create GeoTIFF '" + file.string() + "': " + CPLGetLastErrorMsg());
  GeoTransform g = gt_;
  ds->SetGeoTransform(g.data());
  ds->SetProjection(wkt_.c_str());
  std::vector<cv::Mat> planes;
  cv::split(image_, planes);
  if (colour == 3) std::swap(planes[0], planes[2]);  // BGR -> RGB
  for (int b = 0; b < colour; ++b) {
    cv::Mat p = planes[b].isContinuous() ? planes[b] : planes[b].clone();
    if (ds->GetRasterBand(b + 1)->RasterIO(GF_Write, 0, 0, width(), height(), p.data, width(), height(), GDT_Byte, 0, 0) != CE_None)
      throw Error("cannot write '" + file.string() + "'");
  }
  if (masked) {
    cv::Mat m = mask_.isContinuous() ? mask_ : mask_.clone();
    if (ds->GetRasterBand(colour + 1)->RasterIO(GF_Write, 0, 0, width(), height(), m.data, width(), height(), GDT_Byte,
                                                0, 0) != CE_None)
      throw Error("cannot write '" + file.string() + "' (its mask band)");
  }
}

std::vector<Tile> make_tile_grid(int width, int height, int tile_px, double overlap) {
  if (tile_px <= 0) throw Error("tile size must be positive");
  if (!(overlap >= 0 && overlap < 1)) throw Error("tile overlap must be in [0, 1)");
  const int stride = std::max(1, static_cast<int>(std::lround(tile_px * (1 - overlap))));
  auto starts = [&](int size) {
    std::vector<int> s;
    if (size <= tile_px) return std::vector<int>{0};
    for (int x = 0;; x += stride) {
      if (x + tile_px >= size) {
        s.push_back(size - tile_px);
        break;
      }
      s.push_back(x);
    }
    return s;
  };
  std::vector<Tile> tiles;
  for (int y : starts(height))
    for (int x : starts(width)) {
      Tile t;
      t.index = static_cast<int>(tiles.size());
      t.rect = cv::Rect(x, y, std::min(tile_px, width), std::min(tile_px, height));
      tiles.push_back(t);
    }
  return tiles;
}

}  // namespace skyfix
