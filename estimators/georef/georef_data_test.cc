// Direct georeferencing on the shared real photo sets: the blur metric on real images, the
// seneca camera clock, the brighton-beach products (geo.txt, footprints, geotags,
// orthophotos), Helmert against ODM's camera centres, and bad input.
#include <gtest/gtest.h>

#include <gdal_priv.h>
#include <ogrsf_frmts.h>
#include <exiv2/exiv2.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "skyfix/core/base/strings.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/georef/blur.h"
#include "skyfix/estimators/georef/crete_reference_test.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/estimators/georef/helmert.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/io/photo_metadata.h"
#include "skyfix/sensors/io/point_files.h"
#include "skyfix/sensors/map/geo_raster.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

const fs::path kConfigs = fs::path(SKYFIX_SOURCE_DIR) / "configs";

GeorefOptions load(const fs::path& config, const std::vector<std::string>& sets) {
  Diagnostics d;
  GeorefOptions o = load_georef(config, sets, d);
  EXPECT_FALSE(d.has_errors()) << d.str();
  return o;
}

TEST(GeorefData, BlurEqualsThePapersStepsOnRealPhotos) {
  SKYFIX_REQUIRE_DATA(seneca, "seneca");
  SKYFIX_REQUIRE_DATA(brighton, "brighton-beach");
  int n = 0;
  for (const fs::path& dir : {seneca / "images", brighton / "images"}) {
    const auto files = list_images(dir, {".jpg"});
    for (std::size_t i = 0; i < files.size(); i += 6) {
      cv::Mat gray;
      cv::cvtColor(cv::imread(files[i].string()), gray, cv::COLOR_BGR2GRAY);
      const BlurScore s = crete_blur_score(cv::imread(files[i].string()));
      const BlurScore r = testing::crete_blur_reference(gray);
      EXPECT_NEAR(s.blur, r.blur, 1e-9) << files[i];
      EXPECT_NEAR(s.vertical, r.vertical, 1e-9) << files[i];
      EXPECT_NEAR(s.horizontal, r.horizontal, 1e-9) << files[i];
      ++n;
    }
  }
  EXPECT_GE(n, 10);
}

// How much blur 0.35 is on the shipped photos: Gaussian blur of sigma px added to a few frames
// (printed: docs/georef.md's table). Up to 1.5 px every frame's score rises with the blur.
TEST(GeorefData, BlurAddedToRealPhotosRaisesTheirScore) {
  SKYFIX_REQUIRE_DATA(seneca, "seneca");
  SKYFIX_REQUIRE_DATA(brighton, "brighton-beach");
  const std::vector<double> sigmas = {0, 0.5, 1, 1.5, 2, 3};
  for (const fs::path& f : {seneca / "images" / "IMG_0458.jpg", seneca / "images" / "IMG_0470.jpg",
                            seneca / "images" / "IMG_0482.jpg", brighton / "images" / "DJI_0020.JPG"}) {
    const cv::Mat img = cv::imread(f.string());
    std::printf("%s", f.filename().c_str());
    double last = -1;
    for (const double s : sigmas) {
      cv::Mat b = img;
      if (s > 0) cv::GaussianBlur(img, b, {0, 0}, s);
      const double v = crete_blur(b);
      std::printf("  sigma %.1f: %.3f", s, v);
      if (s <= 1.5) {
        EXPECT_GT(v, last) << f << " sigma " << s;
      }
      last = v;
    }
    std::printf("\n");
  }
}

TEST(GeorefData, SenecaCameraClockOffsetIsRecoveredWithinOneSecond) {
  SKYFIX_REQUIRE_DATA(seneca, "seneca");
  TempDir out("georef_seneca");
  GeorefOptions o =
      load(kConfigs / "data" / "seneca-georef.toml",
           {"photos.path=" + (seneca / "images").string(), "track.path=" + (seneca / "exif_xmp.csv").string(),
            "output.path=" + out.path().string(), "output.ortho=false", "output.geotag=false"});
  const GeorefSummary s = run_georef(o);
  ASSERT_TRUE(s.clock_estimated);
  // 4 h 0 min 34 s: the camera ran on local time (EDT) and 34 s slow (data set README).
  EXPECT_NEAR(s.clock_offset_s, 4 * 3600 + 34, 1.0);
  EXPECT_EQ(s.photos, 60);
  EXPECT_EQ(s.positioned, 60);
  // The 0.35 threshold drops none of seneca: its blurriest frame scores below 0.3.
  double worst = 0;
  for (const auto& r : s.results) worst = std::max(worst, r.blur);
  EXPECT_LT(worst, 0.35);
  EXPECT_GT(worst, 0.2);
}

// Per the OpenDroneMap documentation (docs/geo.rst): the first line is the projection (a PROJ
// string, an EPSG code or "WGS84 UTM <zone>[N|S]"); then one line per image:
// image_name geo_x geo_y [geo_z] [yaw pitch roll] [horz_accuracy vert_accuracy] [extras...],
// separated by spaces; EPSG:4326 has x = longitude, y = latitude.
void expect_odm_geo_txt(const fs::path& file, const fs::path& images, std::size_t rows) {
  std::ifstream in(file);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "EPSG:4326");
  std::size_t n = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<std::string> f;
    for (std::string w; ss >> w;) f.push_back(w);
    ASSERT_TRUE(f.size() == 4 || f.size() == 7 || f.size() == 9) << line;
    EXPECT_TRUE(fs::exists(images / f[0])) << f[0];
    const double lon = std::stod(f[1]), lat = std::stod(f[2]);
    EXPECT_GE(lon, -180);
    EXPECT_LE(lon, 180);
    EXPECT_GE(lat, -90);
    EXPECT_LE(lat, 90);
    for (std::size_t k = 3; k < f.size(); ++k) EXPECT_NO_THROW(std::stod(f[k])) << line;
    ++n;
  }
  EXPECT_EQ(n, rows);
}

TEST(GeorefData, BrightonBeachProductsFollowTheirFormats) {
  SKYFIX_REQUIRE_DATA(brighton, "brighton-beach");
  TempDir out("georef_brighton");
  const std::string original = testing::read_file(brighton / "images" / "DJI_0020.JPG");
  GeorefOptions o = load(kConfigs / "data" / "brighton-beach-georef.toml",
                         {"photos.path=" + (brighton / "images").string(), "output.path=" + out.path().string()});
  const GeorefSummary s = run_georef(o);
  EXPECT_EQ(s.kept, 18);
  EXPECT_EQ(s.orthos, 18);
  EXPECT_EQ(s.geotagged, 18);
  // The XMP states the south-west line (DJI_0024-0029) at yaw -132 degrees, but its images face
  // north-east like the others: the yaw check corrects exactly those six by about 180 degrees,
  // and every photo's image-top heading then agrees with ODM's bundle adjustment.
  std::map<std::string, double> odm_heading;
  {
    ensure_gdal_registered();
    std::unique_ptr<GDALDataset> shots(
        GDALDataset::Open((brighton / "odm_testerarm" / "shots.geojson").c_str(), GDAL_OF_VECTOR));
    ASSERT_NE(shots, nullptr);
    for (auto& f : *shots->GetLayer(0)) {
      int n = 0;
      const double* r = f->GetFieldAsDoubleList("rotation", &n);
      ASSERT_EQ(n, 3);
      const Eigen::Vector3d v(r[0], r[1], r[2]);
      const Eigen::Matrix3d world_to_camera = Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
      const Eigen::Vector3d top = -(world_to_camera.transpose() * Eigen::Vector3d::UnitY());  // image up, in ENU
      odm_heading[f->GetFieldAsString("filename")] = std::atan2(top.x(), top.y()) * 180 / M_PI;
    }
  }
  for (const auto& r : s.results) {
    const int n = std::stoi(r.name.substr(4, 4));
    const bool sw_line = n >= 24 && n <= 29;
    EXPECT_EQ(r.notes.find("yaw corrected by") == 0, sw_line) << r.name << ": " << r.notes;
    EXPECT_NEAR(std::fabs(r.yaw_check_deg), sw_line ? 180 : 0, 6) << r.name;
    ASSERT_TRUE(odm_heading.count(r.name));
    const double d = std::remainder(r.yaw_deg - odm_heading[r.name], 360.0);
    EXPECT_LT(std::fabs(d), 6) << r.name << ": ours " << r.yaw_deg << ", ODM " << odm_heading[r.name];
  }
  expect_odm_geo_txt(out / "geo.txt", brighton / "images", 18);
  // The originals are never written.
  EXPECT_EQ(testing::read_file(brighton / "images" / "DJI_0020.JPG"), original);

  // Geotags in the copies read back as the computed positions.
  const CsvTable cams = CsvTable::read(out / "cameras.csv");
  for (std::size_t r = 0; r < cams.rows(); ++r) {
    const PhotoMetadata m = read_photo_metadata(out / "images" / cams.cell(r, cams.require_column("name")));
    ASSERT_TRUE(m.lat_deg && m.lon_deg && m.alt_m);
    EXPECT_NEAR(*m.lat_deg, *cams.number(r, cams.require_column("lat")), 1e-7);
    EXPECT_NEAR(*m.lon_deg, *cams.number(r, cams.require_column("lon")), 1e-7);
    EXPECT_NEAR(*m.alt_m, *cams.number(r, cams.require_column("alt_m")), 1e-3);
    EXPECT_TRUE(m.gimbal_pitch_deg.has_value()) << "the copy keeps the XMP";
  }

  // Footprints: ogrinfo opens them; each polygon's area (in UTM) matches the camera geometry
  // W H (h / f)^2 of a nadir photo at its height.
  const testing::TempDir log("ogrinfo");
  const std::string cmd = "ogrinfo -so -al " + (out / "footprints.geojson").string() + " > " + (log / "o.txt").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_NE(testing::read_file(log / "o.txt").find("Feature Count: 18"), std::string::npos);
  ensure_gdal_registered();
  std::unique_ptr<GDALDataset> ds(GDALDataset::Open((out / "footprints.geojson").c_str(), GDAL_OF_VECTOR));
  ASSERT_NE(ds, nullptr);
  OGRSpatialReference utm;
  utm.importFromEPSG(32615);
  int checked = 0;
  for (auto& f : *ds->GetLayer(0)) {
    std::unique_ptr<OGRGeometry> g(f->GetGeometryRef()->clone());
    ASSERT_EQ(g->transformTo(&utm), OGRERR_NONE);
    const double area = g->toPolygon()->get_Area();
    std::size_t row = 0;
    while (row < cams.rows() && cams.cell(row, 0) != f->GetFieldAsString("name")) ++row;
    ASSERT_LT(row, cams.rows());
    const double h = *cams.number(row, cams.require_column("height_m"));
    const double expect = (1600 * h / 889) * (900 * h / 889);  // the rig's 889 px
    EXPECT_NEAR(area / expect, 1.0, 0.01) << f->GetFieldAsString("name");
    ++checked;
  }
  EXPECT_EQ(checked, 18);

  // Orthophotos: GeoTIFFs in UTM 15N at about the photos' 4.5 cm ground sample distance,
  // lying over their footprints.
  const GeoRaster ortho = GeoRaster::load(out / "ortho" / "DJI_0020.tif");
  EXPECT_EQ(ortho.utm_zone(), 15);
  EXPECT_NEAR(ortho.gsd_m(), 40.1 / 889, 0.002);
  const geo::LatLon c = ortho.pixel_to_latlon({ortho.width() / 2.0, ortho.height() / 2.0});
  const std::size_t r20 = 2;  // DJI_0020
  EXPECT_NEAR(c.lat_deg, *cams.number(r20, cams.require_column("lat")), 2e-5);
  EXPECT_NEAR(c.lon_deg, *cams.number(r20, cams.require_column("lon")), 3e-5);
}

TEST(GeorefData, HelmertOfOdmCameraCentresAgainstExifGps) {
  SKYFIX_REQUIRE_DATA(brighton, "brighton-beach");
  const PointSet odm = read_point_set(brighton / "odm_testerarm" / "shots.geojson");
  const PointSet exif = read_point_set(brighton / "exif_xmp.csv", odm.utm_zone);
  const PointPairs p = pair_points(odm, exif);
  ASSERT_EQ(p.from.size(), 18u);
  EXPECT_TRUE(p.unmatched.empty());
  const HelmertResult h = fit_helmert(p.from, p.to);
  // ODM aligned its reconstruction to these GPS positions: the transform is close to the
  // identity and the residuals are the GPS noise that the bundle adjustment smoothed away.
  EXPECT_LT(h.shift_at_centroid.norm(), 0.01);
  EXPECT_LT(std::fabs(h.scale - 1), 0.01);
  EXPECT_GT(h.residual_rms_m, 0.1);
  EXPECT_LT(h.residual_rms_m, 0.5);
  for (int k = 0; k < 3; ++k) EXPECT_GT(h.sigma_translation_m[k], 0);
  std::printf("%s", helmert_report(h, p.names).c_str());
}

// Writes a Float32 GeoTIFF DEM at `height_m` over a `half_m` square around (lat, lon), UTM.
void write_dem(const fs::path& file, double lat, double lon, double half_m, double height_m) {
  ensure_gdal_registered();
  const geo::UtmCoord u = geo::to_utm({lat, lon});
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  std::unique_ptr<GDALDataset> ds(drv->Create(file.c_str(), 100, 100, 1, GDT_Float32, nullptr));
  double gt[6] = {u.easting_m - half_m, 2 * half_m / 100, 0, u.northing_m + half_m, 0, -2 * half_m / 100};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(geo::utm_epsg(u.zone, u.north));
  ds->SetSpatialRef(&srs);
  std::vector<float> v(100 * 100, static_cast<float>(height_m));
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 100, 100, v.data(), 100, 100, GDT_Float32, 0, 0), CE_None);
}

TEST(GeorefData, BadInputIsNamedPerPhotoAndTheRestGoesOn) {
  SKYFIX_REQUIRE_DATA(seneca, "seneca");
  TempDir dir("georef_bad");
  fs::create_directories(dir / "photos");
  // Four consecutive frames; IMG_0449 loses its capture time.
  for (const char* f : {"IMG_0447.jpg", "IMG_0448.jpg", "IMG_0449.jpg", "IMG_0450.jpg"})
    fs::copy_file(seneca / "images" / f, dir / "photos" / f);
  {
    auto image = Exiv2::ImageFactory::open((dir / "photos" / "IMG_0449.jpg").string());
    image->readMetadata();
    Exiv2::ExifData& e = image->exifData();
    for (const char* key : {"Exif.Photo.DateTimeOriginal", "Exif.Image.DateTime", "Exif.Photo.DateTimeDigitized"}) {
      auto it = e.findKey(Exiv2::ExifKey(key));
      if (it != e.end()) e.erase(it);
    }
    image->writeMetadata();
  }
  // A track that ends before IMG_0450's exposure.
  const CsvTable full = CsvTable::read(seneca / "exif_xmp.csv");
  {
    std::ofstream t(dir / "track.csv");
    t << join(full.header(), ",") << "\n";
    for (std::size_t r = 0; r < 3; ++r) {
      std::vector<std::string> cells;
      for (std::size_t c = 0; c < full.header().size(); ++c) cells.push_back(full.cell(r, static_cast<int>(c)));
      t << join(cells, ",") << "\n";
    }
  }
  // A DEM that covers IMG_0447's ground only partly.
  write_dem(dir / "dem.tif", 41.0347606, -83.3054654, 20, 215);
  TempDir out("georef_bad_out");
  GeorefOptions o = load(kConfigs / "data" / "seneca-georef.toml",
                         {"photos.path=" + (dir / "photos").string(), "track.path=" + (dir / "track.csv").string(),
                          "photos.estimate_clock_offset=false", "photos.clock_offset_s=14434",
                          "output.path=" + out.path().string(), "output.ortho=false"});
  const GeorefSummary flat = run_georef(o);
  ASSERT_EQ(flat.results.size(), 4u);
  EXPECT_EQ(flat.results[0].dropped, "");
  EXPECT_EQ(flat.results[1].dropped, "");
  EXPECT_EQ(flat.results[2].dropped, "no capture time (EXIF DateTimeOriginal) to place on the track");
  EXPECT_NE(flat.results[3].dropped.find("is after the track ends (2013-06-04T17:38:21.000Z)"), std::string::npos)
      << flat.results[3].dropped;
  EXPECT_EQ(flat.kept, 2);
  // The same reasons reach cameras.csv.
  const CsvTable cams = CsvTable::read(out / "cameras.csv");
  EXPECT_EQ(cams.cell(2, cams.require_column("reason")), flat.results[2].dropped);
  EXPECT_EQ(cams.cell(2, cams.require_column("kept")), "0");

  o.ground.dem = dir / "dem.tif";
  o.ground.dem_datum = "ellipsoidal";  // the file states none; its 215 m are WGS84 heights
  const GeorefSummary with_dem = run_georef(o);
  EXPECT_NE(with_dem.results[0].notes.find("DEM does not cover"), std::string::npos) << with_dem.results[0].notes;
  EXPECT_EQ(with_dem.results[0].dropped, "") << "a photo without a footprint is still geotagged";
  EXPECT_EQ(with_dem.kept, 2);
}

}  // namespace
}  // namespace skyfix
