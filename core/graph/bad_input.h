// Bad input: a record a source or sink cannot use, and what the run does about it.
//
// A real flight has corrupt frames, half-written logs, NaN samples and clocks that jump. A
// node that meets such a record reports it and goes on with the next one:
//
//   bad_->report("undecodable image", file.string());      // counted, then skipped
//
// Each node has one BadInputLog (NodeContext::bad_input). Under the policy "skip" (the
// default) a report is counted under its reason, the first kLogged of each reason are logged
// as warnings with their `where` (a file, "log.csv:17"), and --stats lists every reason with
// its count. Under "fail" (a node's `on_bad_input = "fail"`, or [executor] on_bad_input) the
// first report throws, and the run ends naming the node and the record.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace skyfix {

enum class BadInputPolicy { kSkip, kFail };

// "skip" or "fail"; throws Error for anything else.
BadInputPolicy parse_bad_input_policy(const std::string& text);

class BadInputLog {
 public:
  static constexpr int kLogged = 5;  // warnings per reason; the rest are counted only

  BadInputLog() = default;
  BadInputLog(std::string node, BadInputPolicy policy) : node_(std::move(node)), policy_(policy) {}

  // One record not used: counted under `reason` ("undecodable image"); `where` names it.
  // Throws Error under the "fail" policy.
  void report(const std::string& reason, const std::string& where);

  BadInputPolicy policy() const { return policy_; }
  std::map<std::string, std::uint64_t> counts() const;
  // The first kLogged `where`s of each reason, in the order they were reported.
  std::map<std::string, std::vector<std::string>> examples() const;

 private:
  std::string node_;
  BadInputPolicy policy_ = BadInputPolicy::kSkip;
  mutable std::mutex mutex_;  // a health reader may look while the node runs
  std::map<std::string, std::uint64_t> counts_;
  std::map<std::string, std::vector<std::string>> examples_;
};

// One stream's time order, for a source reading records: a record at or before the last one
// accepted is reported ("timestamp went backwards", "repeated timestamp") and not accepted.
class TimeOrderCheck {
 public:
  // True when `t` is later than every accepted time; else reports `where` to `log`.
  bool accept(std::int64_t t, BadInputLog& log, const std::string& where) {
    if (has_ && t <= last_) {
      log.report(t == last_ ? "repeated timestamp" : "timestamp went backwards", where);
      return false;
    }
    has_ = true;
    last_ = t;
    return true;
  }

 private:
  bool has_ = false;
  std::int64_t last_ = 0;
};

}  // namespace skyfix
