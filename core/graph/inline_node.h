// Stages: a node type with its parameters, written on one line as a GStreamer element is,
// and run in-process outside a graph (InlineNode). A map build runs its feature extractor this
// way, and so does a bench cell, so that any plugin's node type can take that place.
//
//   StageSpec s = StageSpec::parse("sift n_features=1000 rootsift=true");
//   InlineNode n(NodeRegistry::global(), s);          // validated like a [[node]]
//   auto out = n.process(t, {Packet::make(t, image)});  // what it emitted, per output port
//
// Stage text: the type, then key=value pairs separated by spaces; a value is TOML ("3", "0.5",
// "true", "[1, 2]", "\"text\"") or, when that does not parse, a bare string. In a TOML file a
// list of stages may hold inline tables instead: { type = "sift", n_features = 1000 }.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/graph/node.h"
#include "skyfix/core/graph/registry.h"

namespace skyfix {

struct StageSpec {
  std::string type;
  ParamMap params;  // as written (checked by InlineNode, or check_stage)

  // Throws ConfigError (located at `where`) for text without a type or a pair without '='.
  static StageSpec parse(const std::string& text, const SourceLocation& where = {});
  // "type k=v k=v", keys sorted: the canonical text of what was written.
  std::string str() const;
};

// Every parameter of `contract` with its value in `params`, or its default: "k=v k=v",
// sorted. `only_meaningful` leaves out the interchangeable ones (ParamSpec::interchangeable).
std::string resolved_params(const NodeContract& contract, const ParamMap& params, bool only_meaningful = false);

// Checks a stage against the registry like a [[node]] of a config (unknown type with
// did-you-mean, unknown or bad parameters, the type's own cross-field check). `what` names it
// in messages ("bench feature stage"). Returns the registry entry, nullptr with diagnostics.
const NodeRegistry::Entry* check_stage(const NodeRegistry& registry, StageSpec& stage, const std::string& what,
                                       const SourceLocation& where, Diagnostics& diagnostics);

// check_stage that throws ConfigError with the diagnostics instead.
const NodeRegistry::Entry& require_stage(const NodeRegistry& registry, StageSpec& stage, const std::string& what,
                                         const SourceLocation& where);

// Throws ConfigError: "`what`: node type 'T' does not fit `role`: it takes <ports> and emits
// <ports>; `needs`", for a stage whose contract is not the one its place needs.
[[noreturn]] void stage_does_not_fit(const std::string& what, const StageSpec& stage, const NodeContract& contract,
                                     const SourceLocation& where, const std::string& role, const std::string& needs);

class InlineNode {
 public:
  // Throws ConfigError with every problem of the stage. `name` is the node's name in messages.
  InlineNode(const NodeRegistry& registry, StageSpec stage, std::string name = "", std::filesystem::path base_dir = {});

  const NodeContract& contract() const { return entry_->type.contract; }
  const StageSpec& stage() const { return stage_; }
  void open() { node_->open(); }
  // One process() call at `t` with a packet per input port (an empty Packet: none on that
  // port); returns the packets emitted, per output port. Node errors propagate.
  std::vector<std::vector<Packet>> process(Timestamp t, std::vector<Packet> inputs, std::size_t trigger_port = 0);

 private:
  StageSpec stage_;
  const NodeRegistry::Entry* entry_ = nullptr;
  std::unique_ptr<Node> node_;
  std::vector<Packet> slots_;
};

}  // namespace skyfix
