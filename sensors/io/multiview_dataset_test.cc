// The multi-camera data set reader: the reference track's two forms, and what it refuses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/multiview_dataset.h"

namespace skyfix {
namespace {

namespace fs = std::filesystem;

// Track files in the temporary folder, removed with the test.
struct Files {
  std::vector<fs::path> made;
  ~Files() {
    for (const auto& f : made) fs::remove(f);
  }
  fs::path operator()(const std::string& name, const std::string& text) {
    made.push_back(fs::temp_directory_path() / ("skyfix_rtk_" + name + "_" + std::to_string(::getpid()) + ".txt"));
    std::ofstream(made.back()) << text;
    return made.back();
  }
};

std::string error_of(const fs::path& f) {
  std::vector<Eigen::Vector3d> p;
  std::vector<double> t;
  try {
    read_reference_track(f, &p, &t);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ReferenceTrack, ThreeColumnsArePositionsAndFourAreTimeStamped) {
  Files write;
  std::vector<Eigen::Vector3d> p;
  std::vector<double> t;
  read_reference_track(write("3", "# FixPosition F2 GT_ENU\n1 2 3\n4.5 5 6e-1\n"), &p, &t);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_TRUE(t.empty());
  EXPECT_EQ(p[1], Eigen::Vector3d(4.5, 5, 0.6));
  // Four columns: t E N U (dataset 3's reader took t, E, N as E, N, U).
  read_reference_track(write("4", "t e n u\n10.0, 1, 2, 3\n10.1, 4, 5, 6\n"), &p, &t);
  ASSERT_EQ(p.size(), 2u);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[1], 10.1);
  EXPECT_EQ(p[0], Eigen::Vector3d(1, 2, 3));
}

TEST(ReferenceTrack, RefusesOtherColumnCountsMixedRowsAndTimeThatGoesBack) {
  Files write;
  EXPECT_NE(error_of(write("5", "1 2 3 4 5\n")).find(":1: 5 columns; a reference track has 3 (E N U, metres) or 4"),
            std::string::npos);
  EXPECT_NE(error_of(write("mixed", "1 2 3\n1 2 3 4\n")).find(":2: 4 columns where line 1 has 3"), std::string::npos);
  EXPECT_NE(error_of(write("back", "0 1 2 3\n2 1 2 3\n1 1 2 3\n")).find(":3: time 1.000 s does not follow 2.000 s"),
            std::string::npos);
  EXPECT_NE(error_of(write("text", "1 2 3\n4 x 6\n")).find(":2: expected numbers"), std::string::npos);
}

}  // namespace
}  // namespace skyfix
