// cage_sim: the ground stereo tracker's simulated cage (sensors/sim/cage.h, cage_render.h): a
// drone flying inside a motion-capture cage over upward-looking ground cameras. It emits each
// camera's rendered frames, the geometric detections (the true projection with noise), and the
// motion-capture truth.

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/cage_render.h"

namespace skyfix::sim {
namespace {

constexpr int kMaxCameras = 4;

class CageSimNode final : public Node {
 public:
  struct Options {
    std::filesystem::path rig;
    std::vector<std::string> cameras;
    std::vector<double> size_m = {3, 3, 2};
    double duration_s = 60, camera_hz = 30, mocap_hz = 120;
    std::vector<double> phase_s = {0, 0.0137};
    double jitter_s = 0.001, noise_px = 1;
    std::vector<double> occlusions;
    bool render = true;
    double light_drift = 0.05, image_noise = 2, cloud_cover = 0.35, drone_radius_m = 0.12;
    int seed = 1;
    static void declare(Schema<Options>& s) {
      s.param("rig", &Options::rig).reads_file()
          .doc(
              "rig file with the cameras and where they stand ([camera.NAME] with centre_m, q_world_camera; "
              "configs/rigs/cage.toml); \"\": the seed's two fisheye cameras 0.72 m apart (the same as that file)");
      s.param("cameras", &Options::cameras)
          .doc("which cameras of the rig, in output order (cam0, cam1, ...); empty: every posed camera, by name");
      s.param("size_m", &Options::size_m).doc("the cage: [x, y, z] metres; the drone keeps 0.3 m from its walls");
      s.param("duration_s", &Options::duration_s).range(0.1, 36000).unit("s").doc("length of the flight");
      s.param("camera_hz", &Options::camera_hz).range(0.1, 1000).unit("Hz").doc("frame rate of every camera without its own `fps` in the rig file");
      s.param("mocap_hz", &Options::mocap_hz).range(0.1, 10000).unit("Hz").doc("rate of the motion-capture truth");
      s.param("phase_s", &Options::phase_s)
          .doc(
              "per camera: how much earlier than the first camera's it exposes (free-running cameras are not "
              "triggered together); missing entries 0");
      s.param("jitter_s", &Options::jitter_s).range(0, 1).unit("s").doc("1-sigma jitter of each exposure time");
      s.param("noise_px", &Options::noise_px)
          .range(0, 100)
          .unit("px")
          .doc("1-sigma noise of the geometric detections (det0..det3), per axis");
      s.param("occlusions", &Options::occlusions)
          .doc("[camera, start_s, end_s, ...]: the drone hidden from a camera (index into cameras) for a span");
      s.param("render", &Options::render).doc("render the images (cam0..cam3); false: geometric detections only");
      s.param("light_drift", &Options::light_drift).range(0, 0.5).doc("slow change of the light, relative");
      s.param("image_noise", &Options::image_noise).range(0, 50).doc("1-sigma pixel noise, gray levels");
      s.param("cloud_cover", &Options::cloud_cover).range(0, 1).doc("fraction of the sky under cloud");
      s.param("drone_radius_m", &Options::drone_radius_m).range(0.01, 1).unit("m").doc("size of the drone");
      s.param("seed", &Options::seed).min(0).doc("the flight path, the noise and the clouds");
    }
    void validate(std::vector<std::string>& problems) const {
      if (size_m.size() != 3 || std::any_of(size_m.begin(), size_m.end(), [](double v) { return !(v > 0.8); }))
        problems.push_back("size_m must be [x, y, z], each above 0.8 m (the drone keeps 0.3 m from the walls)");
      if (occlusions.size() % 3 != 0) problems.push_back("occlusions must be triples [camera, start_s, end_s, ...]");
      for (std::size_t k = 0; k + 2 < occlusions.size(); k += 3)
        if (occlusions[k] < 0 || occlusions[k] >= kMaxCameras || occlusions[k + 2] <= occlusions[k + 1])
          problems.push_back("occlusion " + std::to_string(k / 3 + 1) +
                             ": [camera index 0-3, start_s, end_s > start_s]");
    }
  };
  static constexpr const char* kType = "cage_sim";
  static void declare(ContractBuilder& c) {
    c.doc("a simulated drone in a motion-capture cage over upward-looking ground cameras: frames, detections, truth")
        .description(
            "The ground stereo tracker paper's cage (sensors/sim/cage.h): the drone flies a smooth random path inside the cage; each "
            "camera exposes at camera_hz on its own phase with jitter, and every packet is stamped with its true "
            "exposure time (a host clock), so the cameras' frames are not simultaneous. Images "
            "(sensors/sim/cage_render.h): sky, clouds, the structure overhead, the drone as a dark sphere; gray, "
            "8-bit. Detections: the true projection of the drone's centre with noise_px, a detector's ideal. "
            "Occluded frames carry no drone and no detection.")
        .output<msg::Image>("cam0", "the first camera's frames (render = true)")
        .output<msg::Image>("cam1", "the second camera's frames")
        .output<msg::Image>("cam2", "the third camera's frames (a rig with three or more cameras)")
        .output<msg::Image>("cam3", "the fourth camera's frames")
        .output<msg::Detection2D>("det0", "the first camera's geometric detection (none when hidden or out of view)")
        .output<msg::Detection2D>("det1", "the second camera's")
        .output<msg::Detection2D>("det2", "the third camera's")
        .output<msg::Detection2D>("det3", "the fourth camera's")
        .output<msg::Track3D>("truth", "the motion-capture position (method \"truth\") at mocap_hz, world frame");
  }

  CageSimNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}

  void open() override {
    CageOptions c;
    c.size_m = Eigen::Vector3d(o_.size_m[0], o_.size_m[1], o_.size_m[2]);
    c.duration_s = o_.duration_s, c.camera_hz = o_.camera_hz, c.mocap_hz = o_.mocap_hz;
    c.clock_offset_s = o_.phase_s, c.jitter_s = o_.jitter_s, c.noise_px = o_.noise_px;
    c.seed = static_cast<unsigned>(o_.seed);
    for (std::size_t k = 0; k + 2 < o_.occlusions.size(); k += 3)
      c.occlusions.push_back({static_cast<int>(o_.occlusions[k]), o_.occlusions[k + 1], o_.occlusions[k + 2]});
    std::vector<CageCamera> cams;
    if (!o_.rig.empty())
      for (const auto& p : load_posed_cameras(o_.rig, o_.cameras)) {
        cams.push_back({p.model, p.pose.centre, p.pose.q_world_camera});
        names_.push_back(p.name);
        c.rates_hz.push_back(p.fps);  // 0: camera_hz
      }
    if (cams.size() > kMaxCameras)
      throw Error(o_.rig.string() + ": " + std::to_string(cams.size()) + " cameras; cage_sim has outputs for " +
                  std::to_string(kMaxCameras) + " (name them in `cameras`)");
    sim_ = simulate_cage(c, cams);
    if (names_.empty())
      for (std::size_t k = 0; k < sim_.cameras.size(); ++k) names_.push_back("cam" + std::to_string(k));
    CageSceneOptions scene;
    scene.light_drift = o_.light_drift, scene.noise_level = o_.image_noise, scene.cloud_cover = o_.cloud_cover;
    scene.drone_radius_m = o_.drone_radius_m, scene.seed = static_cast<unsigned>(o_.seed) + 6;
    scene.structure_height_m = c.size_m.z() + 0.4;
    scene.structure_half_m = 0.5 * std::max(c.size_m.x(), c.size_m.y()) + 0.2;
    if (o_.render)
      for (std::size_t k = 0; k < sim_.cameras.size(); ++k)
        renderers_.push_back(std::make_unique<CageRenderer>(sim_, static_cast<int>(k), scene));
    frame_no_.assign(sim_.cameras.size(), 0);
    SKYFIX_LOG_INFO("{}: {} cameras, {:.0f} s at {} Hz, truth at {} Hz{}", name_, sim_.cameras.size(), o_.duration_s,
                    o_.camera_hz, o_.mocap_hz, o_.render ? ", rendering" : "");
  }

  bool produce(Outputs& out) override {
    // Skip the frames exposed before the start (a camera whose phase puts its first frame there).
    while (f_ < sim_.frames.size() && sim_.frames[f_].true_t_s < 0) ++frame_no_[sim_.frames[f_++].camera];
    const bool frames_left = f_ < sim_.frames.size(), mocap_left = m_ < sim_.mocap_t.size();
    if (!frames_left && !mocap_left) return false;
    const Timestamp tf = frames_left ? seconds_to_ns(sim_.frames[f_].true_t_s) : kTimestampDone;
    const Timestamp tm = mocap_left ? seconds_to_ns(sim_.mocap_t[m_]) : kTimestampDone;
    const Timestamp t = std::min(tf, tm);
    while (f_ < sim_.frames.size() && seconds_to_ns(sim_.frames[f_].true_t_s) == t)
      emit_frame(sim_.frames[f_++], t, out);
    if (tm == t) {
      msg::Track3D truth;
      truth.position_m = sim_.mocap_p[m_++];
      truth.covariance.setZero();
      truth.method = "truth";
      out.emit("truth", t, truth);
    }
    return f_ < sim_.frames.size() || m_ < sim_.mocap_t.size();
  }

 private:
  void emit_frame(const CageFrame& f, Timestamp t, Outputs& out) {
    const auto c = static_cast<std::size_t>(f.camera);
    const std::int64_t frame = frame_no_[c]++;
    const std::string port = std::to_string(c);
    if (o_.render) {
      msg::Image img;
      img.pixels = renderers_[c]->render(f);
      img.camera_id = names_[c];
      img.source = name_ + ":" + names_[c] + ":" + std::to_string(frame);
      img.focal_px = sim_.cameras[c].model->fx();
      out.emit("cam" + port, t, std::move(img));
    }
    if (std::isfinite(f.pixel.x())) {
      msg::Detection2D d;
      d.camera_id = names_[c];
      d.frame = frame;
      d.x_px = f.pixel.x(), d.y_px = f.pixel.y();
      d.score = 1;
      out.emit("det" + port, t, d);
    }
  }

  Options o_;
  std::string name_;
  CageSim sim_;
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<CageRenderer>> renderers_;
  std::vector<std::int64_t> frame_no_;
  std::size_t f_ = 0, m_ = 0;
};

}  // namespace

NodeType cage_sim_type() { return make_node_type<CageSimNode>(); }

}  // namespace skyfix::sim
