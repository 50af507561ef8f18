#include "skyfix/sensors/map/dem.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

constexpr const char* kDatumItem = "SKYFIX_VERTICAL_DATUM";
constexpr float kNoData = -9999.f;

struct Loaded {
  cv::Mat heights;
  GeoRaster::GeoTransform gt;
  std::string crs;
  std::string stated;  // "ellipsoidal", "orthometric" or "" (the file says nothing)
  std::string stated_by;
};

// The vertical datum the file states: a 3D geographic CRS (ellipsoidal heights), a compound
// CRS's vertical part (orthometric: a geoid-based height), or our metadata item.
void read_datum(GDALDataset& ds, const OGRSpatialReference& srs, Loaded& l) {
  if (const char* item = ds.GetMetadataItem(kDatumItem)) {
    l.stated = item;
    l.stated_by = std::string("its ") + kDatumItem + " metadata";
    return;
  }
  if (srs.IsCompound()) {
    const char* vert = srs.GetAttrValue("VERT_DATUM");
    const std::string name = vert ? vert : "";
    std::string lower = name;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    l.stated = lower.find("ellips") != std::string::npos ? "ellipsoidal" : "orthometric";
    l.stated_by = "its compound CRS (vertical datum '" + name + "')";
    return;
  }
  if (srs.IsGeographic() && srs.GetAxesCount() == 3) {
    l.stated = "ellipsoidal";
    l.stated_by = "its 3D geographic CRS";
  }
}

Loaded read_file(const std::filesystem::path& file) {
  ensure_gdal_registered();
  std::unique_ptr<GDALDataset> ds(GDALDataset::Open(file.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) throw Error("cannot open DEM '" + file.string() + "': " + CPLGetLastErrorMsg());
  if (ds->GetRasterCount() < 1) throw Error("DEM '" + file.string() + "' has no band");
  Loaded l;
  if (ds->GetGeoTransform(l.gt.data()) != CE_None || !ds->GetSpatialRef())
    throw Error("DEM '" + file.string() + "' has no georeference (a geotransform and a CRS)");
  char* wkt = nullptr;
  ds->GetSpatialRef()->exportToWkt(&wkt);
  l.crs = wkt ? wkt : "";
  CPLFree(wkt);
  read_datum(*ds, *ds->GetSpatialRef(), l);
  GDALRasterBand* band = ds->GetRasterBand(1);
  l.heights.create(ds->GetRasterYSize(), ds->GetRasterXSize(), CV_64F);
  if (band->RasterIO(GF_Read, 0, 0, l.heights.cols, l.heights.rows, l.heights.data, l.heights.cols, l.heights.rows,
                     GDT_Float64, 0, 0) != CE_None)
    throw Error("cannot read DEM '" + file.string() + "': " + CPLGetLastErrorMsg());
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  if (has_nodata)
    for (int y = 0; y < l.heights.rows; ++y)
      for (double* p = l.heights.ptr<double>(y); p < l.heights.ptr<double>(y) + l.heights.cols; ++p)
        if (*p == nodata) *p = NAN;
  return l;
}

GeoRaster height_raster(const cv::Mat& h, const GeoRaster::GeoTransform& gt, const std::string& crs) {
  cv::Mat mask(h.size(), CV_8U);
  for (int y = 0; y < h.rows; ++y)
    for (int x = 0; x < h.cols; ++x) mask.at<uchar>(y, x) = std::isfinite(h.at<double>(y, x)) ? 255 : 0;
  return GeoRaster(h, mask, gt, crs);
}

}  // namespace

Dem::Dem(GeoRaster heights, double offset_m, double sigma_m, std::string note)
    : r_(std::move(heights)), offset_(offset_m), sigma_(sigma_m), note_(std::move(note)) {
  min_ = INFINITY, max_ = -INFINITY;
  const cv::Mat& h = r_.image();
  for (int y = 0; y < h.rows; ++y)
    for (int x = 0; x < h.cols; ++x)
      if (const double v = h.at<double>(y, x); std::isfinite(v)) min_ = std::min(min_, v), max_ = std::max(max_, v);
  if (!(min_ <= max_)) throw Error("the DEM has no valid height (every post is NoData)");
  min_ += offset_, max_ += offset_;
}

Dem::Dem(const cv::Mat& heights, const GeoRaster::GeoTransform& gt, const std::string& crs_wkt, double sigma_m)
    : Dem(height_raster(heights, gt, crs_wkt), 0, sigma_m, "ellipsoidal (given)") {}

Dem Dem::load(const DemSpec& s) {
  Loaded l = read_file(s.path);
  const std::string f = "DEM '" + s.path.string() + "'";
  std::string datum = s.datum, note;
  if (datum == "auto") {
    if (l.stated.empty())
      throw Error(f + " does not state its vertical datum: set dem_datum = \"ellipsoidal\" (WGS84 heights, e.g. an "
                  "ODM DSM from GNSS-tagged photos) or dem_datum = \"orthometric\" with dem_geoid_height_m = N (mean "
                  "sea level heights: SRTM, Copernicus DEM; N is the geoid's height above the ellipsoid there)");
    datum = l.stated;
    note = datum + " (stated by " + l.stated_by + ")";
  } else {
    note = datum + " (as configured" + (l.stated.empty() ? "" : "; the file states " + l.stated) + ")";
  }
  double offset = 0;
  if (datum == "orthometric") {
    if (!std::isfinite(s.geoid_height_m))
      throw Error(f + " holds orthometric (mean sea level) heights: set dem_geoid_height_m = N, the geoid's height "
                  "above the WGS84 ellipsoid over the area (GeographicLib's GeoidEval gives it), so its heights "
                  "become ellipsoidal");
    offset = s.geoid_height_m;
    note += ", + N = " + std::to_string(s.geoid_height_m) + " m";
  } else if (datum != "ellipsoidal") {
    throw Error(f + ": unknown dem_datum '" + datum + "' (auto, ellipsoidal or orthometric)");
  }
  return Dem(height_raster(l.heights, l.gt, l.crs), offset, s.sigma_m, note);
}

std::optional<double> Dem::height_crs(const Eigen::Vector2d& xy) const { return height_px(r_.crs_to_pixel(xy)); }

std::optional<double> Dem::height_px(const Eigen::Vector2d& px) const {
  const int x0 = static_cast<int>(std::floor(px.x())), y0 = static_cast<int>(std::floor(px.y()));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= r_.width() || y0 + 1 >= r_.height()) return std::nullopt;
  const cv::Mat& h = r_.image();
  const double* r0 = h.ptr<double>(y0) + x0;
  const double* r1 = h.ptr<double>(y0 + 1) + x0;
  const double fx = px.x() - x0, fy = px.y() - y0;
  const double v = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  if (!std::isfinite(v)) return std::nullopt;  // a NoData post among the four
  return v + offset_;
}

std::optional<double> Dem::height(const geo::LatLon& p) const { return height_px(r_.latlon_to_pixel(p)); }

std::optional<Eigen::Vector3d> intersect_ground(const std::function<std::optional<double>(const Eigen::Vector2d&)>& height,
                                                const Eigen::Vector3d& o, const Eigen::Vector3d& d, double lo, double hi,
                                                double step) {
  if (!(d.z() < 0)) return std::nullopt;  // at or above the horizon
  // March from where the ray enters the slab of the ground's heights to where it leaves it,
  // then refine the crossing by the secant rule (near linear within a step).
  const double s0 = std::max(0.0, (o.z() - hi) / -d.z()), s1 = (o.z() - lo) / -d.z();
  if (s1 < s0) return std::nullopt;  // starts below the lowest ground
  const double horizontal = d.head<2>().norm();
  const double ds = horizontal > 0 ? std::max(step / horizontal, (s1 - s0) / 4096) : (s1 - s0);
  auto f = [&](double s, double& out) {
    const auto h = height((o + s * d).head<2>());
    if (!h) return false;
    out = o.z() + s * d.z() - *h;
    return true;
  };
  double a = s0, fa;
  if (!f(a, fa)) return std::nullopt;
  if (fa <= 0) return o + a * d;
  for (double b = std::min(s1, s0 + ds);; b = std::min(s1, b + ds)) {
    double fb;
    if (!f(b, fb)) return std::nullopt;
    if (fb <= 0) {
      for (int i = 0; i < 6 && fa - fb > 1e-9; ++i) {
        const double c = b - fb * (b - a) / (fb - fa);
        double fc;
        if (!f(c, fc)) break;
        if (std::abs(fc) < 1e-4) return o + c * d;
        if (fc > 0) a = c, fa = fc;
        else b = c, fb = fc;
      }
      return o + (b - fb * (b - a) / (fb - fa)) * d;
    }
    if (b >= s1) return std::nullopt;
    a = b, fa = fb;
  }
}

std::optional<Eigen::Vector3d> Dem::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
  const double post = std::max(1e-6, std::min(std::abs(r_.geotransform()[1]), std::abs(r_.geotransform()[5])));
  return intersect_ground([this](const Eigen::Vector2d& xy) { return height_crs(xy); }, o, d, min_, max_, post);
}

double Dem::coverage(const geo::LatLon& sw, const geo::LatLon& ne, int n) const {
  int in = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double fi = n > 1 ? double(i) / (n - 1) : 0.5, fj = n > 1 ? double(j) / (n - 1) : 0.5;
      in += height({sw.lat_deg + fi * (ne.lat_deg - sw.lat_deg), sw.lon_deg + fj * (ne.lon_deg - sw.lon_deg)}) ? 1 : 0;
    }
  return double(in) / (n * n);
}

void Dem::save(const std::filesystem::path& file) const {
  ensure_gdal_registered();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  char** opts = CSLSetNameValue(nullptr, "COMPRESS", "DEFLATE");
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::unique_ptr<GDALDataset> ds(drv->Create(file.c_str(), r_.width(), r_.height(), 1, GDT_Float32, opts));
  CSLDestroy(opts);
  if (!ds) throw Error("cannot create DEM '" + file.string() + "': " + CPLGetLastErrorMsg());
  GeoRaster::GeoTransform g = r_.geotransform();
  ds->SetGeoTransform(g.data());
  ds->SetProjection(r_.crs_wkt().c_str());
  ds->SetMetadataItem(kDatumItem, "ellipsoidal");
  cv::Mat f(r_.image().size(), CV_32F);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const double v = r_.image().at<double>(y, x);
      f.at<float>(y, x) = std::isfinite(v) ? static_cast<float>(v + offset_) : kNoData;
    }
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(kNoData);
  band->SetUnitType("m");
  if (band->RasterIO(GF_Write, 0, 0, f.cols, f.rows, f.data, f.cols, f.rows, GDT_Float32, 0, 0) != CE_None)
    throw Error("cannot write DEM '" + file.string() + "'");
}

}  // namespace skyfix
