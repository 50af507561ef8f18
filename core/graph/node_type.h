// NodeType: a contract plus a factory. Plugin libraries export arrays of these.
//
// A node class declares itself like this, and make_node_type<N>() does the rest:
//
//   class CsvSink final : public skyfix::Node {
//    public:
//     struct Options { std::filesystem::path path; static void declare(skyfix::Schema<Options>&); };
//     static constexpr const char* kType = "csv_sink";
//     static void declare(skyfix::ContractBuilder& c);   // doc, ports
//     CsvSink(const Options& options, const skyfix::NodeContext& context);
//     void process(const skyfix::InputSet& in, skyfix::Outputs& out) override;
//   };
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/graph/contract.h"
#include "skyfix/core/graph/node.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct NodeType {
  NodeContract contract;
  // Cross-field problems of a parameter set that already passed the per-field checks.
  std::function<std::vector<std::string>(const ParamMap&)> check;
  // Problems in the files the parameters name (Options::check_files; `skyfix validate`).
  std::function<FileProblems(const ParamMap&)> check_files;
  // Builds the node (the `configure` step). May throw skyfix::Error.
  std::function<std::unique_ptr<Node>(const ParamMap&, const NodeContext&)> create;
};

template <class N>
NodeType make_node_type() {
  using Options = typename N::Options;
  NodeType t;
  t.contract.type = N::kType;
  ContractBuilder builder(t.contract);
  N::declare(builder);
  t.contract.params = Schema<Options>::get().specs();
  t.check = [](const ParamMap& values) { return validate_options(Schema<Options>::get().bind(values)); };
  t.check_files = [](const ParamMap& values) { return check_option_files(Schema<Options>::get().bind(values)); };
  t.create = [](const ParamMap& values, const NodeContext& ctx) -> std::unique_ptr<Node> {
    return std::make_unique<N>(Schema<Options>::get().bind(values), ctx);
  };
  return t;
}

}  // namespace skyfix
