#include "skyfix/core/params/params.h"

#include <gtest/gtest.h>

namespace skyfix {
namespace {

struct Opts {
  int n = 2000;
  double ratio = 0.8;
  std::string norm = "l2";
  std::filesystem::path file;
  std::vector<double> weights = {1, 2};
  bool flag = false;
  static void declare(Schema<Opts>& s) {
    s.param("n", &Opts::n).range(1, 100000).doc("count");
    s.param("ratio", &Opts::ratio).range(0, 1).unit("1").doc("ratio");
    s.param("norm", &Opts::norm).choices({"l2", "rootsift"}).doc("norm");
    s.param("file", &Opts::file).required().doc("a file");
    s.param("weights", &Opts::weights).min(0).doc("weights");
    s.param("flag", &Opts::flag).doc("flag");
  }
  void validate(std::vector<std::string>& problems) const {
    if (flag && n > 10) problems.push_back("flag needs n <= 10");
  }
};

const ParamSpec& spec(const std::string& name) {
  static const auto specs = Schema<Opts>::get().specs();
  for (const auto& s : specs)
    if (s.name == name) return s;
  throw std::runtime_error(name);
}

}  // namespace

TEST(Params, SpecsCarryDefaultsFromTheStructAndRequiredHasNone) {
  EXPECT_EQ(format_value(*spec("n").default_value), "2000");
  EXPECT_EQ(format_value(*spec("ratio").default_value), "0.8");
  EXPECT_EQ(format_value(*spec("weights").default_value), "[1.0, 2.0]");
  EXPECT_FALSE(spec("file").default_value.has_value());
  EXPECT_EQ(spec("n").range_str(), "[1, 100000]");
  EXPECT_EQ(spec("norm").range_str(), "one of l2, rootsift");
  EXPECT_EQ(spec("weights").type, ParamType::kDoubleList);
}

TEST(Params, ChecksTypesRangesAndChoices) {
  ParamValue v = std::int64_t{0};
  EXPECT_EQ(check_param_value(spec("n"), v).value_or(""), "value 0 is out of range [1, 100000]");
  v = std::string("many");
  EXPECT_EQ(check_param_value(spec("n"), v).value_or(""), "expects int, got a string (\"many\")");
  v = 3.5;
  EXPECT_TRUE(check_param_value(spec("n"), v).has_value()) << "a float is not an int";
  v = std::string("rootsfit");
  EXPECT_EQ(check_param_value(spec("norm"), v).value_or(""),
            "value \"rootsfit\" is not one of l2, rootsift; did you mean 'rootsift'?");
  v = std::vector<double>{1, -1};
  EXPECT_TRUE(check_param_value(spec("weights"), v).has_value());
}

TEST(Params, IntegerGivenForDoubleIsConverted) {
  ParamValue v = std::int64_t{1};
  EXPECT_FALSE(check_param_value(spec("ratio"), v).has_value());
  EXPECT_TRUE(std::holds_alternative<double>(v));
  ParamValue l = std::vector<std::int64_t>{3, 4};
  EXPECT_FALSE(check_param_value(spec("weights"), l).has_value());
  EXPECT_EQ(std::get<std::vector<double>>(l), (std::vector<double>{3, 4}));
}

TEST(Params, BindAppliesValuesAndResolvesPathsAgainstTheirFile) {
  ParamMap m;
  m["n"] = {std::int64_t{7}, {}, {}};
  m["file"] = {std::string("maps/a.tif"), {}, "/data/configs"};
  const Opts o = Schema<Opts>::get().bind(m);
  EXPECT_EQ(o.n, 7);
  EXPECT_EQ(o.ratio, 0.8);
  EXPECT_EQ(o.file, std::filesystem::path("/data/configs/maps/a.tif"));
  m["file"] = {std::string("/abs/b.tif"), {}, "/data/configs"};
  EXPECT_EQ(Schema<Opts>::get().bind(m).file, std::filesystem::path("/abs/b.tif"));
}

TEST(Params, CrossFieldValidationRuns) {
  Opts o;
  o.flag = true;
  EXPECT_EQ(validate_options(o), std::vector<std::string>{"flag needs n <= 10"});
  o.n = 5;
  EXPECT_TRUE(validate_options(o).empty());
}

}  // namespace skyfix
