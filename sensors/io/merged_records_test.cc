// Merged records: one timestamp per step, streams in order at equal times, the order of
// addition kept within a stream.
#include <gtest/gtest.h>

#include "skyfix/sensors/io/merged_records.h"

namespace skyfix {
namespace {

TEST(MergedRecords, GivesOneTimestampPerStepStreamsInOrderAtEqualTimes) {
  MergedRecords m;
  m.add({20, 1, 0});
  m.add({10, 2, 0});
  m.add({10, 0, 0});
  m.add({10, 2, 1});
  m.add({30, 0, 1});
  m.sort();
  std::vector<std::vector<std::pair<int, std::size_t>>> steps;
  bool more = true;
  while (more) {
    steps.emplace_back();
    more = m.next([&](const MergedRecords::Record& r) { steps.back().emplace_back(r.stream, r.index); });
  }
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_EQ(steps[0], (std::vector<std::pair<int, std::size_t>>{{0, 0}, {2, 0}, {2, 1}}));
  EXPECT_EQ(steps[1], (std::vector<std::pair<int, std::size_t>>{{1, 0}}));
  EXPECT_EQ(steps[2], (std::vector<std::pair<int, std::size_t>>{{0, 1}}));
  EXPECT_FALSE(m.next([](const MergedRecords::Record&) { FAIL() << "nothing is left"; }));
}

}  // namespace
}  // namespace skyfix
