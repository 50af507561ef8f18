// ground_scale: brings each frame to the map's ground resolution before feature extraction.
// A thin adapter over estimators/localization/ground_scale.h.
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/localization/ground_scale.h"
#include "skyfix/plugins/map_localization/map_localization_nodes.h"

namespace skyfix::map_localization {
namespace {

class GroundScaleNode final : public Node {
 public:
  struct Options : GroundScaleOptions {
    std::filesystem::path map;
    double focal_px = 0;
    double height_m = 0;
    double height_offset_m = 0;
    static void declare(Schema<Options>& s) {
      s.param("map", &Options::map).reads()
          .doc("the map the frames are localized on (tile database, GeoTIFF or map_metadata.txt): its ground "
               "resolution is the target; give map_gsd_m instead to skip reading it");
      s.template param<double>("map_gsd_m", &Options::map_gsd_m)
          .range(0, 1e4)
          .unit("m")
          .doc("the map's ground resolution, metres per pixel (0: read from `map`)");
      s.param("focal_px", &Options::focal_px)
          .range(0, 1e6)
          .unit("px")
          .doc("focal length of the incoming frames' pixels (0: the frame's own, from EXIF or the rig)");
      s.param("height_m", &Options::height_m)
          .range(0, 1e5)
          .unit("m")
          .doc("height above ground when the `height` input has none (0: unknown)");
      s.param("height_offset_m", &Options::height_offset_m)
          .range(-1e4, 1e4)
          .unit("m")
          .doc("added to the `height` input: take-off above the ground seen (barometric height is above take-off)");
      GroundScaleOptions::declare_fields(s);
    }
    void validate(std::vector<std::string>& problems) const {
      if (map.empty() && map_gsd_m <= 0) problems.push_back("set `map` (the map's file) or `map_gsd_m`");
    }
  };
  static constexpr const char* kType = "ground_scale";
  static void declare(ContractBuilder& c) {
    c.doc("brings frames to the map's ground resolution (height / focal), or asks for an octave pyramid")
        .description("Frame ground resolution at the nadir = height / focal_px (metres per pixel). Each frame is "
                     "resized (area filter) to the map's resolution times `oversample`, never enlarged; its "
                     "focal_px and gsd_m are updated. Without a focal length or a height the frame is brought to "
                     "max_size_px and extractors are asked for pyramid_levels octave levels, which tile_matcher "
                     "searches. See estimators/localization/ground_scale.h.")
        .input<msg::Image>("image", InputPolicy::kAny, "frames (focal_px from EXIF or a rig, or the focal_px parameter)")
        .input<msg::BaroSample>("height", InputPolicy::kLatest,
                                "height above ground (image_folder.height from XMP, or a barometer)", true)
        .output<msg::Image>("image", "the frame at the map's ground resolution (or the pyramid request), same timestamp");
  }

  GroundScaleNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}

  void open() override {
    if (o_.map_gsd_m <= 0) {
      if (!std::filesystem::exists(o_.map))
        throw Error("map '" + o_.map.string() + "' does not exist; set `map` to the tile_matcher's map or give map_gsd_m");
      o_.map_gsd_m = map_ground_resolution_m(o_.map);
    }
    SKYFIX_LOG_INFO("{}: map ground resolution {:.3g} m/px", name_, o_.map_gsd_m);
  }

  void process(const InputSet& in, Outputs& out) override {
    msg::Image img = in.get<msg::Image>(0);
    double height = o_.height_m;
    if (in.has(1)) {
      const double h = in.get<msg::BaroSample>(1).altitude_m + o_.height_offset_m;
      if (std::isfinite(h) && h > 0) height = h;
    }
    const double focal = o_.focal_px > 0 ? o_.focal_px : img.focal_px;
    const GroundScale g = choose_ground_scale(img.pixels.size(), focal, height, o_);
    if (g.factor < 1) {
      cv::Mat resized;
      cv::resize(img.pixels, resized, cv::Size(), g.factor, g.factor, cv::INTER_AREA);
      img.pixels = resized;
      img.focal_px = focal * g.factor;
    } else {
      img.focal_px = focal;
    }
    img.gsd_m = g.gsd_m;
    img.scale_levels = g.scale_levels;
    const bool known = g.scale_levels == 0;
    if (!said_ || known != last_known_) {
      if (known)
        SKYFIX_LOG_INFO("{}: {}: frames scaled by {:.3g} to {}x{} px ({})", name_, img.source, g.factor, img.pixels.cols,
                     img.pixels.rows, g.reason);
      else
        SKYFIX_LOG_INFO("{}: {}: scale unknown ({}): {} octave levels from {}x{} px will be searched", name_, img.source,
                     g.reason, g.scale_levels, img.pixels.cols, img.pixels.rows);
      said_ = true;
      last_known_ = known;
    }
    out.emit(0, Packet::make(in.timestamp(), std::move(img)));
  }

 private:
  Options o_;
  std::string name_;
  bool said_ = false, last_known_ = false;
};

}  // namespace

NodeType ground_scale_type() { return make_node_type<GroundScaleNode>(); }

}  // namespace skyfix::map_localization
