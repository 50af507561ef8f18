#include "skyfix/sensors/camera/camera_model.h"

#include <Eigen/LU>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

// ---- pinhole ----------------------------------------------------------------

std::shared_ptr<const PinholeCamera> PinholeCamera::make(int w, int h, double fx, double fy, double cx, double cy,
                                                         Distortion d) {
  if (w <= 0 || h <= 0 || !(fx > 0) || !(fy > 0)) throw Error("camera needs positive width, height, fx and fy");
  return std::make_shared<PinholeCamera>(w, h, fx, fy, cx, cy, d);
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = 1 + d_[0] * r2 + d_[1] * r4 + d_[4] * r6;
  return {x * radial + 2 * d_[2] * x * y + d_[3] * (r2 + 2 * x * x),
          y * radial + d_[2] * (r2 + 2 * y * y) + 2 * d_[3] * x * y};
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p) const {
  if (p.z() <= 0) return std::nullopt;
  const Eigen::Vector2d d = distort({p.x() / p.z(), p.y() / p.z()});
  return Eigen::Vector2d(fx_ * d.x() + cx_, fy_ * d.y() + cy_);
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d target((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
  Eigen::Vector2d xy = target;  // Newton on distort(xy) = target, numerical Jacobian
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d r = distort(xy) - target;
    if (r.norm() < 1e-14) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (distort(xy + Eigen::Vector2d(h, 0)) - distort(xy - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (distort(xy + Eigen::Vector2d(0, h)) - distort(xy - Eigen::Vector2d(0, h))) / (2 * h);
    xy -= J.inverse() * r;
  }
  return Eigen::Vector3d(xy.x(), xy.y(), 1).normalized();
}

std::shared_ptr<const CameraModel> PinholeCamera::scaled(double s) const {
  // Pixel centres: u' = s (u + 0.5) - 0.5.
  return make(static_cast<int>(std::lround(width_ * s)), static_cast<int>(std::lround(height_ * s)), fx_ * s, fy_ * s,
              s * (cx_ + 0.5) - 0.5, s * (cy_ + 0.5) - 0.5, d_);
}

// ---- fisheye ----------------------------------------------------------------

std::shared_ptr<const FisheyeCamera> FisheyeCamera::make(int w, int h, double fx, double fy, double cx, double cy,
                                                         Distortion d, double max_theta_rad) {
  if (w <= 0 || h <= 0 || !(fx > 0) || !(fy > 0)) throw Error("camera needs positive width, height, fx and fy");
  return std::make_shared<FisheyeCamera>(w, h, fx, fy, cx, cy, d, max_theta_rad);
}

double FisheyeCamera::theta_d(double t) const {
  const double t2 = t * t;
  return t * (1 + t2 * (d_[0] + t2 * (d_[1] + t2 * (d_[2] + t2 * d_[3]))));
}

std::optional<Eigen::Vector2d> FisheyeCamera::project(const Eigen::Vector3d& p) const {
  const double rxy = std::hypot(p.x(), p.y());
  const double theta = std::atan2(rxy, p.z());
  if (theta > max_theta_) return std::nullopt;
  if (rxy < 1e-15) return Eigen::Vector2d(cx_, cy_);
  const double s = theta_d(theta) / rxy;
  return Eigen::Vector2d(fx_ * p.x() * s + cx_, fy_ * p.y() * s + cy_);
}

Eigen::Vector3d FisheyeCamera::unproject(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d m((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
  const double td = m.norm();
  if (td < 1e-15) return {0, 0, 1};
  // Newton on theta_d(t) = td, kept inside [0, max_theta] where the model is trusted: a pixel
  // outside the lens's field (an image corner beyond the image circle) maps to its edge.
  double t = std::min(td, max_theta_);
  if (theta_d(max_theta_) <= td) {
    t = max_theta_;
  } else {
    for (int it = 0; it < 50; ++it) {
      const double t2 = t * t;
      const double f = theta_d(t) - td;
      const double df = 1 + t2 * (3 * d_[0] + t2 * (5 * d_[1] + t2 * (7 * d_[2] + t2 * 9 * d_[3])));
      const double step = f / df;
      t = std::clamp(t - step, 0.0, max_theta_);
      if (std::abs(step) < 1e-15) break;
    }
  }
  const Eigen::Vector2d dir = m / td;
  return Eigen::Vector3d(std::sin(t) * dir.x(), std::sin(t) * dir.y(), std::cos(t));
}

std::shared_ptr<const CameraModel> FisheyeCamera::scaled(double s) const {
  return make(static_cast<int>(std::lround(width_ * s)), static_cast<int>(std::lround(height_ * s)), fx_ * s, fy_ * s,
              s * (cx_ + 0.5) - 0.5, s * (cy_ + 0.5) - 0.5, d_, max_theta_);
}

// ---- construction and loading -------------------------------------------------

std::shared_ptr<const CameraModel> make_camera(const std::string& model, int w, int h, double fx, double fy, double cx,
                                               double cy, const std::vector<double>& d) {
  if (model == "pinhole") {
    if (!(d.empty() || d.size() == 4 || d.size() == 5))
      throw Error("pinhole distortion takes 0, 4 or 5 values (k1 k2 p1 p2 [k3]), got " + std::to_string(d.size()));
    PinholeCamera::Distortion dd{};
    for (std::size_t i = 0; i < d.size(); ++i) dd[i] = d[i];
    return PinholeCamera::make(w, h, fx, fy, cx, cy, dd);
  }
  if (model == "fisheye") {
    if (!(d.empty() || d.size() == 4))
      throw Error("fisheye distortion takes 0 or 4 values (k1 k2 k3 k4), got " + std::to_string(d.size()));
    FisheyeCamera::Distortion dd{};
    for (std::size_t i = 0; i < d.size(); ++i) dd[i] = d[i];
    return FisheyeCamera::make(w, h, fx, fy, cx, cy, dd);
  }
  throw Error("unknown camera model '" + model + "' (pinhole or fisheye)");
}

namespace {
toml::table parse_rig(const std::filesystem::path& file) {
  try {
    toml::table root = toml::parse_file(file.string());
    if (!root["camera"].as_table()) throw Error(file.string() + ": no [camera.NAME] tables");
    return root;
  } catch (const toml::parse_error& e) {
    throw Error(file.string() + ":" + std::to_string(e.source().begin.line) + ":" +
                std::to_string(e.source().begin.column) + ": TOML syntax: " + std::string(e.description()));
  }
}

// camera.NAME.KEY as n numbers, or nullopt when the key is absent. Throws "file:line:col: ..."
// when it is not n numbers.
std::optional<std::vector<double>> rig_numbers(const std::filesystem::path& file, const toml::table& t,
                                               const std::string& camera, const char* key, std::size_t n,
                                               const char* what) {
  const auto* node = t.get(key);
  if (!node) return std::nullopt;
  const auto* a = node->as_array();
  std::vector<double> v;
  bool ok = a && a->size() == n;
  for (std::size_t i = 0; ok && i < n; ++i) {
    const auto x = (*a)[i].value<double>();
    ok = x.has_value() && std::isfinite(*x);
    v.push_back(x.value_or(0));
  }
  if (!ok)
    throw Error(file.string() + ":" + std::to_string(node->source().begin.line) + ":" +
                std::to_string(node->source().begin.column) + ": camera." + camera + "." + key + " must be " + what);
  return v;
}

Eigen::Quaterniond rig_quaternion(const std::filesystem::path& file, const toml::table& t, const std::string& camera,
                                  const char* key, const char* frames, const Eigen::Quaterniond& absent) {
  const std::string what = std::string("a unit quaternion [w, x, y, z] (") + frames + ")";
  const auto v = rig_numbers(file, t, camera, key, 4, what.c_str());
  if (!v) return absent;
  const Eigen::Quaterniond q((*v)[0], (*v)[1], (*v)[2], (*v)[3]);
  if (std::abs(q.norm() - 1) > 1e-3) {
    const auto* node = t.get(key);
    throw Error(file.string() + ":" + std::to_string(node->source().begin.line) + ":" +
                std::to_string(node->source().begin.column) + ": camera." + camera + "." + key + " must be " + what);
  }
  return q.normalized();
}
}  // namespace

std::map<std::string, RigPose> load_rig_poses(const std::filesystem::path& file) {
  const toml::table root = parse_rig(file);
  std::map<std::string, RigPose> out;
  for (auto&& [name, node] : *root["camera"].as_table()) {
    const auto* t = node.as_table();
    if (!t) continue;
    const std::string cam(name.str());
    const auto c = rig_numbers(file, *t, cam, "centre_m", 3, "[x, y, z] in metres");
    if (!c) continue;
    RigPose p;
    p.centre = Eigen::Vector3d((*c)[0], (*c)[1], (*c)[2]);
    p.q_world_camera =
        rig_quaternion(file, *t, cam, "q_world_camera", "world <- camera", Eigen::Quaterniond::Identity());
    out[cam] = p;
  }
  return out;
}

std::vector<PosedCamera> load_posed_cameras(const std::filesystem::path& file, const std::vector<std::string>& names) {
  const toml::table root = parse_rig(file);
  const auto models = load_rig_cameras(file);
  const auto poses = load_rig_poses(file);
  std::vector<std::string> want = names;
  if (want.empty())
    for (const auto& [name, pose] : poses) want.push_back(name);
  if (want.empty()) throw Error(file.string() + ": no camera has a centre_m = [x, y, z] (where it stands)");
  std::vector<PosedCamera> out;
  for (const auto& name : want) {
    const auto m = models.find(name);
    if (m == models.end()) throw Error(file.string() + ": no [camera." + name + "]");
    const auto p = poses.find(name);
    if (p == poses.end())
      throw Error(file.string() + ": camera." + name + " has no centre_m = [x, y, z] (where it stands, metres)");
    double fps = 0;
    if (const auto* t = root["camera"][name].as_table(); t && t->contains("fps")) {
      const auto v = (*t)["fps"].value<double>();
      if (!v || !(*v > 0))
        throw Error(file.string() + ":" + std::to_string((*t)["fps"].node()->source().begin.line) + ": camera." +
                    name + ".fps must be a number of frames per second above 0");
      fps = *v;
    }
    out.push_back({name, m->second, p->second, fps});
  }
  return out;
}

Eigen::Quaterniond gimbal_camera_mount() { return Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5); }

Eigen::Quaterniond downward_camera_mount() {
  Eigen::Matrix3d r;  // columns: camera axes in body FRD
  r.col(0) = Eigen::Vector3d(0, 1, 0);   // image right = body right
  r.col(1) = Eigen::Vector3d(-1, 0, 0);  // image down = body backward
  r.col(2) = Eigen::Vector3d(0, 0, 1);   // optical axis = body down
  return Eigen::Quaterniond(r);
}

std::map<std::string, Eigen::Quaterniond> load_rig_mounts(const std::filesystem::path& file) {
  const toml::table root = parse_rig(file);
  std::map<std::string, Eigen::Quaterniond> out;
  for (auto&& [name, node] : *root["camera"].as_table()) {
    const auto* t = node.as_table();
    const Eigen::Quaterniond q =
        t ? rig_quaternion(file, *t, std::string(name.str()), "q_body_camera", "body FRD <- camera",
                           downward_camera_mount())
          : downward_camera_mount();
    out[std::string(name.str())] = q;
  }
  return out;
}

std::map<std::string, std::shared_ptr<const CameraModel>> load_rig_cameras(const std::filesystem::path& file) {
  const toml::table root = parse_rig(file);
  std::map<std::string, std::shared_ptr<const CameraModel>> out;
  const auto* cams = root["camera"].as_table();
  for (auto&& [name, node] : *cams) {
    const auto* t = node.as_table();
    const auto where = file.string() + ":" + std::to_string(node.source().begin.line) + ":" +
                       std::to_string(node.source().begin.column);
    if (!t) throw Error(where + ": camera." + std::string(name.str()) + " must be a table");
    const std::string what = where + ": camera." + std::string(name.str());
    double v[6];
    std::vector<std::string> missing;
    const char* keys[6] = {"width", "height", "fx", "fy", "cx", "cy"};
    for (int k = 0; k < 6; ++k) {
      auto x = (*t)[keys[k]].value<double>();
      if (!x) missing.push_back(keys[k]);
      v[k] = x.value_or(0.0);
    }
    if (!missing.empty()) {
      std::string list;
      for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
      throw Error(what + " needs numbers for: " + list);
    }
    std::vector<double> d;
    if (const auto* a = (*t)["distortion"].as_array())
      for (const auto& e : *a) d.push_back(e.value<double>().value_or(0.0));
    const std::string model = (*t)["model"].value<std::string>().value_or("pinhole");
    try {
      out[std::string(name.str())] =
          make_camera(model, static_cast<int>(v[0]), static_cast<int>(v[1]), v[2], v[3], v[4], v[5], d);
    } catch (const Error& e) {
      throw Error(what + ": " + e.what());
    }
  }
  return out;
}

std::shared_ptr<const CameraModel> load_rig_camera(const std::filesystem::path& file, const std::string& name) {
  const auto cams = load_rig_cameras(file);
  const auto it = cams.find(name);
  if (it != cams.end()) return it->second;
  std::string have;
  for (const auto& [n, c] : cams) have += (have.empty() ? "" : ", ") + n;
  throw Error(file.string() + ": no [camera." + name + "] (set `camera` to one of: " + have + ")");
}

std::shared_ptr<const CameraModel> load_opencv_calibration(const std::filesystem::path& file) {
  cv::FileStorage fs;
  try {
    fs.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw Error("cannot read calibration '" + file.string() + "': " + e.what());
  }
  if (!fs.isOpened()) throw Error("cannot open calibration '" + file.string() + "'");
  auto first = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (!fs[k].empty()) return fs[k];
    return cv::FileNode();
  };
  cv::Mat K, D;
  const cv::FileNode kn = first({"camera_matrix", "K-matrix", "K"});
  if (kn.empty()) throw Error(file.string() + ": no camera_matrix (or K-matrix)");
  if (kn.isSeq()) {  // JSON nested lists [[fx,0,cx],[0,fy,cy],[0,0,1]]
    K = cv::Mat::zeros(3, 3, CV_64F);
    int r = 0;
    for (const auto& row : kn) {
      int c = 0;
      for (const auto& v : row) K.at<double>(r, c++) = static_cast<double>(v);
      ++r;
    }
  } else {
    kn >> K;
  }
  const cv::FileNode dn = first({"distortion_coefficients", "distCoeff", "D"});
  std::vector<double> d;
  if (!dn.empty()) {
    if (dn.isSeq()) {
      for (const auto& v : dn) d.push_back(static_cast<double>(v));
    } else {
      dn >> D;
      D.convertTo(D, CV_64F);
      d.assign(D.begin<double>(), D.end<double>());
    }
  }
  int w = 0, h = 0;
  if (!fs["image_width"].empty()) {
    fs["image_width"] >> w;
    fs["image_height"] >> h;
  } else if (!fs["resolution"].empty()) {
    std::vector<int> res;
    for (const auto& v : fs["resolution"]) res.push_back(static_cast<int>(v));
    if (res.size() == 2) w = res[0], h = res[1];
  }
  if (w <= 0 || h <= 0) throw Error(file.string() + ": no image_width/image_height (or resolution)");
  std::string dm;
  if (!fs["distortion_model"].empty()) fs["distortion_model"] >> dm;
  const bool fisheye = dm == "fisheye" || dm == "equidistant";
  K.convertTo(K, CV_64F);
  try {
    return make_camera(fisheye ? "fisheye" : "pinhole", w, h, K.at<double>(0, 0), K.at<double>(1, 1),
                       K.at<double>(0, 2), K.at<double>(1, 2), d);
  } catch (const Error& e) {
    throw Error(file.string() + ": " + e.what());
  }
}

std::shared_ptr<const CameraModel> camera_from_exif(const ExifOptics& e, int width, int height) {
  if (width <= 0 || height <= 0) throw Error("camera_from_exif: image size unknown");
  double f_px = 0;
  if (e.focal_mm && e.focal_plane_x_res && *e.focal_plane_x_res > 0) {
    const int unit = e.focal_plane_unit.value_or(2);
    const double mm_per_unit = unit == 3 ? 10.0 : unit == 4 ? 1.0 : 25.4;
    const double native_w = e.native_width.value_or(width);
    f_px = *e.focal_mm * (*e.focal_plane_x_res / mm_per_unit) * (double(width) / native_w);
  } else if (e.focal_mm && e.sensor_width_mm && *e.sensor_width_mm > 0) {
    f_px = *e.focal_mm / *e.sensor_width_mm * width;
  } else if (e.focal_35mm && *e.focal_35mm > 0) {
    // 35 mm equivalent: the long side of the frame maps to 36 mm.
    f_px = *e.focal_35mm / 36.0 * std::max(width, height);
  } else {
    throw Error("EXIF has no focal length with a pixel pitch, sensor width or 35 mm equivalent; give the "
                "intrinsics in a rig file");
  }
  return PinholeCamera::make(width, height, f_px, f_px, (width - 1) / 2.0, (height - 1) / 2.0);
}

std::shared_ptr<const CameraModel> camera_for_frames(const std::shared_ptr<const CameraModel>& camera, cv::Size size,
                                                     const std::string& what) {
  const double s = double(size.width) / camera->width();
  if (std::abs(s - 1) < 1e-9 && size.height == camera->height()) return camera;
  if (std::abs(double(size.height) / camera->height() - s) > 0.01)
    throw Error(what + ": frames are " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                ", not a scaled " + std::to_string(camera->width()) + "x" + std::to_string(camera->height()) +
                " of the camera (another aspect ratio: a cropped image or another camera)");
  // scaled() keeps every parameter of the model (a fisheye's field); its size is rounded, so a
  // frame a pixel off the exact aspect gets the same intrinsics at the frame's own size.
  auto scaled = camera->scaled(s);
  if (scaled->width() == size.width && scaled->height() == size.height) return scaled;
  return make_camera(camera->model(), size.width, size.height, scaled->fx(), scaled->fy(), scaled->cx(), scaled->cy(),
                     camera->distortion());
}

cv::Mat ray_cone_mask(const CameraModel& camera, double max_angle_deg) {
  cv::Mat mask(camera.height(), camera.width(), CV_8U);
  const double min_cos = std::cos(max_angle_deg * M_PI / 180);
  for (int y = 0; y < mask.rows; ++y) {
    auto* row = mask.ptr<unsigned char>(y);
    for (int x = 0; x < mask.cols; ++x) row[x] = camera.unproject({double(x), double(y)}).z() >= min_cos ? 255 : 0;
  }
  return mask;
}

}  // namespace skyfix
