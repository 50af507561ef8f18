// A plugin written outside the skyfix tree: multiplies a scalar stream by a factor.
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/plugin/plugin_abi.h"

namespace {

class Scale final : public skyfix::Node {
 public:
  struct Options {
    double factor = 2;
    static void declare(skyfix::Schema<Options>& s) {
      s.param("factor", &Options::factor).range(-1e6, 1e6).doc("multiplier");
    }
  };
  static constexpr const char* kType = "scale";
  static void declare(skyfix::ContractBuilder& c) {
    c.doc("multiplies a scalar by a factor")
        .input<skyfix::msg::Scalar>("in", skyfix::InputPolicy::kAny, "values")
        .output<skyfix::msg::Scalar>("out", "values times factor");
  }
  Scale(const Options& o, const skyfix::NodeContext&) : factor_(o.factor) {}
  void process(const skyfix::InputSet& in, skyfix::Outputs& out) override {
    out.emit("out", in.timestamp(), skyfix::msg::Scalar{in.get<skyfix::msg::Scalar>(0).value * factor_});
  }

 private:
  double factor_;
};

}  // namespace

SKYFIX_PLUGIN(scale, "1.0.0", "MIT", "an out-of-tree example plugin", skyfix::make_node_type<Scale>())
