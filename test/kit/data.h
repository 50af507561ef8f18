// Where the shared real data sets live: $SKYFIX_DATA, else ../shared/data beside the source tree.
//
//   SKYFIX_REQUIRE_DATA(dir, "brighton-beach");   // skips the test, with a message, when absent
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace skyfix::testing {

inline std::optional<std::filesystem::path> shared_data(const std::string& name) {
  std::filesystem::path root;
  if (const char* env = std::getenv("SKYFIX_DATA"); env && *env) root = env;
  else root = std::filesystem::path(SKYFIX_SOURCE_DIR) / ".." / "shared" / "data";
  const auto p = (root / name).lexically_normal();
  if (std::filesystem::is_directory(p)) return p;
  return std::nullopt;
}

}  // namespace skyfix::testing

#define SKYFIX_REQUIRE_DATA(var, name)                                                                  \
  const auto var##_opt = ::skyfix::testing::shared_data(name);                                          \
  if (!var##_opt) GTEST_SKIP() << "data set '" << name << "' not found (set SKYFIX_DATA or put ../shared " \
                                  "beside the source tree); skipping";                                   \
  const std::filesystem::path var = *var##_opt
