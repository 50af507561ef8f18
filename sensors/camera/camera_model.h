// Camera models: where a point in the camera frame lands in the image, and back.
//
// Camera frame (OpenCV): x right, y down, z forward along the optical axis. Pixels: (u, v)
// with u right, v down, (0, 0) the centre of the top-left pixel.
//
//   auto cam = PinholeCamera::make(640, 480, 500, 500, 320, 240, {k1, k2, p1, p2, k3});
//   std::optional<Eigen::Vector2d> px = cam->project({1, 2, 10});
//   Eigen::Vector3d ray = cam->unproject(*px);        // unit vector, z > 0 for pinhole
//
// Models:
//   pinhole  Brown–Conrady distortion [k1, k2, p1, p2, k3] as in cv::projectPoints.
//   fisheye  Kannala–Brandt [k1, k2, k3, k4] as in cv::fisheye: theta_d = theta (1 + k1 theta^2
//            + k2 theta^4 + k3 theta^6 + k4 theta^8), r = f * theta_d. Valid beyond 90 degrees.
// unproject() inverts the distortion by Newton iteration to better than 1e-9 px. A fisheye
// pixel outside the lens's field (beyond max_theta) maps to a ray on the field's edge.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace skyfix {

class CameraModel {
 public:
  virtual ~CameraModel() = default;
  // nullopt when the point is behind the camera or outside the model's valid field.
  virtual std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_camera) const = 0;
  // A unit ray through the pixel, in the camera frame.
  virtual Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const = 0;
  // The same camera for the image resized by `s` (intrinsics scale; distortion does not).
  virtual std::shared_ptr<const CameraModel> scaled(double s) const = 0;
  virtual std::string model() const = 0;
  virtual std::vector<double> distortion() const = 0;

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  cv::Matx33d K() const { return {fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1}; }
  bool contains(const Eigen::Vector2d& px) const {
    return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < width_ - 0.5 && px.y() < height_ - 0.5;
  }

 protected:
  CameraModel(int w, int h, double fx, double fy, double cx, double cy)
      : width_(w), height_(h), fx_(fx), fy_(fy), cx_(cx), cy_(cy) {}
  int width_, height_;
  double fx_, fy_, cx_, cy_;
};

class PinholeCamera final : public CameraModel {
 public:
  using Distortion = std::array<double, 5>;  // k1, k2, p1, p2, k3
  static std::shared_ptr<const PinholeCamera> make(int w, int h, double fx, double fy, double cx, double cy,
                                                   Distortion d = {});
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p) const override;
  Eigen::Vector3d unproject(const Eigen::Vector2d& px) const override;
  std::shared_ptr<const CameraModel> scaled(double s) const override;
  std::string model() const override { return "pinhole"; }
  std::vector<double> distortion() const override { return {d_.begin(), d_.end()}; }
  // Distorts normalised coordinates (x/z, y/z).
  Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;

  PinholeCamera(int w, int h, double fx, double fy, double cx, double cy, Distortion d)
      : CameraModel(w, h, fx, fy, cx, cy), d_(d) {}

 private:
  Distortion d_;
};

class FisheyeCamera final : public CameraModel {
 public:
  using Distortion = std::array<double, 4>;  // k1..k4
  static std::shared_ptr<const FisheyeCamera> make(int w, int h, double fx, double fy, double cx, double cy,
                                                   Distortion d = {}, double max_theta_rad = 1.7);
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p) const override;
  Eigen::Vector3d unproject(const Eigen::Vector2d& px) const override;
  std::shared_ptr<const CameraModel> scaled(double s) const override;
  std::string model() const override { return "fisheye"; }
  std::vector<double> distortion() const override { return {d_.begin(), d_.end()}; }
  double theta_d(double theta) const;

  FisheyeCamera(int w, int h, double fx, double fy, double cx, double cy, Distortion d, double max_theta)
      : CameraModel(w, h, fx, fy, cx, cy), d_(d), max_theta_(max_theta) {}

 private:
  Distortion d_;
  double max_theta_;  // half field of view where the model is monotonic and trusted
};

// One camera from its parameters: model "pinhole" (distortion of 0, 4 or 5 values: k1 k2 p1 p2
// [k3]) or "fisheye" (0 or 4 values). Throws Error naming what is wrong.
std::shared_ptr<const CameraModel> make_camera(const std::string& model, int width, int height, double fx, double fy,
                                               double cx, double cy, const std::vector<double>& distortion);

// Cameras of a TOML rig file: one [camera.NAME] table each, with model, width, height, fx, fy,
// cx, cy and optional distortion. Throws Error "file:line:col: ..." on problems.
std::map<std::string, std::shared_ptr<const CameraModel>> load_rig_cameras(const std::filesystem::path& file);
// The camera `name` of a rig file. Throws Error naming the file, the camera and the ones it has.
std::shared_ptr<const CameraModel> load_rig_camera(const std::filesystem::path& file, const std::string& name);

// The mount of a downward camera: image up = vehicle forward, image right = vehicle right,
// optical axis = vehicle down. Returns q_body_camera (body FRD <- camera).
Eigen::Quaterniond downward_camera_mount();
// The camera in a gimbal head's frame (DJI XMP Gimbal{Yaw,Pitch,Roll}Degree describe the
// head: x along the optical axis, y right, z down): camera z = head x, camera x = head y,
// camera y = head z. Returns q_head_camera = [0.5, 0.5, 0.5, 0.5].
Eigen::Quaterniond gimbal_camera_mount();

// Camera mounts of a rig file: per [camera.NAME], `q_body_camera = [w, x, y, z]` (body FRD <-
// camera), or downward_camera_mount() when the key is absent. Throws Error "file:line:col: ...".
std::map<std::string, Eigen::Quaterniond> load_rig_mounts(const std::filesystem::path& file);

// Where the cameras of a rig stand in a fixed world frame (ground cameras looking up at a
// drone): per [camera.NAME], `centre_m = [x, y, z]` (metres) and `q_world_camera = [w, x, y,
// z]` (world <- camera; identity when absent: camera x, y, z along world x, y, z, so a camera
// on the floor of an x-east, y-north, z-up world looks straight up with image right = east,
// image down = north). Cameras without centre_m are left out. Throws Error "file:line:col: ...".
struct RigPose {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();
};
std::map<std::string, RigPose> load_rig_poses(const std::filesystem::path& file);

// The named cameras of a rig file with their poses, in the order given; `names` empty: every
// camera with a centre_m, by name. Throws Error naming the file, and the camera that is
// missing or has no centre_m.
struct PosedCamera {
  std::string name;
  std::shared_ptr<const CameraModel> model;
  RigPose pose;
  double fps = 0;  // the camera's optional `fps` (frames per second); 0: not given
};
std::vector<PosedCamera> load_posed_cameras(const std::filesystem::path& file,
                                            const std::vector<std::string>& names = {});

// The camera for frames of `size`: `camera` itself, or the same camera scaled when the frames
// were downscaled from its resolution (image_folder max_size_px). Throws, naming `what`, when
// `size` is not a scaling of the camera's resolution (another aspect ratio).
std::shared_ptr<const CameraModel> camera_for_frames(const std::shared_ptr<const CameraModel>& camera, cv::Size size,
                                                     const std::string& what);

// The pixels whose ray is at most max_angle_deg from the optical axis: 255 there, 0 elsewhere
// (8-bit, the camera's resolution). For a fisheye, the cone that a ground-plane method uses.
cv::Mat ray_cone_mask(const CameraModel& camera, double max_angle_deg);

// An OpenCV calibration written by cv::FileStorage (YAML, XML or JSON): camera_matrix (or
// K-matrix), distortion_coefficients (or distCoeff), image_width/image_height (or resolution
// [w, h]); distortion_model "fisheye"/"equidistant" selects the fisheye model.
std::shared_ptr<const CameraModel> load_opencv_calibration(const std::filesystem::path& file);

// Intrinsics from EXIF, for an image actually `width` x `height` pixels (it may have been
// downscaled after capture; EXIF still describes the native frame). The focal length in
// pixels comes from the first of: FocalPlaneXResolution (pixel pitch of the native frame),
// a known sensor width, or the 35 mm equivalent focal length. Principal point: the centre.
struct ExifOptics {
  std::optional<double> focal_mm, focal_35mm, focal_plane_x_res, sensor_width_mm;
  std::optional<int> focal_plane_unit;  // EXIF unit code: 2 inch, 3 cm, 4 mm
  std::optional<int> native_width, native_height;  // PixelXDimension / PixelYDimension
};
std::shared_ptr<const CameraModel> camera_from_exif(const ExifOptics& exif, int width, int height);

}  // namespace skyfix
