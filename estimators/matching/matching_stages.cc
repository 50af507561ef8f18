#include "skyfix/estimators/matching/matching_stages.h"

#include <memory>

namespace skyfix {

MatcherStage::MatcherStage(const NodeRegistry& registry, StageSpec stage, const std::string& what,
                           const SourceLocation& where)
    : registry_(&registry), spec_(std::move(stage)) {
  const NodeContract& c = require_stage(registry, spec_, what, where).type.contract;
  const MessageType* features = message_type<msg::Features>();
  std::vector<std::size_t> in;
  for (std::size_t i = 0; i < c.inputs.size(); ++i)
    if (c.inputs[i].type == features) in.push_back(i);
  int out = -1;
  for (std::size_t o = 0; o < c.outputs.size(); ++o)
    if (out < 0 && c.outputs[o].type == message_type<msg::Matches>()) out = static_cast<int>(o);
  if (in.size() != 2 || out < 0 || !is_trigger(c.inputs[in[0]].policy))
    stage_does_not_fit(what, spec_, c, where, "",
                       "a matcher stage takes two Features (the frame's, then the train's) and emits Matches");
  query_ = in[0], train_ = in[1], out_ = static_cast<std::size_t>(out), n_inputs_ = c.inputs.size();
}

MatchFn MatcherStage::make() const {
  auto node = std::make_shared<InlineNode>(*registry_, spec_);
  const std::size_t q = query_, t = train_, out = out_, n = n_inputs_;
  const std::string type = spec_.type;
  return [node, q, t, out, n, type](const msg::Features& query, const msg::Features& train) {
    std::vector<Packet> in(n);
    in[t] = Packet::make(0, train);
    in[q] = Packet::make(0, query);
    auto emitted = node->process(0, std::move(in), q);
    if (emitted[out].empty()) return std::vector<cv::DMatch>{};
    return emitted[out].front().get<msg::Matches>().matches;
  };
}

FilterStage::FilterStage(const NodeRegistry& registry, StageSpec stage, const std::string& what,
                         const SourceLocation& where)
    : registry_(&registry), spec_(std::move(stage)) {
  const NodeContract& c = require_stage(registry, spec_, what, where).type.contract;
  int in = -1, mo = -1, ho = -1;
  for (std::size_t i = 0; i < c.inputs.size(); ++i)
    if (in < 0 && c.inputs[i].type == message_type<msg::Matches>() && is_trigger(c.inputs[i].policy))
      in = static_cast<int>(i);
  for (std::size_t o = 0; o < c.outputs.size(); ++o) {
    const auto* t = c.outputs[o].type;
    if (mo < 0 && (t == message_type<msg::Matches>() || !c.outputs[o].same_as.empty())) mo = static_cast<int>(o);
    if (ho < 0 && t == message_type<msg::Homography>()) ho = static_cast<int>(o);
  }
  if (in < 0 || mo < 0 || ho < 0)
    stage_does_not_fit(what, spec_, c, where, "",
                       "a filter stage takes Matches and emits Matches (the inlier mask) and a Homography");
  in_ = static_cast<std::size_t>(in), matches_out_ = static_cast<std::size_t>(mo);
  homography_out_ = static_cast<std::size_t>(ho), n_inputs_ = c.inputs.size();
}

FilterFn FilterStage::make() const {
  auto node = std::make_shared<InlineNode>(*registry_, spec_);
  const std::size_t in = in_, mo = matches_out_, ho = homography_out_, n = n_inputs_;
  return [node, in, mo, ho, n](const msg::Features& q, const msg::Features& train, const std::vector<cv::DMatch>& m) {
    msg::Matches mm;
    mm.matches = m;
    mm.query = q;
    mm.train = train;
    std::vector<Packet> inputs(n);
    inputs[in] = Packet::make(0, std::move(mm));
    auto emitted = node->process(0, std::move(inputs), in);
    FitResult f;
    f.method_used = node->stage().type;
    f.inliers.assign(m.size(), 0);
    if (!emitted[mo].empty()) {
      const auto& mask = emitted[mo].front().get<msg::Matches>().inlier_mask;
      if (mask.size() == m.size()) f.inliers = mask;
    }
    for (auto v : f.inliers) f.n_inliers += v ? 1 : 0;
    if (!emitted[ho].empty()) {
      const auto& h = emitted[ho].front().get<msg::Homography>();
      f.ok = h.valid;
      f.H = h.H;
    }
    return f;
  };
}

}  // namespace skyfix
