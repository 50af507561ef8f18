#include "skyfix/core/base/strings.h"

#include <gtest/gtest.h>

namespace skyfix {

TEST(Strings, EditDistanceCountsInsertDeleteSubstitute) {
  EXPECT_EQ(edit_distance("", ""), 0u);
  EXPECT_EQ(edit_distance("sift", "sift"), 0u);
  EXPECT_EQ(edit_distance("sift", "sfit"), 1u) << "a swap of neighbours is one edit";
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
}

TEST(Strings, ClosestMatchSuggestsOnlyLikelyTypos) {
  const std::vector<std::string> names = {"sift", "orb", "akaze", "n_features"};
  EXPECT_EQ(closest_match("n_featurs", names).value_or(""), "n_features");
  EXPECT_EQ(closest_match("SIFT", names).value_or(""), "sift");
  EXPECT_EQ(closest_match("obr", names).value_or(""), "orb");
  EXPECT_FALSE(closest_match("homography", names).has_value());
  EXPECT_EQ(did_you_mean("akaz", names), "; did you mean 'akaze'?");
  EXPECT_EQ(did_you_mean("zzzzzz", names), "");
}

TEST(Strings, SplitKeepsEmptyFieldsAndTrimTrims) {
  EXPECT_EQ(split("a::b", ':'), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(trim("  x y \t"), "x y");
}

TEST(Strings, JsonEscapeQuotesBackslashesAndControlCharacters) {
  EXPECT_EQ(json_escape("plain"), "plain");
  EXPECT_EQ(json_escape("a\"b\\c"), "a\\\"b\\\\c");
  EXPECT_EQ(json_escape(std::string("x\ny\t") + char(1)), "x\\u000ay\\u0009\\u0001");
}

}  // namespace skyfix
