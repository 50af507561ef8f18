#include "skyfix/core/graph/graph.h"

#include <algorithm>
#include <map>
#include <sstream>

#include "skyfix/core/base/strings.h"

namespace skyfix {

void ExecutorOptions::declare(Schema<ExecutorOptions>& s) {
  s.param("type", &ExecutorOptions::type)
      .choices({"replay", "realtime"})
      .doc("replay: one thread, global timestamp order, deterministic (tests, benchmarks, batch work); "
           "realtime: a thread pool with bounded queues, sources paced by the wall clock");
  s.param("speed", &ExecutorOptions::speed)
      .range(0, 1000)
      .doc("realtime: sensor seconds per wall-clock second (1 = live rate); 0 = as fast as possible");
  s.param("threads", &ExecutorOptions::threads).range(1, 64).doc("realtime: worker threads for non-source nodes");
  s.param("queue_size", &ExecutorOptions::queue_size)
      .range(1, 1000000)
      .unit("packets")
      .doc("realtime: capacity of each input port's queue");
  s.param("drop_policy", &ExecutorOptions::drop_policy)
      .choices({"drop_oldest", "block"})
      .doc("realtime, when a queue is full: drop_oldest discards its oldest packet (counted per port, keeps "
           "latency low for live sensors); block makes sources wait (lossless replay of recorded data)");
  s.param("clock", &ExecutorOptions::clock)
      .choices({"run", "utc"})
      .doc("realtime: run paces sources from the run's start (the first timestamp is due at once); utc makes a "
           "batch due when the system clock reads its timestamp (nanoseconds since the Unix epoch, speed 1), so "
           "that processes on synchronized clocks (one machine, NTP, PTP) share one time base: a swarm");
  s.param("end_with", &ExecutorOptions::end_with)
      .doc("the name of a source whose end ends the run: the other sources (a live link, a device) end at their "
           "next batch and everything drains and closes as at the end of data. Empty: the run ends when every "
           "source has ended");
  s.param("on_bad_input", &ExecutorOptions::on_bad_input)
      .choices({"skip", "fail"})
      .doc("what a record that a source or sink cannot use does (an undecodable or empty image, a truncated "
           "file, a CSV row that does not parse, a NaN, a timestamp that goes backwards or repeats): skip counts "
           "it under its reason (--stats) and goes on, warning with the first few files or lines; fail ends the "
           "run naming it. A node's own on_bad_input key overrides this");
  s.param("silence_timeout_s", &ExecutorOptions::silence_timeout_s)
      .range(0, 86400)
      .unit("s")
      .doc("a source output that has emitted before and then emits nothing for this long while the run goes on "
           "(in sensor time) raises a warning, once per silence, and is counted in --stats; its consumers go on. "
           "0: off");
  s.param("watchdog_s", &ExecutorOptions::watchdog_s)
      .range(0, 86400)
      .unit("s")
      .doc("realtime: a node whose step has not finished for this long (wall clock), a ready node no worker has "
           "run for this long, or a source stuck this long producing its next batch is reported stalled: one "
           "warning per stall, counted in --stats, and flagged in the health report (a `health` node). 0: off");
}

void check_params(const std::vector<ParamSpec>& specs, ParamMap& values, const std::string& what,
                  const SourceLocation& owner_where, Diagnostics& d) {
  std::vector<std::string> names;
  for (const auto& s : specs) names.push_back(s.name);
  for (auto& entry : values) {
    const std::string& name = entry.first;  // not a structured binding: lambdas capture it (C++17)
    ConfiguredParam& p = entry.second;
    auto it = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == name; });
    if (it == specs.end()) {
      d.error(p.where, "unknown parameter '" + name + "' for " + what + did_you_mean(name, names) +
                           (names.empty() ? " (it takes no parameters)" : " (it takes: " + join(names, ", ") + ")"));
      continue;
    }
    if (auto problem = check_param_value(*it, p.value))
      d.error(p.where, "parameter '" + name + "' of " + what + ": " + *problem);
  }
  for (const auto& s : specs)
    if (!s.default_value && !values.count(s.name))
      d.error(owner_where, "missing required parameter '" + s.name + "' for " + what + " (" + s.doc + ")");
}

bool check_node_params(const NodeType& type, ParamMap& values, const std::string& what, const SourceLocation& where,
                       Diagnostics& d) {
  Diagnostics local;
  check_params(type.contract.params, values, what, where, local);
  if (!local.has_errors() && type.check)
    for (const auto& problem : type.check(values)) local.error(where, what + ": " + problem);
  for (const auto& item : local.items()) d.error(item.where, item.message);
  return !local.has_errors();
}

int Graph::find(std::string_view name) const {
  for (std::size_t i = 0; i < nodes_.size(); ++i)
    if (nodes_[i].spec.name == name) return static_cast<int>(i);
  return -1;
}

namespace {

struct Builder {
  const GraphSpec& spec;
  const NodeRegistry& registry;
  Diagnostics& d;
  std::vector<Graph::Node>& nodes;

  std::string what(const Graph::Node& n) const { return "node '" + n.spec.name + "' (" + n.spec.type + ")"; }

  void resolve_types(const std::vector<int>& order) {
    for (int i : order) {
      auto& n = nodes[i];
      if (!n.entry) continue;
      const auto& c = n.contract();
      n.output_types.assign(c.outputs.size(), nullptr);
      for (std::size_t o = 0; o < c.outputs.size(); ++o) {
        if (c.outputs[o].type) {
          n.output_types[o] = c.outputs[o].type;
        } else if (!c.outputs[o].type_param.empty()) {
          const auto it = n.spec.params.find(c.outputs[o].type_param);
          if (it != n.spec.params.end()) {
            if (const auto* name = std::get_if<std::string>(&it->second.value))
              n.output_types[o] = find_message_type(*name);
          } else {
            for (const auto& p : c.params)
              if (p.name == c.outputs[o].type_param && p.default_value)
                if (const auto* name = std::get_if<std::string>(&*p.default_value))
                  n.output_types[o] = find_message_type(*name);
          }
        } else if (!c.outputs[o].same_as.empty()) {
          const int in = c.input_index(c.outputs[o].same_as);
          if (in >= 0 && n.input_from[in].node >= 0) {
            const auto& up = nodes[n.input_from[in].node];
            if (!up.output_types.empty()) n.output_types[o] = up.output_types[n.input_from[in].port];
          }
        }
      }
    }
  }

  std::map<std::string, int> by_name;
  std::vector<std::string> node_names;

  // [executor]: only the values that passed are bound (a value of the wrong type cannot be);
  // the others are reported and their defaults stand in.
  ExecutorOptions bind_executor() {
    ParamMap ex = spec.executor;
    const auto& schema = Schema<ExecutorOptions>::get();
    const auto specs = schema.specs();
    check_params(specs, ex, "[executor]", spec.executor_where, d);
    for (auto it = ex.begin(); it != ex.end();) {
      auto s = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& p) { return p.name == it->first; });
      if (s == specs.end() || check_param_value(*s, it->second.value))
        it = ex.erase(it);
      else
        ++it;
    }
    return schema.bind(ex);
  }

  // Names, types, parameters.
  void add_nodes(const Graph::UnknownTypeMessage& unknown_type) {
    for (const auto& ns : spec.nodes) {
      auto [it, inserted] = by_name.emplace(ns.name, static_cast<int>(nodes.size()));
      if (!inserted) {
        d.error(ns.where, "duplicate node name '" + ns.name + "' (first declared at " +
                              nodes[it->second].spec.where.str() + "); node names must be unique");
        continue;
      }
      Graph::Node n;
      n.spec = ns;
      n.entry = ns.type.empty() ? nullptr : registry.find(ns.type);
      if (!n.entry && !ns.type.empty()) {
        d.error(ns.type_where,
                "node '" + ns.name + "': " +
                    (unknown_type ? unknown_type(ns.type)
                                  : "unknown node type '" + ns.type + "'" + did_you_mean(ns.type, registry.names())));
      }
      if (n.entry) {
        const auto& c = n.contract();
        check_node_params(n.entry->type, n.spec.params, "node '" + ns.name + "' (" + ns.type + ")", ns.where, d);
        n.input_from.assign(c.inputs.size(), Graph::Endpoint{});
        n.consumers.assign(c.outputs.size(), {});
      }
      nodes.push_back(std::move(n));
    }
    for (const auto& n : nodes) node_names.push_back(n.spec.name);
  }

  // Node i's inputs, back edges and the checks that need them all.
  void connect(std::size_t i) {
    auto& n = nodes[i];
    if (!n.entry) return;
    const int errors_before = d.error_count();
    for (const auto& ref : n.spec.inputs) connect_input(i, ref);
    check_back_edges(n);
    // A bad reference was reported already; "not connected" on top of it would be noise.
    check_connected(n, d.error_count() > errors_before);
  }

  void connect_input(std::size_t i, const InputRef& ref) {
    auto& n = nodes[i];
    const auto& c = n.contract();
    const int in = c.input_index(ref.port);
    if (in < 0) {
      d.error(ref.where, "node '" + n.spec.name + "' (" + n.spec.type + ") has no input port '" + ref.port + "'" +
                             did_you_mean(ref.port, c.input_names()) +
                             (c.inputs.empty() ? " (it is a source: it has no inputs)"
                                               : " (inputs: " + join(c.input_names(), ", ") + ")"));
      return;
    }
    auto up_it = by_name.find(ref.from_node);
    if (up_it == by_name.end()) {
      d.error(ref.where, "input '" + ref.port + "' of node '" + n.spec.name + "' names unknown node '" + ref.from_node +
                             "'" + did_you_mean(ref.from_node, node_names));
      return;
    }
    auto& up = nodes[up_it->second];
    if (!up.entry) return;  // its unknown type is reported already
    const auto& uc = up.contract();
    int out = -1;
    if (ref.from_port.empty()) {
      if (uc.outputs.size() == 1)
        out = 0;
      else {
        d.error(ref.where, "input '" + ref.port + "' of node '" + n.spec.name + "': node '" + up.spec.name + "' has " +
                               std::to_string(uc.outputs.size()) + " outputs; name one as \"" + up.spec.name +
                               ".PORT\" (outputs: " + join(uc.output_names(), ", ") + ")");
        return;
      }
    } else {
      out = uc.output_index(ref.from_port);
      if (out < 0) {
        d.error(ref.where, "node '" + up.spec.name + "' (" + up.spec.type + ") has no output port '" + ref.from_port +
                               "'" + did_you_mean(ref.from_port, uc.output_names()) +
                               (uc.outputs.empty() ? " (it is a sink: it has no outputs)"
                                                   : " (outputs: " + join(uc.output_names(), ", ") + ")"));
        return;
      }
    }
    if (n.input_from[in].node >= 0) {
      d.error(ref.where, "input '" + ref.port + "' of node '" + n.spec.name + "' is connected twice");
      return;
    }
    const bool back = std::any_of(n.spec.back_edges.begin(), n.spec.back_edges.end(),
                                  [&](const auto& b) { return b.first == ref.port; });
    if (c.inputs[in].policy == InputPolicy::kFeedback && !back) {
      d.error(ref.where, "input '" + ref.port + "' of node '" + n.spec.name + "' (" + n.spec.type +
                             ") is a feedback port: it closes a loop, so declare it as one: back_edges = [\"" +
                             ref.port + "\"]");
      return;
    }
    n.input_from[in] = Graph::Endpoint{up_it->second, out, back};
    up.consumers[out].push_back(Graph::Endpoint{static_cast<int>(i), in, back});
  }

  void check_back_edges(const Graph::Node& n) {
    const auto& c = n.contract();
    for (const auto& [port, where] : n.spec.back_edges) {
      const int in = c.input_index(port);
      std::vector<std::string> feedback_ports;
      for (const auto& p : c.inputs)
        if (p.policy == InputPolicy::kFeedback) feedback_ports.push_back(p.name);
      const std::string which = feedback_ports.empty()
                                    ? " (" + n.spec.type + " has no feedback port, so it cannot close a loop)"
                                    : " (its feedback ports: " + join(feedback_ports, ", ") + ")";
      if (in < 0)
        d.error(where, "back_edges of node '" + n.spec.name + "' names '" + port + "', which is not an input port" +
                           did_you_mean(port, c.input_names()) + which);
      else if (c.inputs[in].policy != InputPolicy::kFeedback)
        d.error(where, "back_edges of node '" + n.spec.name + "': input '" + port + "' (" +
                           to_string(c.inputs[in].policy) +
                           ") is not a feedback port; only a feedback port closes a loop" + which);
      else if (n.input_from[in].node < 0)
        d.error(where, "back_edges of node '" + n.spec.name + "' names '" + port +
                           "', but nothing is connected to it; add inputs = { " + port + " = \"NODE.PORT\" }");
    }
  }

  void check_connected(const Graph::Node& n, bool bad_reference) {
    const auto& c = n.contract();
    if (!n.spec.sync_tolerance_where.file.empty() && std::count_if(c.inputs.begin(), c.inputs.end(), [](const auto& p) {
                                                       return p.policy == InputPolicy::kSync;
                                                     }) < 2)
      d.error(n.spec.sync_tolerance_where, "sync_tolerance_s of node '" + n.spec.name + "': " + n.spec.type +
                                               " has fewer than two sync inputs, so there is nothing to pair");
    for (std::size_t in = 0; in < c.inputs.size() && !bad_reference; ++in)
      if (n.input_from[in].node < 0 && !c.inputs[in].optional)
        d.error(n.spec.where, "required input '" + c.inputs[in].name + "' of node '" + n.spec.name + "' (" +
                                  n.spec.type + ") is not connected; add inputs = { " + c.inputs[in].name +
                                  " = \"NODE.PORT\" } (" + c.inputs[in].doc + ")");
    if (!c.is_source() && !c.recorder) {
      // Reported only when no required trigger input is missing (that error says it already).
      bool any_trigger = false, required_trigger_missing = false;
      for (std::size_t in = 0; in < c.inputs.size(); ++in) {
        if (!is_trigger(c.inputs[in].policy)) continue;
        any_trigger |= n.input_from[in].node >= 0;
        required_trigger_missing |= n.input_from[in].node < 0 && !c.inputs[in].optional;
      }
      if (!any_trigger && !required_trigger_missing && !bad_reference)
        d.error(n.spec.where, "node '" + n.spec.name +
                                  "' has no connected triggering input (sync or any), so it "
                                  "would never run; connect one");
    }
  }

  // Kahn's algorithm; what remains lies on or behind a cycle, which is reported, and follows
  // in index order.
  std::vector<int> topological_order() {
    std::vector<int> indegree(nodes.size(), 0);
    for (const auto& n : nodes)
      for (const auto& e : n.input_from)
        if (e.node >= 0 && !e.back) ++indegree[&n - nodes.data()];
    std::vector<int> ready, order;
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (indegree[i] == 0) ready.push_back(static_cast<int>(i));
    while (!ready.empty()) {
      // Lowest index first: topological order follows the config where it can.
      auto it = std::min_element(ready.begin(), ready.end());
      const int i = *it;
      ready.erase(it);
      order.push_back(i);
      for (const auto& outs : nodes[i].consumers)
        for (const auto& e : outs)
          if (!e.back && --indegree[e.node] == 0) ready.push_back(e.node);
    }
    if (order.size() < nodes.size()) {
      // Walk upstream from a remaining node until a node repeats: that is a cycle.
      std::vector<bool> in_order(nodes.size(), false);
      for (int i : order) in_order[i] = true;
      int start = 0;
      while (in_order[start]) ++start;
      std::vector<int> path;
      std::vector<int> seen(nodes.size(), -1);
      int cur = start;
      while (seen[cur] < 0) {
        seen[cur] = static_cast<int>(path.size());
        path.push_back(cur);
        int next = -1;
        for (const auto& e : nodes[cur].input_from)
          if (e.node >= 0 && !e.back && !in_order[e.node]) {
            next = e.node;
            break;
          }
        if (next < 0) break;
        cur = next;
      }
      std::vector<std::string> names;
      if (seen[cur] >= 0)
        for (std::size_t k = seen[cur]; k < path.size(); ++k) names.push_back(nodes[path[k]].spec.name);
      std::reverse(names.begin(), names.end());
      if (!names.empty()) names.push_back(names.front());
      d.error(nodes[cur].spec.where, "cycle: " + join(names, " -> ") +
                                         "; a loop must be closed by a declared back edge: list the input that closes "
                                         "it in that node's back_edges (it must be a feedback port, delivered at the "
                                         "node's next step), or keep the state inside one node");
      for (std::size_t i = 0; i < nodes.size(); ++i)
        if (!in_order[i]) order.push_back(static_cast<int>(i));
    }
    return order;
  }

  // Types across connections (after resolve_types): mismatches and inputs that interpolate what cannot be.
  void check_types() {
    for (auto& n : nodes) {
      if (!n.entry) continue;
      const auto& c = n.contract();
      for (std::size_t in = 0; in < c.inputs.size(); ++in) {
        const auto e = n.input_from[in];
        if (e.node < 0 || nodes[e.node].output_types.empty()) continue;
        const MessageType* produced = nodes[e.node].output_types[e.port];
        const MessageType* wanted = c.inputs[in].type;
        const auto& up = nodes[e.node];
        const SourceLocation where = [&] {
          for (const auto& r : n.spec.inputs)
            if (r.port == c.inputs[in].name) return r.where;
          return n.spec.where;
        }();
        if (produced && wanted && produced != wanted)
          d.error(where, "port type mismatch: input '" + c.inputs[in].name + "' of node '" + n.spec.name + "' (" +
                             n.spec.type + ") expects " + wanted->name + ", but output '" +
                             up.contract().outputs[e.port].name + "' of node '" + up.spec.name + "' (" + up.spec.type +
                             ") produces " + produced->name);
        if (c.inputs[in].policy == InputPolicy::kInterpolate && produced && !produced->interpolate)
          d.error(where, "input '" + c.inputs[in].name + "' of node '" + n.spec.name + "' interpolates, but " +
                             produced->name + " (from '" + up.spec.name + "') cannot be interpolated");
      }
    }
  }

  void check_end_with(const std::string& e) {
    if (e.empty()) return;
    const int i = find(e);
    if (i < 0)
      d.error(spec.executor_where,
              "[executor] end_with names '" + e + "', which is not a node" + did_you_mean(e, node_names));
    else if (nodes[i].entry && !nodes[i].contract().is_source())
      d.error(spec.executor_where, "[executor] end_with names '" + e + "' (" + nodes[i].spec.type +
                                       "), which is not a source; name the source whose end should end the run");
  }

  int find(const std::string& name) const {
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].spec.name == name) return static_cast<int>(i);
    return -1;
  }
};

}  // namespace

std::unique_ptr<Graph> Graph::build(const GraphSpec& spec, const NodeRegistry& registry, Diagnostics& d,
                                    const UnknownTypeMessage& unknown_type) {
  auto g = std::make_unique<Graph>();
  g->file_ = spec.file;
  g->registry_ = &registry;
  Builder b{spec, registry, d, g->nodes_, {}, {}};
  g->executor_ = b.bind_executor();
  b.add_nodes(unknown_type);
  for (std::size_t i = 0; i < g->nodes_.size(); ++i) b.connect(i);
  g->topo_ = b.topological_order();
  // In topological order, so that "same as input" outputs resolve.
  b.resolve_types(g->topo_);
  b.check_types();
  b.check_end_with(g->executor_.end_with);
  if (d.has_errors()) return nullptr;
  return g;
}

std::string Graph::to_dot() const {
  std::ostringstream o;
  o << "digraph skyfix {\n  rankdir=LR;\n  node [shape=record, fontname=\"Helvetica\"];\n";
  for (const auto& n : nodes_) {
    o << "  \"" << n.spec.name << "\" [label=\"{" << n.spec.name << "|" << n.spec.type << "}\"];\n";
  }
  for (const auto& n : nodes_) {
    const auto& c = n.contract();
    for (std::size_t in = 0; in < n.input_from.size(); ++in) {
      const auto e = n.input_from[in];
      if (e.node < 0) continue;
      const auto& up = nodes_[e.node];
      const MessageType* t = up.output_types[e.port];
      o << "  \"" << up.spec.name << "\" -> \"" << n.spec.name << "\" [label=\"" << up.contract().outputs[e.port].name
        << " → " << c.inputs[in].name << "\\n" << (t ? t->name : std::string("any")) << " ("
        << to_string(c.inputs[in].policy) << ")\"" << (e.back ? ", style=dashed, constraint=false" : "") << "];\n";
    }
  }
  o << "}\n";
  return o.str();
}

}  // namespace skyfix
