#include "skyfix/core/base/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <cstdlib>
#include <memory>
#include <string>

namespace skyfix {

spdlog::logger& logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto l = std::make_shared<spdlog::logger>("skyfix", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    l->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    l->set_level(spdlog::level::info);
    if (const char* env = std::getenv("SKYFIX_LOG_LEVEL")) {
      const auto lvl = spdlog::level::from_str(env);
      if (lvl != spdlog::level::off || std::string(env) == "off") l->set_level(lvl);
    }
    return l;
  }();
  return *instance;
}

bool set_log_level(std::string_view level) {
  const std::string s(level);
  const auto lvl = spdlog::level::from_str(s);
  if (lvl == spdlog::level::off && s != "off") return false;
  logger().set_level(lvl);
  return true;
}

}  // namespace skyfix
