#include "skyfix/sensors/map/dem.h"

#include <gdal_priv.h>

#include <cmath>
#include <memory>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

Dem Dem::load(const std::filesystem::path& file, double offset_m) {
  ensure_gdal_registered();
  std::unique_ptr<GDALDataset> ds(GDALDataset::Open(file.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) throw Error("cannot open DEM '" + file.string() + "': " + CPLGetLastErrorMsg());
  if (ds->GetRasterCount() < 1) throw Error("DEM '" + file.string() + "' has no band");
  GeoRaster::GeoTransform gt;
  if (ds->GetGeoTransform(gt.data()) != CE_None || !ds->GetSpatialRef())
    throw Error("DEM '" + file.string() + "' has no georeference (a geotransform and a CRS)");
  char* wkt = nullptr;
  ds->GetSpatialRef()->exportToWkt(&wkt);
  const std::string crs = wkt ? wkt : "";
  CPLFree(wkt);
  GDALRasterBand* band = ds->GetRasterBand(1);
  cv::Mat h(ds->GetRasterYSize(), ds->GetRasterXSize(), CV_64F);
  if (band->RasterIO(GF_Read, 0, 0, h.cols, h.rows, h.data, h.cols, h.rows, GDT_Float64, 0, 0) != CE_None)
    throw Error("cannot read DEM '" + file.string() + "': " + CPLGetLastErrorMsg());
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  cv::Mat mask(h.size(), CV_8U, cv::Scalar(255));
  for (int y = 0; y < h.rows; ++y)
    for (int x = 0; x < h.cols; ++x) {
      const double v = h.at<double>(y, x);
      if (!std::isfinite(v) || (has_nodata && v == nodata)) mask.at<uchar>(y, x) = 0;
    }
  return Dem(GeoRaster(h, mask, gt, crs), offset_m);
}

std::optional<double> Dem::height(const geo::LatLon& p) const {
  const Eigen::Vector2d px = r_.latlon_to_pixel(p);
  const int x0 = static_cast<int>(std::floor(px.x())), y0 = static_cast<int>(std::floor(px.y()));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= r_.width() || y0 + 1 >= r_.height()) return std::nullopt;
  const cv::Mat& m = r_.mask();
  if (!m.at<uchar>(y0, x0) || !m.at<uchar>(y0, x0 + 1) || !m.at<uchar>(y0 + 1, x0) || !m.at<uchar>(y0 + 1, x0 + 1))
    return std::nullopt;
  const double fx = px.x() - x0, fy = px.y() - y0;
  const cv::Mat& h = r_.image();
  const double top = (1 - fx) * h.at<double>(y0, x0) + fx * h.at<double>(y0, x0 + 1);
  const double bottom = (1 - fx) * h.at<double>(y0 + 1, x0) + fx * h.at<double>(y0 + 1, x0 + 1);
  return (1 - fy) * top + fy * bottom + offset_;
}

}  // namespace skyfix
