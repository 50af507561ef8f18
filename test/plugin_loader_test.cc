// The plugin loader against real shared libraries: a good one, a wrong ABI, a missing symbol,
// a duplicate type name, and the static registration path.
#include "skyfix/core/plugin/plugin_loader.h"

#include <gtest/gtest.h>

#include "skyfix/core/plugin/plugin_abi.h"

#include <algorithm>
#include <cstdlib>

namespace skyfix {
namespace {

std::filesystem::path test_plugin(const std::string& dir, const std::string& name) {
  return std::filesystem::path(SKYFIX_TEST_PLUGIN_DIR) / dir / ("libskyfix_" + name + ".so");
}

}  // namespace

TEST(PluginLoader, LoadsAGoodLibraryAndRegistersItsTypes) {
  NodeRegistry reg;
  PluginLoader loader(reg);
  Diagnostics d;
  ASSERT_TRUE(loader.load_library(test_plugin("good", "testkit"), d)) << d.str();
  ASSERT_EQ(loader.libraries().size(), 1u);
  EXPECT_EQ(loader.libraries()[0].name, "testkit");
  EXPECT_EQ(loader.libraries()[0].license, "MIT");
  ASSERT_NE(reg.find("probe"), nullptr);
  EXPECT_EQ(reg.find("probe")->library, "testkit");
}

TEST(PluginLoader, RefusesAWrongAbiNamingExpectedAndFound) {
  NodeRegistry reg;
  PluginLoader loader(reg);
  Diagnostics d;
  EXPECT_FALSE(loader.load_library(test_plugin("bad_abi", "bad_abi"), d));
  ASSERT_EQ(d.error_count(), 1);
  const std::string msg = d.items()[0].message;
  EXPECT_NE(msg.find("plugin ABI version mismatch: expected " + std::to_string(SKYFIX_PLUGIN_ABI_VERSION) + ", found 999"), std::string::npos) << msg;
  EXPECT_NE(d.items()[0].where.file.find("libskyfix_bad_abi.so"), std::string::npos);
  EXPECT_TRUE(reg.names().empty());
}

TEST(PluginLoader, MissingSymbolFailsAtLoadWithTheDlerrorText) {
  NodeRegistry reg;
  PluginLoader loader(reg);
  Diagnostics d;
  EXPECT_FALSE(loader.load_library(test_plugin("missing_symbol", "missing_symbol"), d));
  ASSERT_EQ(d.error_count(), 1);
  const std::string msg = d.items()[0].message;
  EXPECT_NE(msg.find("cannot load plugin library"), std::string::npos) << msg;
  EXPECT_NE(msg.find("undefined symbol: skyfix_test_symbol_that_does_not_exist"), std::string::npos) << msg;
}

TEST(PluginLoader, DuplicateTypeNamesNameBothLibraries) {
  NodeRegistry reg;
  PluginLoader loader(reg);
  Diagnostics d;
  ASSERT_TRUE(loader.load_library(std::filesystem::path(SKYFIX_PLUGIN_DIR) / "libskyfix_io.so", d)) << d.str();
  EXPECT_FALSE(loader.load_library(test_plugin("duplicate", "duplicate"), d));
  ASSERT_EQ(d.error_count(), 1);
  EXPECT_NE(d.items()[0].message.find("node type 'passthrough' is declared by two plugin libraries: 'io' and 'duplicate'"),
            std::string::npos)
      << d.str();
}

TEST(PluginLoader, SearchPathOrderIsConfigThenEnvThenInstallThenBuildTree) {
  ::setenv("SKYFIX_PLUGIN_PATH", "/env/a:/env/b", 1);
  const auto path = PluginLoader::search_path({"/from/config"});
  ::setenv("SKYFIX_PLUGIN_PATH", (std::string(SKYFIX_TEST_PLUGIN_DIR) + "/good").c_str(), 1);
  ASSERT_GE(path.size(), 4u);
  EXPECT_EQ(path[0], "/from/config");
  EXPECT_EQ(path[1], "/env/a");
  EXPECT_EQ(path[2], "/env/b");
  // This test binary runs from build/bin, so "beside the binary" is the build tree.
  const auto build = std::find(path.begin(), path.end(), std::filesystem::path(SKYFIX_PLUGIN_DIR).lexically_normal());
  ASSERT_NE(build, path.end());
  EXPECT_GT(build - path.begin(), 2);
}

TEST(PluginLoader, UnknownTypeMessageListsSearchedPathsAndSuggests) {
  NodeRegistry reg;
  PluginLoader loader(reg);
  Diagnostics d;
  loader.load_all({"/nowhere"}, d);
  const std::string msg = loader.unknown_type_message("passthrogh");
  EXPECT_NE(msg.find("unknown node type 'passthrogh'; did you mean 'passthrough'?"), std::string::npos) << msg;
  EXPECT_NE(msg.find("searched: /nowhere"), std::string::npos) << msg;
}

extern "C" const skyfix_plugin* skyfix_plugin_io_v1();

TEST(PluginLoader, StaticRegistrationNeedsNoDlopen) {
  NodeRegistry reg;
  PluginLoader loader(reg);
  Diagnostics d;
  ASSERT_TRUE(loader.register_static(skyfix_plugin_io_v1(), d)) << d.str();
  EXPECT_NE(reg.find("csv_sink"), nullptr);
  EXPECT_TRUE(loader.libraries()[0].path.empty());
}

}  // namespace skyfix
