#include "skyfix/estimators/georef/photo_placement.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/estimators/georef/blur.h"
#include "skyfix/estimators/georef/clock_offset.h"
#include "skyfix/estimators/georef/image_chain.h"
#include "skyfix/estimators/georef/selection.h"
#include "skyfix/estimators/georef/yaw_check.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/gnss/gnss_track.h"
#include "skyfix/sensors/gnss/lever_arm.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/dataset.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/io/track_files.h"
#include "skyfix/sensors/map/dem.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {
namespace fs = std::filesystem;

void PlacedPhoto::place(const Eigen::Vector3d& lever, const geo::LocalEnu& frame) {
  pose.p_world = camera_position(antenna, q_world_body, lever);
  const geo::LatLonAlt g = frame.reverse(pose.p_world);
  r.lat_deg = g.lat_deg, r.lon_deg = g.lon_deg, r.alt_m = g.alt_m;
}

namespace {

// The body attitude when the photo's own XMP has flight angles.
std::optional<Eigen::Quaterniond> photo_body_attitude(const PhotoMetadata& m) {
  if (m.flight_yaw_deg && m.flight_pitch_deg && m.flight_roll_deg)
    return geo::attitude_from_ypr_deg(*m.flight_yaw_deg, *m.flight_pitch_deg, *m.flight_roll_deg);
  return std::nullopt;
}

Eigen::Quaterniond level_body(double heading_deg) { return geo::attitude_from_ypr_deg(heading_deg, 0, 0); }

struct CameraSource {
  std::shared_ptr<const CameraModel> rig_camera;
  Eigen::Quaterniond mount = downward_camera_mount();
};

CameraSource camera_source(const GeorefCameraOptions& o) {
  CameraSource c;
  if (o.rig.empty()) return c;
  const auto cams = load_rig_cameras(o.rig);
  const auto mounts = load_rig_mounts(o.rig);
  std::string name = o.name;
  if (name.empty()) {
    if (cams.size() != 1)
      throw Error(o.rig.string() + ": the rig has " + std::to_string(cams.size()) +
                  " cameras; name one with [camera] name");
    name = cams.begin()->first;
  }
  if (!cams.count(name)) {
    std::vector<std::string> names;
    for (const auto& [n, _] : cams) names.push_back(n);
    throw Error(o.rig.string() + ": no camera '" + name + "'" + did_you_mean(name, names) + "; it has " +
                join(names, ", "));
  }
  c.rig_camera = cams.at(name);
  if (mounts.count(name)) c.mount = mounts.at(name);
  return c;
}

std::shared_ptr<const CameraModel> photo_camera(const CameraSource& src, const GeorefCameraOptions& o,
                                                const PlacedPhoto& p) {
  std::shared_ptr<const CameraModel> cam;
  if (src.rig_camera) {
    cam = src.rig_camera;
    if (cam->width() != p.size.width) cam = cam->scaled(double(p.size.width) / cam->width());
  } else {
    cam = camera_from_exif(p.meta.optics, p.size.width, p.size.height);
  }
  if (o.focal_px > 0)
    cam = make_camera(cam->model(), cam->width(), cam->height(), o.focal_px, o.focal_px, cam->cx(), cam->cy(),
                      cam->distortion());
  return cam;
}

// Capture times by file name from a CSV, or from an ArduPilot log's exposures in the photos'
// order (GeorefPhotoOptions::times).
std::map<std::string, Timestamp> read_capture_times(const fs::path& file, const std::vector<fs::path>& photos) {
  if (to_lower(file.extension().string()) == ".bin") {
    const std::vector<Timestamp> exposures = read_dataflash_exposures(file);
    if (exposures.size() != photos.size())
      throw Error(file.string() + ": " + std::to_string(exposures.size()) + " exposures (CAM or TRIG records) for " +
                  std::to_string(photos.size()) + " photos: [photos] times from a log needs one record per photo, "
                  "in the photos' order (remove the photos of failed triggers, or give a CSV)");
    std::map<std::string, Timestamp> out;
    for (std::size_t i = 0; i < photos.size(); ++i) out[photos[i].filename().string()] = exposures[i];
    return out;
  }
  const CsvTable t = CsvTable::read(file);
  const int ci = t.column_of_any({"image", "file", "filename", "name", "photo"});
  const int ct = t.column_of_any(time_column_names());
  if (ci < 0 || ct < 0)
    throw Error(file.string() +
                ": [photos] times needs an image column (image, file, filename, name) and a time "
                "column (timestamp_ns, time, ...); its header is " +
                join(t.header(), ","));
  std::map<std::string, Timestamp> out;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const auto time = parse_time_cell(t.cell(r, ct));
    if (!time)
      throw Error(t.name() + ":" + std::to_string(t.line(r)) + ": '" + t.cell(r, ct) +
                  "' is not a time (integer ns, seconds since the epoch, ISO 8601 UTC or YYYY:MM:DD HH:MM:SS)");
    out[fs::path(t.cell(r, ci)).filename().string()] = *time;
  }
  return out;
}

}  // namespace

GeorefOptions resolve_dataset_photos(GeorefOptions o) {
  if (!fs::exists(o.photos.path / "manifest.toml")) return o;
  const DatasetManifest m = read_dataset_manifest(o.photos.path);
  o.photos.path = m.dir / "frames";
  if (o.photos.times.empty()) o.photos.times = m.frames;
  if (o.track.path.empty()) o.track.path = m.truth;
  if (o.camera.rig.empty()) {
    o.camera.rig = m.rig;
    if (o.camera.name.empty()) o.camera.name = m.camera;
  }
  if (o.camera.attitude == "auto") o.camera.attitude = "body";
  if (!std::isfinite(o.ground.height_m) && o.ground.dem.empty()) o.ground.height_m = m.ground_alt_m;
  return o;
}

namespace {

// One placement job: its inputs opened once, then the steps of place_photos in order, each on
// the photos placed so far.
class PhotoPlacement {
 public:
  PhotoPlacement(const GeorefOptions& options, const std::function<void(int, int, const std::string&)>& progress)
      : o(resolve_dataset_photos(options)), progress(progress) {
    ensure_gdal_registered();
    files = list_images(o.photos.path, o.photos.extensions);
    if (files.empty())
      throw Error("no photos in '" + o.photos.path.string() + "' with the extensions " + join(o.photos.extensions, ", "));
    cam_src = camera_source(o.camera);
    if (!o.track.path.empty()) {
      track = read_gnss_track(o.track.path,
                              {o.track.time_column, o.track.lat_column, o.track.lon_column, o.track.alt_column});
      interp.emplace(*track, parse_interpolation(o.track.interpolation), o.track.max_gap_s);
    }
    if (!o.ground.dem.empty()) dem = std::make_shared<const Dem>(Dem::load(dem_spec_of(o.ground)));
    lever = Eigen::Vector3d(o.camera.lever_arm_m[0], o.camera.lever_arm_m[1], o.camera.lever_arm_m[2]);
    if (!o.photos.times.empty()) times = read_capture_times(o.photos.times, files);
  }
  PhotoPlacement(const PhotoPlacement&) = delete;
  PhotoPlacement& operator=(const PhotoPlacement&) = delete;

  PlacedPhotos run() {
    read_photos();
    choose_frame();
    estimate_clock();
    for (PlacedPhoto& p : photos)
      if (p.r.dropped.empty()) position(p);
    vertical_speeds();
    chain_heights();
    make_ground();
    apply_chain_heights();
    check_yaws();
    select();
    return PlacedPhotos{std::move(photos), *frame, std::move(ground), positioned, o.photos.estimate_clock_offset,
                        clock_offset_s, clock_median_distance_m};
  }

 private:
  void read_photos();
  void choose_frame();
  void estimate_clock();
  void position(PlacedPhoto& p);
  void vertical_speeds();
  void chain_heights();
  void make_ground();
  void apply_chain_heights();
  void check_yaws();
  void select();

  const GeorefOptions o;
  const std::function<void(int, int, const std::string&)>& progress;
  std::vector<fs::path> files;
  CameraSource cam_src;
  std::optional<GnssTrack> track;
  std::optional<TrackInterpolator> interp;  // refers to `track`
  Eigen::Vector3d lever;
  std::shared_ptr<const Dem> dem;  // shared with the ground function the result carries
  std::map<std::string, Timestamp> times;

  std::vector<PlacedPhoto> photos;
  std::optional<geo::LocalEnu> frame;
  double clock_offset_s = 0, clock_median_distance_m = 0;
  int positioned = 0;
  std::vector<double> chain_height;  // per photo, from the chained images (NaN: none)
  std::optional<double> chain_ground_z;
  GroundHeight ground;
};

// 1. Every photo read: metadata, pixels, camera, blur.
void PhotoPlacement::read_photos() {
  photos.resize(files.size());
  const int total = static_cast<int>(files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    PlacedPhoto& p = photos[i];
    p.file = files[i];
    p.r.name = files[i].filename().string();
    if (progress) progress(static_cast<int>(i), total, "reading photos");
    try {
      p.meta = read_photo_metadata(p.file);
    } catch (const Error& e) {
      p.r.dropped = std::string("unreadable metadata: ") + e.what();
      continue;
    }
    const cv::Mat image = cv::imread(p.file.string(), cv::IMREAD_COLOR);  // not kept: jobs have thousands
    if (image.empty()) {
      p.r.dropped = "cannot decode the image";
      continue;
    }
    p.size = image.size();
    try {
      p.camera = photo_camera(cam_src, o.camera, p);
    } catch (const Error& e) {
      p.r.dropped = std::string("no camera: ") + e.what();
      continue;
    }
    if (o.selection.blur) {
      try {
        p.r.blur = crete_blur(image);
      } catch (const Error& e) {
        p.r.notes = std::string("no blur score: ") + e.what();  // kept: nothing is known against it
      }
    }
    if (!times.empty()) {
      const auto it = times.find(p.r.name);
      if (it != times.end())
        p.meta.capture_time = it->second;
      else
        p.meta.capture_time.reset();  // the table is the clock: a photo missing from it has no time
    }
    if (p.meta.capture_time) p.utc = *p.meta.capture_time + seconds_to_ns(o.photos.clock_offset_s);
  }
  if (progress) progress(total, total, "reading photos");
}

// 2. The local frame: the track's, else the first photo with EXIF GPS.
void PhotoPlacement::choose_frame() {
  if (interp) {
    frame = interp->frame();
  } else {
    for (const PlacedPhoto& p : photos)
      if (p.meta.lat_deg && p.meta.lon_deg) {
        frame.emplace(geo::LatLonAlt{*p.meta.lat_deg, *p.meta.lon_deg, p.meta.alt_m.value_or(0)});
        break;
      }
    if (!frame) throw Error("no photo in '" + o.photos.path.string() + "' has EXIF GPS, and [track] path is not set");
  }
  clock_offset_s = o.photos.clock_offset_s;
}

// 2b. The camera clock's offset from the track's, when asked for.
void PhotoPlacement::estimate_clock() {
  if (o.photos.estimate_clock_offset) {
    std::vector<Timestamp> t;
    std::vector<Eigen::Vector3d> x;
    for (const PlacedPhoto& p : photos)
      if (p.r.dropped.empty() && p.meta.capture_time && p.meta.lat_deg && p.meta.lon_deg) {
        t.push_back(*p.meta.capture_time);
        x.push_back(frame->forward({*p.meta.lat_deg, *p.meta.lon_deg, p.meta.alt_m.value_or(0)}));
      }
    const ClockOffset c = estimate_clock_offset(t, x, *interp, o.photos.clock_search_s);
    clock_offset_s = c.offset_s;
    clock_median_distance_m = c.median_distance_m;
    for (PlacedPhoto& p : photos)
      if (p.meta.capture_time) p.utc = *p.meta.capture_time + seconds_to_ns(c.offset_s);
  }
}

// 3. A photo's position (track or EXIF) and attitude (track, XMP gimbal or body, or level).
void PhotoPlacement::position(PlacedPhoto& p) {
  std::optional<Eigen::Quaterniond> q_body = photo_body_attitude(p.meta);
  double heading = p.meta.flight_yaw_deg.value_or(p.meta.gimbal_yaw_deg.value_or(0));
  std::string heading_from = p.meta.flight_yaw_deg ? "xmp flight yaw" : p.meta.gimbal_yaw_deg ? "xmp gimbal yaw" : "";
  if (interp) {
    if (!p.utc) {
      p.r.dropped = "no capture time (EXIF DateTimeOriginal) to place on the track";
      return;
    }
    const auto s = interp->state(*p.utc);
    if (!s) {
      p.r.dropped = "no position: the exposure at " + iso8601_utc(*p.utc) + " is " + interp->why_not(*p.utc);
      return;
    }
    p.antenna = s->p_enu;
    p.vel = s->v_enu;
    p.have_vel = true;
    if (s->q_world_body) {
      q_body = s->q_world_body;
      heading_from = "track attitude";
    }
    if (!p.meta.flight_yaw_deg && s->v_enu.head<2>().norm() > 0.5) {
      heading = geo::wrap_360(std::atan2(s->v_enu.x(), s->v_enu.y()) * 180 / M_PI);
      if (heading_from.empty()) heading_from = "track course";
    }
  } else {
    if (!p.meta.lat_deg || !p.meta.lon_deg) {
      p.r.dropped = "no position: no EXIF GPS, and [track] path is not set";
      return;
    }
    p.antenna = frame->forward({*p.meta.lat_deg, *p.meta.lon_deg, p.meta.alt_m.value_or(0)});
  }
  const Eigen::Quaterniond body = q_body.value_or(level_body(heading));
  p.q_world_body = body;
  std::string mode = o.camera.attitude;
  if (mode == "auto") mode = p.meta.gimbal_pitch_deg ? "gimbal" : q_body ? "body" : "nadir";
  if (mode == "gimbal") {
    if (!p.meta.gimbal_pitch_deg) {
      p.r.dropped = "no gimbal angles in the XMP ([camera] attitude = \"gimbal\")";
      return;
    }
    p.pose.q_world_camera = camera_attitude_from_gimbal(p.meta.gimbal_yaw_deg.value_or(heading),
                                                        *p.meta.gimbal_pitch_deg, p.meta.gimbal_roll_deg.value_or(0));
  } else if (mode == "body") {
    p.pose.q_world_camera = camera_attitude_from_body(body, cam_src.mount);
  } else {
    p.pose.q_world_camera = camera_attitude_from_body(level_body(heading), downward_camera_mount());
  }
  p.place(lever, *frame);
  p.r.positioned = true;
  p.r.heading_from = heading_from;
  // Angles as the photo's own metadata states them: a gimbal head's (pitch -90 = nadir), copied
  // rather than recomputed, since at pitch -90 Z-Y-X angles are not unique; else the vehicle's.
  p.r.angles = mode == "gimbal" ? "gimbal" : "body";
  const Eigen::Vector3d ypr = mode == "gimbal"
                                  ? Eigen::Vector3d(geo::wrap_360(p.meta.gimbal_yaw_deg.value_or(heading)),
                                                    *p.meta.gimbal_pitch_deg, p.meta.gimbal_roll_deg.value_or(0))
                                  : geo::ypr_deg_from_attitude(body);
  p.r.yaw_deg = ypr[0], p.r.pitch_deg = ypr[1], p.r.roll_deg = ypr[2];
  ++positioned;
}

// 3a. Vertical speed without a track: from the neighbouring photos.
void PhotoPlacement::vertical_speeds() {
  if (!interp)
    for (std::size_t i = 0; i < photos.size(); ++i) {
      if (!photos[i].r.positioned || !photos[i].utc) continue;
      const std::size_t a = i > 0 && photos[i - 1].r.positioned && photos[i - 1].utc ? i - 1 : i;
      const std::size_t b = i + 1 < photos.size() && photos[i + 1].r.positioned && photos[i + 1].utc ? i + 1 : i;
      if (a == b) continue;
      const double dt = ns_to_seconds(*photos[b].utc - *photos[a].utc);
      if (dt > 0 && dt < 60) {
        photos[i].vel.z() = (photos[b].antenna.z() - photos[a].antenna.z()) / dt;
        photos[i].have_vel = true;
      }
    }
}

// 3b. Heights (and missing headings) from the images chained to the GNSS positions.
void PhotoPlacement::chain_heights() {
  chain_height.assign(photos.size(), NAN);
  if (o.ground.flying_height != "images") return;
  {
    std::vector<std::size_t> idx;
    std::vector<ChainPhoto> in;
    for (std::size_t i = 0; i < photos.size(); ++i) {
      const PlacedPhoto& p = photos[i];
      if (!p.r.positioned || !p.r.dropped.empty()) continue;
      idx.push_back(i);
      ChainPhoto c;
      c.image = [f = p.file] { return cv::imread(f.string(), cv::IMREAD_GRAYSCALE); };
      c.en = p.pose.p_world.head<2>();
      c.focal_px = p.camera->fx(), c.cx = p.camera->cx(), c.cy = p.camera->cy();
      if (!p.r.heading_from.empty()) c.q_world_camera = p.pose.q_world_camera;  // a stated attitude
      in.push_back(std::move(c));
    }
    const int total = static_cast<int>(in.size());
    const ImageChain chain = chain_photos_to_track(in, {}, [&](int done, int) {
      if (progress) progress(done, total, "chaining images");
    });
    std::vector<double> ground_z;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      PlacedPhoto& p = photos[idx[k]];
      const ChainedPhoto& c = chain.photos[k];
      if (!c.ok) {
        p.r.dropped = "no flying height from the images: " + c.why +
                      " (it needs consecutive photos that overlap, over a GNSS baseline; or set [ground] "
                      "flying_height = \"gnss\")";
        continue;
      }
      chain_height[idx[k]] = c.height_m;
      ground_z.push_back(p.pose.p_world.z() - c.height_m);
      p.r.notes += std::string(p.r.notes.empty() ? "" : "; ") + "height " + format_fixed(c.height_m, 1) +
                   " m from " + std::to_string(c.fitted) + " chained photos over " +
                   std::to_string(static_cast<int>(c.extent_m)) + " m (GNSS residual RMS " +
                   format_fixed(c.residual_rms_m, 1) + " m)";
      p.have_vel = false;  // the GNSS altitude's rate means nothing here
      if (p.r.heading_from.empty() && o.camera.attitude != "gimbal") {
        p.q_world_body = level_body(c.heading_deg);
        p.pose.q_world_camera = camera_attitude_from_body(p.q_world_body, downward_camera_mount());
        p.place(lever, *frame);
        p.r.yaw_deg = geo::wrap_360(c.heading_deg);
        p.r.heading_from = "images (chained to the GNSS track)";
      }
    }
    if (!ground_z.empty() && !dem && !std::isfinite(o.ground.height_m)) {
      std::nth_element(ground_z.begin(), ground_z.begin() + ground_z.size() / 2, ground_z.end());
      chain_ground_z = ground_z[ground_z.size() / 2];
    }
  }
}

// 4. The ground: the DEM, the chained images' median ground, [ground] height_m, or the photos'
// heights above take-off.
void PhotoPlacement::make_ground() {
  if (dem) {
    ground = [dem = dem, frame = *frame](double e, double n) -> std::optional<double> {
      const geo::LatLonAlt g = frame.reverse({e, n, 0});
      const auto h = dem->height({g.lat_deg, g.lon_deg});
      if (!h) return std::nullopt;
      return frame.forward({g.lat_deg, g.lon_deg, *h}).z();
    };
  } else if (chain_ground_z) {
    ground = flat_ground(*chain_ground_z);
  } else {
    double z = o.ground.height_m;
    if (!std::isfinite(z)) {
      std::vector<double> g;
      for (const PlacedPhoto& p : photos)
        if (p.r.positioned && p.meta.relative_alt_m && p.meta.alt_m)
          g.push_back(*p.meta.alt_m - *p.meta.relative_alt_m);
      if (g.empty())
        throw Error(
            "[ground] height_m is not set, there is no [ground] dem, and the photos carry no height above "
            "take-off to derive it: set the ground's ellipsoidal height");
      std::nth_element(g.begin(), g.begin() + g.size() / 2, g.end());
      z = g[g.size() / 2];
    }
    ground = flat_ground(frame->forward({frame->origin().lat_deg, frame->origin().lon_deg, z}).z());
  }
}

// The chained heights above that ground: each camera moved up or down to its height.
void PhotoPlacement::apply_chain_heights() {
  for (std::size_t i = 0; i < photos.size(); ++i) {
    PlacedPhoto& p = photos[i];
    if (!std::isfinite(chain_height[i])) continue;
    const auto g = ground(p.pose.p_world.x(), p.pose.p_world.y());
    if (!g) continue;
    p.antenna.z() += *g + chain_height[i] - p.pose.p_world.z();
    p.place(lever, *frame);
  }
}

// 4b. The stated yaw against the image content, photo by photo (with the next photo, else
// the previous one).
void PhotoPlacement::check_yaws() {
  if (o.camera.yaw_check_deg <= 0) return;
  {
    std::vector<std::size_t> placed;
    for (std::size_t i = 0; i < photos.size(); ++i)
      if (photos[i].r.positioned && photos[i].r.dropped.empty()) placed.push_back(i);
    std::map<std::size_t, cv::Mat> cache;  // the two or three photos in use
    auto image = [&](std::size_t i) -> const cv::Mat& {
      if (!cache.count(i)) cache[i] = cv::imread(photos[i].file.string(), cv::IMREAD_GRAYSCALE);
      return cache[i];
    };
    for (std::size_t k = 0; k < placed.size(); ++k) {
      if (progress) progress(static_cast<int>(k), static_cast<int>(placed.size()), "checking yaw");
      PlacedPhoto& p = photos[placed[k]];
      // A heading from the chained images already is the image content's, from more photos.
      if (std::isfinite(chain_height[placed[k]]) && p.r.heading_from.rfind("images", 0) == 0) continue;
      for (const std::size_t j : {k + 1, k - 1}) {
        if (j >= placed.size()) continue;
        const PlacedPhoto& q = photos[placed[j]];
        const Eigen::Vector3d& qc = q.pose.p_world;
        const auto g = ground(qc.x(), qc.y());
        if (!g) continue;
        const auto c = yaw_from_images(image(placed[k]), image(placed[j]), *p.camera, p.pose, {qc.x(), qc.y(), *g});
        if (!c) continue;
        p.r.yaw_check_deg = c->correction_deg;
        // A photo with no heading of its own (assumed north) takes the one its content shows.
        const bool unknown = p.r.heading_from.empty();
        if (unknown || std::fabs(c->correction_deg) > o.camera.yaw_check_deg) {
          // Heading +d: the camera and the body turned clockwise (seen from above) by d.
          const double d = c->correction_deg;
          p.pose = rotate_about_optical_axis(p.pose, d);
          const Eigen::Quaterniond turn(Eigen::AngleAxisd(-d * M_PI / 180, Eigen::Vector3d::UnitZ()));
          p.q_world_body = (turn * p.q_world_body).normalized();
          p.place(lever, *frame);  // the lever arm turns with the body
          p.r.yaw_deg = geo::wrap_360(p.r.yaw_deg + d);
          p.r.heading_from =
              unknown ? "images (yaw check with " + q.r.name + ")" : p.r.heading_from + ", corrected by the images";
          if (!unknown)
            p.r.notes += std::string(p.r.notes.empty() ? "" : "; ") + "yaw corrected by " + format_fixed(d, 1) +
                         " deg: the image content disagrees with the stated attitude (" + std::to_string(c->inliers) +
                         " ORB inliers with " + q.r.name + ")";
        }
        break;  // one neighbour that matched decides
      }
      const std::size_t keep_from = k > 0 ? placed[k - 1] : 0;  // the next round uses k - 1 .. k + 2 at most
      for (auto it = cache.begin(); it != cache.end();) it = it->first < keep_from ? cache.erase(it) : std::next(it);
    }
    if (progress && !placed.empty())
      progress(static_cast<int>(placed.size()), static_cast<int>(placed.size()), "checking yaw");
  }
}

// 5. Footprints, heights, selection.
void PhotoPlacement::select() {
  std::vector<SelectionItem> items(photos.size());
  std::vector<Footprint> fps(photos.size());
  for (std::size_t i = 0; i < photos.size(); ++i) {
    PlacedPhoto& p = photos[i];
    items[i].name = p.r.name;
    items[i].blur = p.r.blur;
    items[i].dropped = p.r.dropped;
    if (!p.r.positioned) continue;
    const Eigen::Vector3d& c = p.pose.p_world;
    if (const auto h = ground(c.x(), c.y())) p.r.height_m = c.z() - *h;
    items[i].height_m = p.r.height_m;
    if (p.have_vel) items[i].vertical_speed_mps = p.vel.z();
    p.footprint = ground_footprint(*p.camera, p.pose, ground);
    if (p.footprint.valid)
      p.r.footprint_area_m2 = p.footprint.area_m2;
    else
      p.r.notes += (p.r.notes.empty() ? "" : "; ") + std::string("no footprint: ") + p.footprint.problem;
    fps[i] = p.footprint;
  }
  if (o.selection.blur) select_by_blur(items, o.selection.max_blur);
  if (o.selection.height) select_by_height(items, o.selection.height_tolerance, o.selection.max_vertical_speed_mps);
  if (o.selection.overlap) select_by_overlap(items, fps, o.selection.target_overlap);
  for (std::size_t i = 0; i < photos.size(); ++i) photos[i].r.dropped = items[i].dropped;
}

}  // namespace

PlacedPhotos place_photos(const GeorefOptions& options,
                          const std::function<void(int, int, const std::string&)>& progress) {
  return PhotoPlacement(options, progress).run();
}

}  // namespace skyfix
