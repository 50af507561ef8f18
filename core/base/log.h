// Logging: one spdlog logger, "skyfix", shared by the engine and every plugin.
//
//   SKYFIX_LOG_INFO("loaded {} plugin libraries", n);
//
// The level comes from --log-level on the command line or SKYFIX_LOG_LEVEL
// (trace, debug, info, warn, error, off); the default is info. Messages go to stderr.
#pragma once

#include <spdlog/spdlog.h>

#include <string_view>

namespace skyfix {

spdlog::logger& logger();
// Returns false (and leaves the level alone) when `level` is not a known level name.
bool set_log_level(std::string_view level);

}  // namespace skyfix

#define SKYFIX_LOG_TRACE(...) ::skyfix::logger().trace(__VA_ARGS__)
#define SKYFIX_LOG_DEBUG(...) ::skyfix::logger().debug(__VA_ARGS__)
#define SKYFIX_LOG_INFO(...) ::skyfix::logger().info(__VA_ARGS__)
#define SKYFIX_LOG_WARN(...) ::skyfix::logger().warn(__VA_ARGS__)
#define SKYFIX_LOG_ERROR(...) ::skyfix::logger().error(__VA_ARGS__)
