#include "skyfix/estimators/features/feature_stage.h"

#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/vision.h"

namespace skyfix {

FeatureStage::FeatureStage(const NodeRegistry& registry, StageSpec stage, const std::string& what,
                           const SourceLocation& where)
    : registry_(&registry), spec_(std::move(stage)) {
  entry_ = &require_stage(registry, spec_, what, where);
  const NodeContract& c = entry_->type.contract;
  const MessageType* image = message_type<msg::Image>();
  const MessageType* features = message_type<msg::Features>();
  int in = -1, out = -1;
  bool others_optional = true;
  for (std::size_t i = 0; i < c.inputs.size(); ++i) {
    const auto& p = c.inputs[i];
    if (in < 0 && (p.type == image || p.type == nullptr) && is_trigger(p.policy)) in = static_cast<int>(i);
    else others_optional &= p.optional;
  }
  for (std::size_t o = 0; o < c.outputs.size(); ++o)
    if (out < 0 && c.outputs[o].type == features) out = static_cast<int>(o);
  if (in < 0 || out < 0 || !others_optional)
    stage_does_not_fit(what, spec_, c, where, "a feature stage",
                       "a feature stage takes an Image (the only required input) and emits Features");
  image_port_ = static_cast<std::size_t>(in);
  features_port_ = static_cast<std::size_t>(out);
}

std::string FeatureStage::params() const { return resolved_params(entry_->type.contract, spec_.params); }
std::string FeatureStage::descriptor_params() const { return resolved_params(entry_->type.contract, spec_.params, true); }

bool FeatureStage::has_param(const std::string& name) const {
  for (const auto& p : entry_->type.contract.params)
    if (p.name == name) return true;
  return false;
}

FeatureStage FeatureStage::with(const std::string& name, ParamValue value) const {
  if (!has_param(name)) return *this;
  StageSpec s = spec_;
  s.params[name] = ConfiguredParam{std::move(value), {}, {}};
  return FeatureStage(*registry_, std::move(s));
}

ImageFeaturesFn FeatureStage::make_extractor() const {
  auto node = std::make_shared<InlineNode>(*registry_, spec_);
  const std::size_t in = image_port_, out = features_port_, n_in = entry_->type.contract.inputs.size();
  const std::string type = spec_.type;
  return [node, in, out, n_in, type](const cv::Mat& pixels, const cv::Mat& mask) {
    msg::Image img;
    img.pixels = pixels;
    img.mask = mask;
    std::vector<Packet> inputs(n_in);
    inputs[in] = Packet::make(0, std::move(img));
    auto emitted = node->process(0, std::move(inputs), in);
    if (emitted[out].empty()) throw Error("feature stage '" + type + "' emitted no Features for an image");
    msg::Features f = emitted[out].front().get<msg::Features>();
    f.image = msg::Image{};  // the pixels stay with their owner
    if (f.extractor.empty()) f.extractor = type;
    if (f.image_size.empty()) f.image_size = pixels.size();
    drop_masked(f, mask);
    return f;
  };
}

}  // namespace skyfix
