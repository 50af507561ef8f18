// --trace: the run's node calls as a Chrome trace (chrome://tracing, Perfetto): one thread per
// node, one complete event per call.
#include <fmt/format.h>

#include <fstream>

#include "skyfix/core/graph/runtime.h"

namespace skyfix::detail {

void write_chrome_trace(const std::string& path, const std::vector<RtNode>& nodes,
                        const std::vector<TraceEvent>& events) {
  std::ofstream f(path);
  if (!f) throw Error("cannot write trace file '" + path + "'");
  f << "{\"traceEvents\":[\n";
  bool first = true;
  for (const auto& n : nodes) {
    f << (first ? "" : ",\n")
      << fmt::format(R"({{"name":"thread_name","ph":"M","pid":1,"tid":{},"args":{{"name":"{}"}}}})", n.index,
                     n.info->spec.name);
    first = false;
  }
  for (const auto& e : events) {
    const auto& n = nodes[e.node];
    f << ",\n"
      << fmt::format(R"({{"name":"{}","cat":"{}","ph":"X","pid":1,"tid":{},"ts":{:.3f},"dur":{:.3f},"args":{{"thread":{}}}}})",
                     n.info->spec.name, n.info->spec.type, e.node, double(e.start_ns) * 1e-3,
                     double(e.dur_ns) * 1e-3, e.thread);
  }
  f << "\n],\"displayTimeUnit\":\"ms\"}\n";
}

}  // namespace skyfix::detail
