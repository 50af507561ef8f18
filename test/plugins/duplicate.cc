// A library declaring a type name that the io library already declares.
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/plugin/plugin_abi.h"

namespace {
class Passthrough final : public skyfix::Node {
 public:
  using Options = skyfix::NoOptions;
  static constexpr const char* kType = "passthrough";
  static void declare(skyfix::ContractBuilder& c) {
    c.doc("duplicate of io's passthrough").input_any("in", skyfix::InputPolicy::kAny, "x").output_same_as("out", "in", "x");
  }
  Passthrough(const Options&, const skyfix::NodeContext&) {}
};
}  // namespace

SKYFIX_PLUGIN(duplicate, "0.0.1", "MIT", "declares a duplicate type", skyfix::make_node_type<Passthrough>())
