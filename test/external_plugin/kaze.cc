// A feature extractor written outside the skyfix tree: OpenCV's KAZE (Alcantarilla et al.,
// ECCV 2012) as a node type that takes an Image and emits Features. Nothing else is needed for
// `skyfix bench` to compare it with SIFT, for `skyfix db build --features kaze` to make a map
// of it, and for tile_matcher to localize frames with it.
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"

namespace {

class Kaze final : public skyfix::Node {
 public:
  struct Options {
    int n_features = 2000;
    double threshold = 0.001;
    bool extended = false;
    bool upright = false;
    static void declare(skyfix::Schema<Options>& s) {
      // Interchangeable: a map and its frames may differ in these (how many, which features).
      s.param("n_features", &Options::n_features).range(10, 100000).interchangeable().doc("strongest features kept");
      s.param("threshold", &Options::threshold).range(1e-6, 1).interchangeable().doc("detector response threshold");
      // These change what a descriptor is: a map and its frames must agree.
      s.param("extended", &Options::extended).doc("128-element descriptors instead of 64");
      s.param("upright", &Options::upright).doc("no orientation (faster; frames must be north-up)");
    }
  };
  static constexpr const char* kType = "kaze";
  static void declare(skyfix::ContractBuilder& c) {
    c.doc("KAZE features (float descriptors), an out-of-tree example")
        .input<skyfix::msg::Image>("image", skyfix::InputPolicy::kAny, "frames (gray or BGR)")
        .output<skyfix::msg::Features>("features", "keypoints and descriptors, at the frame's timestamp");
  }
  Kaze(const Options& o, const skyfix::NodeContext&)
      : o_(o), kaze_(cv::KAZE::create(o.extended, o.upright, static_cast<float>(o.threshold))) {}

  void process(const skyfix::InputSet& in, skyfix::Outputs& out) override {
    const auto& img = in.get<skyfix::msg::Image>(0);
    cv::Mat gray = img.pixels;
    if (gray.channels() == 3) cv::cvtColor(img.pixels, gray, cv::COLOR_BGR2GRAY);
    std::vector<cv::KeyPoint> kps;
    kaze_->detect(gray, kps, img.mask);
    cv::KeyPointsFilter::retainBest(kps, o_.n_features);
    skyfix::msg::Features f;
    kaze_->compute(gray, kps, f.descriptors);
    f.keypoints = std::move(kps);
    // The tag tells matchers which descriptors compare: it names what is not interchangeable.
    f.extractor = std::string("kaze") + (o_.extended ? "-128" : "") + (o_.upright ? "-upright" : "");
    f.image_size = gray.size();
    f.image = img;
    out.emit(0, skyfix::Packet::make(in.timestamp(), std::move(f)));
  }

 private:
  Options o_;
  cv::Ptr<cv::KAZE> kaze_;
};

}  // namespace

SKYFIX_PLUGIN(kaze, "1.0.0", "MIT", "KAZE features, an out-of-tree example", skyfix::make_node_type<Kaze>())
