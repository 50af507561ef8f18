// Node contracts: what a node type consumes, produces and accepts as parameters.
//
// A contract is static: graphs are validated from contracts alone, before any node exists.
//
// Input policies decide when a node runs and what it sees (see docs/architecture.md):
//   any          every packet on this port triggers process(), alone, in timestamp order.
//   sync         process() runs once per timestamp at which *every* connected sync input has
//                a packet; a timestamp missing on one of them is dropped (counted).
//   latest       not a trigger: the newest packet at or before the trigger's timestamp.
//   interpolate  not a trigger: the value at the trigger's timestamp, interpolated between
//                the samples either side (the port's type must be interpolable). The engine
//                waits for the sample after the trigger, or for the stream to end.
//   feedback     not a trigger and not in InputSet: the port closes a loop (a follower's
//                setpoints back into the vehicle that feeds its camera). The config lists it
//                in the node's back_edges; each packet is handed to Node::feedback() before
//                the node's next step (its next produce() or process() call), in arrival order,
//                and never holds the node back: the port has no bound. A node whose inputs are
//                all feedback ports is a source. See docs/architecture.md, "Feedback edges".
// latest and interpolate slots may be empty (no sample yet): check InputSet::has().
//
// Lossless inputs (`.lossless()` after declaring the input): the realtime executor never drops
// from this queue when it is full; it may grow past queue_size (its high-water mark is in
// --stats). For relative measurements (odometry displacements, frame-to-frame matches), where
// a lost packet is a lost piece of the trajectory, not a late sample.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/msg/message.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

enum class InputPolicy { kAny, kSync, kLatest, kInterpolate, kFeedback };
const char* to_string(InputPolicy p);
inline bool is_trigger(InputPolicy p) { return p == InputPolicy::kAny || p == InputPolicy::kSync; }

struct PortSpec {
  std::string name;
  const MessageType* type = nullptr;  // nullptr: any message type
  std::string same_as;                // outputs only: carries the type connected to this input
  std::string type_param;             // outputs only: carries the message type named by this string parameter
  InputPolicy policy = InputPolicy::kAny;
  bool optional = false;              // inputs only: may be left unconnected
  std::string doc;
  bool lossless = false;              // inputs only: never dropped by the realtime executor (see above)

  std::string type_str() const;       // "Image", "any", "same as input 'in'"
};

struct NodeContract {
  std::string type;         // the name used in configs: "sift", "csv_sink"
  std::string doc;          // one line
  std::string description;  // longer prose (optional)
  std::vector<PortSpec> inputs, outputs;
  std::vector<ParamSpec> params;
  // A run monitor (the `health` node type): no inputs and no code of its own; the executor
  // emits its reports on its one output (docs/architecture.md, "Health and the watchdog").
  bool monitor = false;
  // A recorder (the `mcap_sink` node type): no ports; the executor hands it the packets other
  // nodes emit, on the ports it chooses (Node::record_port, Node::record), and closes it after
  // every other node. See docs/architecture.md, "Recorders".
  bool recorder = false;

  // No input but feedback ports: it runs by produce(), not by its inputs. Not a recorder.
  bool is_source() const;
  int input_index(std::string_view name) const;   // -1 when absent
  int output_index(std::string_view name) const;  // -1 when absent
  std::vector<std::string> input_names() const;
  std::vector<std::string> output_names() const;
  std::vector<std::string> param_names() const;
};

// Fluent construction of a contract inside a node's static declare():
//   c.doc("writes packets as CSV rows").input_any("in", InputPolicy::kAny, "what to write");
class ContractBuilder {
 public:
  explicit ContractBuilder(NodeContract& c) : c_(c) {}
  ContractBuilder& doc(std::string d) { c_.doc = std::move(d); return *this; }
  ContractBuilder& description(std::string d) { c_.description = std::move(d); return *this; }

  template <class T>
  ContractBuilder& input(std::string name, InputPolicy policy, std::string doc, bool optional = false) {
    return add_input(std::move(name), message_type<T>(), policy, std::move(doc), optional);
  }
  ContractBuilder& input_any(std::string name, InputPolicy policy, std::string doc, bool optional = false) {
    return add_input(std::move(name), nullptr, policy, std::move(doc), optional);
  }
  template <class T>
  ContractBuilder& output(std::string name, std::string doc) {
    c_.outputs.push_back({std::move(name), message_type<T>(), "", "", InputPolicy::kAny, false, std::move(doc)});
    return *this;
  }
  ContractBuilder& output_same_as(std::string name, std::string input, std::string doc) {
    c_.outputs.push_back({std::move(name), nullptr, std::move(input), "", InputPolicy::kAny, false, std::move(doc)});
    return *this;
  }
  // An output whose message type is named by a string parameter (e.g. a link's `message`).
  ContractBuilder& output_typed_by(std::string name, std::string param, std::string doc) {
    c_.outputs.push_back({std::move(name), nullptr, "", std::move(param), InputPolicy::kAny, false, std::move(doc)});
    return *this;
  }
  // Marks the input declared last as lossless (see above).
  ContractBuilder& lossless();
  // Marks the type as a run monitor (see NodeContract::monitor).
  ContractBuilder& monitor() { c_.monitor = true; return *this; }
  // Marks the type as a recorder (see NodeContract::recorder).
  ContractBuilder& recorder() { c_.recorder = true; return *this; }

 private:
  ContractBuilder& add_input(std::string name, const MessageType* t, InputPolicy p, std::string doc, bool opt) {
    c_.inputs.push_back({std::move(name), t, "", "", p, opt, std::move(doc)});
    return *this;
  }
  NodeContract& c_;
};

}  // namespace skyfix
