#include "skyfix/core/config/config.h"

#include <gtest/gtest.h>

#include <fstream>

namespace skyfix {
namespace {
std::filesystem::path temp_dir() {
  auto d = std::filesystem::temp_directory_path() / ("skyfix_config_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}
void write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }
}  // namespace

TEST(Config, ParsesNodesParamsInputsWithLocations) {
  Diagnostics d;
  const auto spec = parse_config(R"([executor]
type = "replay"

[[node]]
name = "cam"
type = "image_folder"
path = "frames"
rate_hz = 5

[[node]]
name = "out"
type = "csv_sink"
inputs = { in = "cam.image", other = "cam" }
)",
                                 "p.toml", "/cfg", d);
  ASSERT_FALSE(d.has_errors()) << d.str();
  ASSERT_EQ(spec.nodes.size(), 2u);
  EXPECT_EQ(spec.nodes[0].name, "cam");
  EXPECT_EQ(spec.nodes[0].type, "image_folder");
  EXPECT_EQ(spec.nodes[0].type_where.line, 6);
  EXPECT_EQ(spec.nodes[0].params.at("rate_hz").where.line, 8);
  EXPECT_EQ(spec.nodes[0].params.at("rate_hz").where.column, 11);
  EXPECT_EQ(spec.nodes[0].params.at("path").base_dir, std::filesystem::path("/cfg"));
  ASSERT_EQ(spec.nodes[1].inputs.size(), 2u);
  EXPECT_EQ(spec.nodes[1].inputs[0].port, "in");
  EXPECT_EQ(spec.nodes[1].inputs[0].from_node, "cam");
  EXPECT_EQ(spec.nodes[1].inputs[0].from_port, "image");
  EXPECT_EQ(spec.nodes[1].inputs[1].from_port, "");
  EXPECT_EQ(std::get<std::string>(spec.executor.at("type").value), "replay");
}

TEST(Config, SyntaxErrorHasLineAndColumn) {
  Diagnostics d;
  parse_config("[[node]]\nname = \"x\"\ntype = = 3\n", "bad.toml", ".", d);
  ASSERT_EQ(d.error_count(), 1);
  EXPECT_EQ(d.items()[0].where.file, "bad.toml");
  EXPECT_EQ(d.items()[0].where.line, 3);
  EXPECT_GT(d.items()[0].where.column, 0);
  EXPECT_NE(d.items()[0].message.find("TOML syntax"), std::string::npos);
}

TEST(Config, UnknownTopLevelKeySuggestsTheRightOne) {
  Diagnostics d;
  parse_config("[executer]\ntype = \"replay\"\n", "x.toml", ".", d);
  ASSERT_EQ(d.error_count(), 1);
  EXPECT_NE(d.str().find("did you mean 'executor'?"), std::string::npos) << d.str();
}

TEST(Config, IncludesMergeFirstAndRelativePathsFollowTheirFile) {
  const auto dir = temp_dir();
  std::filesystem::create_directories(dir / "rigs");
  write(dir / "rigs" / "rig.toml", "[[node]]\nname = \"cam\"\ntype = \"image_folder\"\npath = \"frames\"\n");
  write(dir / "main.toml", "include = [\"rigs/rig.toml\"]\n[[node]]\nname = \"out\"\ntype = \"null_sink\"\n");
  Diagnostics d;
  const auto spec = load_config(dir / "main.toml", d);
  ASSERT_FALSE(d.has_errors()) << d.str();
  ASSERT_EQ(spec.nodes.size(), 2u);
  EXPECT_EQ(spec.nodes[0].name, "cam");
  EXPECT_EQ(spec.nodes[0].base_dir, dir / "rigs");
  EXPECT_EQ(spec.nodes[0].where.file, (dir / "rigs" / "rig.toml").string());
}

TEST(Config, IncludeCycleIsAnError) {
  const auto dir = temp_dir();
  write(dir / "a.toml", "include = \"b.toml\"\n");
  write(dir / "b.toml", "include = \"a.toml\"\n");
  Diagnostics d;
  load_config(dir / "a.toml", d);
  EXPECT_NE(d.str().find("include cycle"), std::string::npos) << d.str();
}

TEST(Config, OverridesParseTomlValuesOrFallBackToStrings) {
  Diagnostics d;
  auto spec = parse_config("[[node]]\nname = \"cam\"\ntype = \"t\"\n", "x.toml", ".", d);
  apply_overrides(spec, {"cam.rate_hz=2.5", "cam.path=/data/frames", "cam.n=[1,2]", "executor.speed=0", "nope.x=1"}, d);
  EXPECT_EQ(std::get<double>(spec.nodes[0].params.at("rate_hz").value), 2.5);
  EXPECT_EQ(std::get<std::string>(spec.nodes[0].params.at("path").value), "/data/frames");
  EXPECT_EQ(std::get<std::vector<std::int64_t>>(spec.nodes[0].params.at("n").value), (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(std::get<std::int64_t>(spec.executor.at("speed").value), 0);
  ASSERT_EQ(d.error_count(), 1);
  EXPECT_NE(d.str().find("no node named 'nope'"), std::string::npos);
}

}  // namespace skyfix

namespace skyfix {

TEST(Config, SyncToleranceIsANodeKeyInTheTableOrOnTheCommandLineNotAParameter) {
  Diagnostics d;
  auto spec = parse_config("[[node]]\nname = \"join\"\ntype = \"t\"\nsync_tolerance_s = 0.01\n", "x.toml", ".", d);
  EXPECT_EQ(spec.nodes[0].sync_tolerance_s, 0.01);
  EXPECT_EQ(spec.nodes[0].sync_tolerance_where.line, 4);
  EXPECT_EQ(spec.nodes[0].params.count("sync_tolerance_s"), 0u);
  apply_overrides(spec, {"join.sync_tolerance_s=2"}, d);
  EXPECT_EQ(spec.nodes[0].sync_tolerance_s, 2.0) << "an integer is seconds too";
  EXPECT_EQ(d.error_count(), 0) << d.str();
  apply_overrides(spec, {"join.sync_tolerance_s=-0.5", "join.sync_tolerance_s=soon"}, d);
  EXPECT_EQ(spec.nodes[0].sync_tolerance_s, 2.0) << "a refused value changes nothing";
  EXPECT_EQ(d.error_count(), 2);
  EXPECT_NE(d.str().find("--set join.sync_tolerance_s=-0.5>: error: sync_tolerance_s must be a number of seconds"),
            std::string::npos)
      << d.str();
}

TEST(Config, StageListsTakeInlineTablesAsStageText) {
  const auto dir = temp_dir();
  write(dir / "b.toml", "[matrix]\nfeatures = [\"orb\", { type = \"sift\", rootsift = true, n_features = 1000 }]\n"
                        "bad = [1, { type = 2 }]\n");
  Diagnostics d;
  const auto s = load_sections(dir / "b.toml", "bench", {"matrix"}, {}, d);
  EXPECT_EQ(std::get<std::vector<std::string>>(s.at("matrix").at("features").value),
            (std::vector<std::string>{"orb", "sift n_features=1000 rootsift=true"}));
  ASSERT_EQ(d.error_count(), 1) << d.str();  // `bad`: a number and a table without a string type
  EXPECT_NE(d.str().find("b.toml:3"), std::string::npos) << d.str();
}

TEST(Config, OverrideOfTypePutsAnotherNodeTypeInItsPlace) {
  Diagnostics d;
  auto spec = parse_config("[[node]]\nname = \"features\"\ntype = \"sift\"\nn_features = 10\n", "x.toml", ".", d);
  apply_overrides(spec, {"features.type=kaze"}, d);
  EXPECT_FALSE(d.has_errors()) << d.str();
  EXPECT_EQ(spec.nodes[0].type, "kaze");
  EXPECT_EQ(spec.nodes[0].params.count("type"), 0u);
  EXPECT_EQ(std::get<std::int64_t>(spec.nodes[0].params.at("n_features").value), 10);
}

}  // namespace skyfix
