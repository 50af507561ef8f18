// Feature plugins: sift, orb and akaze, thin adapters over estimators/features.
#include <opencv2/imgproc.hpp>

#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/features/extractor.h"

namespace skyfix::features {
namespace {

// Parameters every extractor shares, declared once.
struct Common {
  int n_features = 2000;
  int grid_cols = 4, grid_rows = 3;
  double oversample = 2.0;
  bool mask_black_borders = true;
  int black_level = 8;
};

template <class O>
void declare_common(Schema<O>& s) {
  s.template param<int>("n_features", &O::n_features).range(10, 100000).interchangeable().doc("features kept per image");
  s.template param<int>("grid_cols", &O::grid_cols)
      .range(1, 64)
      .interchangeable()
      .doc("even spread: grid columns (1 with 1 row: off)");
  s.template param<int>("grid_rows", &O::grid_rows).range(1, 64).interchangeable().doc("even spread: grid rows");
  s.template param<double>("oversample", &O::oversample)
      .range(1, 10)
      .interchangeable()
      .doc("candidates detected per feature kept");
  s.template param<bool>("mask_black_borders", &O::mask_black_borders)
      .interchangeable()
      .doc("ignore black borders (rotated or warped queries) and features on their edge");
  s.template param<int>("black_level", &O::black_level)
      .range(0, 255)
      .interchangeable()
      .doc("pixels at or below this are border");
}

FeatureOptions to_options(const Common& c, const char* kind) {
  FeatureOptions f;
  f.kind = kind;
  f.n_features = c.n_features;
  f.grid_cols = c.grid_cols;
  f.grid_rows = c.grid_rows;
  f.oversample = c.oversample;
  f.mask_black_borders = c.mask_black_borders;
  f.black_level = c.black_level;
  return f;
}

class ExtractorNode : public Node {
 public:
  static constexpr int kMinLevelPx = 64;  // pyramid levels stop before the shorter side falls below this
  explicit ExtractorNode(const FeatureOptions& o) : ex_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    const auto& img = in.get<msg::Image>(0);
    msg::Features f = ex_.extract(img.pixels, img.mask);
    f.image = img;
    // A scale search asked for (ground_scale, scale unknown): octave levels below the frame.
    cv::Mat level = img.pixels, level_mask = img.mask;
    for (int l = 1; l < img.scale_levels && std::min(level.cols, level.rows) >= 2 * kMinLevelPx; ++l) {
      const cv::Size half((level.cols + 1) / 2, (level.rows + 1) / 2);
      cv::resize(level, level, half, 0, 0, cv::INTER_AREA);
      if (!level_mask.empty()) cv::resize(level_mask, level_mask, half, 0, 0, cv::INTER_NEAREST);
      msg::Features fl = ex_.extract(level, level_mask);
      fl.scale = double(level.cols) / img.pixels.cols;
      f.levels.push_back(std::move(fl));
    }
    out.emit(0, Packet::make(in.timestamp(), std::move(f)));
  }

 private:
  FeatureExtractor ex_;
};

void declare_ports(ContractBuilder& c, const char* doc) {
  c.doc(doc)
      .input<msg::Image>("image", InputPolicy::kAny, "frames (gray or BGR)")
      .output<msg::Features>("features", "keypoints and descriptors, at the frame's timestamp (the frame attached)");
}

class Sift final : public ExtractorNode {
 public:
  struct Options : Common {
    bool rootsift = false;
    double contrast_threshold = FeatureOptions{}.sift_contrast_threshold, edge_threshold = FeatureOptions{}.sift_edge_threshold;
    double min_contrast_threshold = FeatureOptions{}.sift_min_contrast_threshold;
    static void declare(Schema<Options>& s) {
      declare_common(s);
      s.param("rootsift", &Options::rootsift).doc("RootSIFT descriptors (L1-normalised, square-rooted)");
      s.param("contrast_threshold", &Options::contrast_threshold)
          .range(0, 1)
          .interchangeable()
          .doc("DoG contrast threshold (lower finds more features in flat imagery)");
      s.param("min_contrast_threshold", &Options::min_contrast_threshold)
          .range(0, 1)
          .interchangeable()
          .doc("a frame with fewer than a quarter of n_features is searched again at half the contrast threshold, "
               "down to this (small frames at the map's scale; the default, equal to contrast_threshold: never)");
      s.param("edge_threshold", &Options::edge_threshold).range(1, 100).interchangeable().doc("edge-response rejection");
    }
  };
  static constexpr const char* kType = "sift";
  static void declare(ContractBuilder& c) { declare_ports(c, "SIFT features (float descriptors), optionally RootSIFT"); }
  Sift(const Options& o, const NodeContext&) : ExtractorNode(make(o)) {}

 private:
  static FeatureOptions make(const Options& o) {
    FeatureOptions f = to_options(o, "sift");
    f.rootsift = o.rootsift;
    f.sift_contrast_threshold = o.contrast_threshold;
    f.sift_min_contrast_threshold = o.min_contrast_threshold;
    f.sift_edge_threshold = o.edge_threshold;
    return f;
  }
};

class Orb final : public ExtractorNode {
 public:
  struct Options : Common {
    int fast_threshold = 20;
    static void declare(Schema<Options>& s) {
      declare_common(s);
      s.param("fast_threshold", &Options::fast_threshold).range(1, 255).interchangeable().doc("FAST corner threshold");
    }
  };
  static constexpr const char* kType = "orb";
  static void declare(ContractBuilder& c) { declare_ports(c, "ORB features (binary descriptors)"); }
  Orb(const Options& o, const NodeContext&) : ExtractorNode(make(o)) {}

 private:
  static FeatureOptions make(const Options& o) {
    FeatureOptions f = to_options(o, "orb");
    f.orb_fast_threshold = o.fast_threshold;
    return f;
  }
};

class Akaze final : public ExtractorNode {
 public:
  struct Options : Common {
    double threshold = 0.001;
    static void declare(Schema<Options>& s) {
      declare_common(s);
      s.param("threshold", &Options::threshold).range(1e-6, 1).interchangeable().doc("detector response threshold");
    }
  };
  static constexpr const char* kType = "akaze";
  static void declare(ContractBuilder& c) { declare_ports(c, "AKAZE features (binary MLDB descriptors)"); }
  Akaze(const Options& o, const NodeContext&) : ExtractorNode(make(o)) {}

 private:
  static FeatureOptions make(const Options& o) {
    FeatureOptions f = to_options(o, "akaze");
    f.akaze_threshold = o.threshold;
    return f;
  }
};

}  // namespace
}  // namespace skyfix::features

SKYFIX_PLUGIN(features, "0.1.0", "MIT", "feature extractors: SIFT (RootSIFT), ORB, AKAZE",
              skyfix::make_node_type<skyfix::features::Sift>(), skyfix::make_node_type<skyfix::features::Orb>(),
              skyfix::make_node_type<skyfix::features::Akaze>())
