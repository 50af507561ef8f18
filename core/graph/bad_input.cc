#include "skyfix/core/graph/bad_input.h"

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/log.h"

namespace skyfix {

BadInputPolicy parse_bad_input_policy(const std::string& text) {
  if (text == "skip") return BadInputPolicy::kSkip;
  if (text == "fail") return BadInputPolicy::kFail;
  throw Error("on_bad_input must be \"skip\" (count the record and go on) or \"fail\" (end the run), not \"" + text +
              "\"");
}

void BadInputLog::report(const std::string& reason, const std::string& where) {
  const std::string who = node_.empty() ? std::string() : "node '" + node_ + "': ";
  if (policy_ == BadInputPolicy::kFail)
    throw Error(reason + ": " + where + " (on_bad_input = \"fail\"; \"skip\" counts such records and goes on)");
  std::uint64_t n = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    n = ++counts_[reason];
    if (n <= static_cast<std::uint64_t>(kLogged)) examples_[reason].push_back(where);
  }
  if (n < static_cast<std::uint64_t>(kLogged))
    SKYFIX_LOG_WARN("{}skipped: {}: {}", who, reason, where);
  else if (n == static_cast<std::uint64_t>(kLogged))
    SKYFIX_LOG_WARN("{}skipped: {}: {} (further ones of this kind are counted in --stats)", who, reason, where);
}

std::map<std::string, std::uint64_t> BadInputLog::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

std::map<std::string, std::vector<std::string>> BadInputLog::examples() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return examples_;
}

}  // namespace skyfix
