// Georeferenced rasters: map imagery with exact pixel <-> world transforms.
//
//   GeoRaster map = GeoRaster::load("m_4709963_se_14_1_20180716.tif");   // GeoTIFF, any CRS
//   geo::LatLon p = map.pixel_to_latlon({100, 200});
//   geo::UtmCoord u = map.pixel_to_utm({100, 200});
//   Eigen::Vector2d px = map.utm_to_pixel(u);
//   GeoRaster utm = map.warp_to_utm();   // north-up, metric, in the zone of its centre
//
// Pixel coordinates follow OpenCV (and skyfix's camera models): (0, 0) is the centre of the
// top-left pixel, x right, y down. GDAL's geotransform refers to pixel corners; the
// conversion is done here, once: the top-left corner of the raster is pixel (-0.5, -0.5).
//
// Images are 8-bit: bands 1-3 as RGB (stored BGR, as OpenCV expects), one band as gray.
// Further bands (NAIP's near-infrared) are not loaded. `mask` marks valid pixels (NoData and
// alpha are honoured).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <filesystem>
#include <memory>
#include <string>

#include "skyfix/core/geo/geodesy.h"

namespace skyfix {

// GDAL's drivers, registered once. OpenCV's imread registers them too (its GDAL decoder), and
// two first registrations at once crash inside GDAL: call this before images are decoded on
// several threads (the image sources do, when they are made). Raster loads call it.
void ensure_gdal_registered();

class GeoRaster {
 public:
  // GDAL geotransform: X = g0 + col*g1 + row*g2, Y = g3 + col*g4 + row*g5 (pixel corners).
  using GeoTransform = std::array<double, 6>;

  GeoRaster() = default;
  GeoRaster(cv::Mat image, cv::Mat mask, GeoTransform gt, std::string crs_wkt);

  // Any raster GDAL reads with a georeference. Throws Error naming the file and the problem.
  static GeoRaster load(const std::filesystem::path& file);
  // The same raster opened for windows (read_window): its header now, its pixels a window at a
  // time, so a raster larger than memory (a VRT mosaic, a COG, GeoPackage or MBTiles tiles)
  // can be tiled. image() and mask() of such a raster throw; read_window serves both kinds.
  static GeoRaster open(const std::filesystem::path& file);
  // What load() would refuse in `file`, from its header alone (no pixels read): "" when it opens.
  static std::string probe(const std::filesystem::path& file);
  // A plain image whose corners are given in WGS84, linear in lat/lon between them (the
  // aero-vloc map form): top_left is the outer corner of the top-left pixel.
  static GeoRaster from_corners(cv::Mat image, const geo::LatLon& top_left, const geo::LatLon& bottom_right);
  // Reads aero-vloc's map_metadata.txt ("filename top_left_lat top_left_lon bottom_right_lat
  // bottom_right_lon") and returns the raster of `image_name` beside it.
  static GeoRaster load_with_corners_file(const std::filesystem::path& metadata_file, const std::string& image_name);

  const cv::Mat& image() const;  // throws for a raster opened for windows (open)
  const cv::Mat& mask() const;   // CV_8U, 255 = valid; throws as image() does
  int width() const { return width_; }
  int height() const { return height_; }
  // Whether the pixels are in memory (load, or made from an image), or read by window (open).
  bool in_memory() const { return !window_; }
  // The pixels of `r` (within the raster) and, when `mask` is given, their validity: from
  // memory, or read now. Thread-safe.
  cv::Mat read_window(const cv::Rect& r, cv::Mat* mask = nullptr) const;
  const GeoTransform& geotransform() const { return gt_; }
  const std::string& crs_wkt() const { return wkt_; }
  bool is_geographic() const;

  Eigen::Vector2d pixel_to_crs(const Eigen::Vector2d& px) const;
  Eigen::Vector2d crs_to_pixel(const Eigen::Vector2d& xy) const;
  geo::LatLon pixel_to_latlon(const Eigen::Vector2d& px) const;
  Eigen::Vector2d latlon_to_pixel(const geo::LatLon& p) const;
  // UTM in `zone` (default: the zone of the raster's centre).
  geo::UtmCoord pixel_to_utm(const Eigen::Vector2d& px, int zone = -1) const;
  Eigen::Vector2d utm_to_pixel(const geo::UtmCoord& u) const;
  int utm_zone() const;
  // Ground size of one pixel, metres (mean of the two axes, at the centre).
  double gsd_m() const;

  // Resampled (bilinear) to a north-up grid in the UTM zone of its centre, at `gsd_m` metres
  // per pixel (0: keep the native resolution).
  GeoRaster warp_to_utm(double gsd_m = 0) const;
  // Writes a GeoTIFF (DEFLATE); the mask becomes an alpha band when any pixel is invalid.
  void save_geotiff(const std::filesystem::path& file) const;
  // A window of the raster (clipped to it), with its own exact geotransform.
  GeoRaster crop(const cv::Rect& r) const;

 private:
  struct Transforms;
  const Transforms& transforms() const;
  static std::shared_ptr<const Transforms> make_transforms(const std::string& wkt);

  struct Window;  // the dataset of a raster opened for windows
  cv::Mat image_, mask_;
  int width_ = 0, height_ = 0;
  std::shared_ptr<const Window> window_;
  GeoTransform gt_{0, 1, 0, 0, 0, -1};
  std::string wkt_;
  std::shared_ptr<const Transforms> tf_;  // made once, at construction; shared by crops; calls serialised
};

// "EPSG:32614" -> WKT; throws Error on an unknown code.
std::string crs_wkt_from_epsg(int epsg);

// A grid of overlapping square tiles over a raster, for map databases and global search.
struct Tile {
  int index = 0;
  cv::Rect rect;  // in raster pixels (clipped at the raster's edges)
  // Raster pixel of a tile pixel: tile (0, 0) is raster (rect.x, rect.y).
  Eigen::Vector2d to_raster(const Eigen::Vector2d& tile_px) const { return tile_px + Eigen::Vector2d(rect.x, rect.y); }
  Eigen::Vector2d to_tile(const Eigen::Vector2d& raster_px) const { return raster_px - Eigen::Vector2d(rect.x, rect.y); }
};

// Tiles of `tile_px` pixels with fractional `overlap` in [0, 1): stride = tile_px * (1 - overlap).
// The last row and column are shifted inwards so the whole raster is covered without tiles
// hanging over its edge (rasters smaller than a tile give one tile of the raster's size).
std::vector<Tile> make_tile_grid(int width, int height, int tile_px, double overlap);

}  // namespace skyfix
