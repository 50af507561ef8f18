// The input policies, at the level of one node's queues.
#include "skyfix/core/graph/input_state.h"

#include <gtest/gtest.h>

#include "skyfix/core/msg/basic.h"

namespace skyfix {
namespace {

NodeContract contract(std::initializer_list<InputPolicy> policies) {
  NodeContract c;
  c.type = "t";
  int i = 0;
  for (auto p : policies) c.inputs.push_back({"p" + std::to_string(i++), message_type<msg::Scalar>(), "", "", p, true, "x"});
  return c;
}
Packet s(Timestamp t, double v) { return Packet::make(t, msg::Scalar{v}); }
double val(const Packet& p) { return p.get<msg::Scalar>().value; }

}  // namespace

TEST(InputState, AnyWaitsUntilEveryTriggerPortIsSettled) {
  const auto c = contract({InputPolicy::kAny, InputPolicy::kAny});
  InputState st(c, {true, true});
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(0, s(10, 1));
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kWait) << "port 1 could still deliver t < 10";
  st.raise_bound(1, 11);
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(t, 10);
  EXPECT_EQ(trig, 0u);
  EXPECT_FALSE(slots[1]);
  EXPECT_EQ(st.output_bound(), 11);
}

TEST(InputState, LatestTakesNewestAtOrBeforeTheTrigger) {
  const auto c = contract({InputPolicy::kAny, InputPolicy::kLatest});
  InputState st(c, {true, true});
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(1, s(5, 0.5));
  st.push(1, s(10, 1.0));
  st.push(0, s(10, 9));
  st.push(0, s(12, 9));
  st.raise_bound(0, kTimestampDone);
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(val(slots[1]), 1.0) << "a packet at exactly the trigger time counts";
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kWait) << "latest bound 11 <= 12: a sample at 11 may come";
  st.raise_bound(1, 13);
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(t, 12);
  EXPECT_EQ(val(slots[1]), 1.0);
}

TEST(InputState, InterpolateWaitsForTheSampleAfterAndInterpolatesLinearly) {
  const auto c = contract({InputPolicy::kAny, InputPolicy::kInterpolate});
  InputState st(c, {true, true});
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(1, s(0, 0.0));
  st.push(0, s(25, 0));
  st.raise_bound(0, kTimestampDone);
  st.raise_bound(1, 30);
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kWait) << "no sample at or after 25 yet";
  st.push(1, s(100, 10.0));
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(slots[1].timestamp(), 25);
  EXPECT_DOUBLE_EQ(val(slots[1]), 2.5);
}

TEST(InputState, InterpolateIsEmptyOutsideTheSignalAndWhenItEnded) {
  const auto c = contract({InputPolicy::kAny, InputPolicy::kInterpolate});
  InputState st(c, {true, true});
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(1, s(50, 1.0));
  st.push(0, s(10, 0));
  st.push(0, s(60, 0));
  st.raise_bound(1, kTimestampDone);
  st.raise_bound(0, kTimestampDone);
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_FALSE(slots[1]) << "before the first sample";
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_FALSE(slots[1]) << "after the last sample of an ended stream";
  EXPECT_EQ(st.counters(1).interpolate_missing, 2u);
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kDone);
}

TEST(InputState, SyncFiresOnCommonTimestampsAndDropsIncompleteSets) {
  const auto c = contract({InputPolicy::kSync, InputPolicy::kSync});
  InputState st(c, {true, true});
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(0, s(10, 1));
  st.push(0, s(20, 2));
  st.push(1, s(20, 3));
  st.raise_bound(0, kTimestampDone);
  st.raise_bound(1, kTimestampDone);
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(t, 20);
  EXPECT_EQ(val(slots[0]), 2);
  EXPECT_EQ(val(slots[1]), 3);
  EXPECT_EQ(st.counters(0).dropped_sync_incomplete, 1u);
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kDone);
}

TEST(InputState, SyncWithAToleranceJoinsTheNearestPacketsAndWaitsForTheWindowToClose) {
  // Two cameras at 30 Hz whose frames are 3-5 ns apart (ns here), tolerance 10: each frame of
  // the first joins the second's frame in its window; a frame with no partner is dropped alone,
  // and the partner's next frame still pairs with the next one.
  const auto c = contract({InputPolicy::kSync, InputPolicy::kSync});
  InputState st(c, {true, true}, 10);
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(0, s(100, 1));
  st.push(1, s(104, 2));
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady) << "both in [100, 110]";
  EXPECT_EQ(t, 100);
  EXPECT_EQ(val(slots[0]), 1);
  EXPECT_EQ(val(slots[1]), 2);

  st.push(0, s(133, 3));
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kWait) << "camera 1 may still send up to 143";
  st.raise_bound(1, 143);
  EXPECT_EQ(st.next(slots, t, trig), InputState::Status::kWait) << "143 is still in the window";
  st.push(1, s(150, 4));  // camera 1 missed 133's partner
  st.push(0, s(166, 5));
  st.push(1, s(170, 6));
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(t, 166) << "133 has no partner in [133, 143], nor 150 in [150, 160]; 166 pairs with 170";
  EXPECT_EQ(val(slots[0]), 5);
  EXPECT_EQ(val(slots[1]), 6);
  EXPECT_EQ(st.counters(0).dropped_sync_incomplete, 1u);
  EXPECT_EQ(st.counters(1).dropped_sync_incomplete, 1u);
}

TEST(InputState, UnconnectedPortsNeverBlock) {
  const auto c = contract({InputPolicy::kAny, InputPolicy::kLatest, InputPolicy::kInterpolate});
  InputState st(c, {true, false, false});
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  st.push(0, s(1, 1));
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_FALSE(slots[1]);
  EXPECT_FALSE(slots[2]);
}

// A consumer that lags far behind (no frame queued, the next one at 0 or later): a full
// interpolated port is thinned evenly over the span the frames will ask for, not emptied of
// its oldest samples, so a frame at any time there still finds samples a few steps apart.
TEST(InputState, MakeRoomThinsALaggingConsumersSamplesEvenly) {
  InputState st(contract({InputPolicy::kAny, InputPolicy::kInterpolate}), {true, true});
  st.raise_bound(0, 0);
  for (int k = 0; k <= 400; ++k) {
    st.make_room(1, 16);
    st.push(1, s(10 * k, k));
  }
  EXPECT_LE(st.queued(1), 16u);
  // Frames at the start, middle and end of the span: each within 400 (a 40-step span / 10
  // samples) of a sample on either side, and interpolated from the samples it found.
  for (Timestamp f : {Timestamp(5), Timestamp(2005), Timestamp(3995)}) {
    st.push(0, s(f, 0));
  }
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  for (double want : {0.5, 200.5, 399.5}) {
    ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
    ASSERT_TRUE(slots[1]) << "no sample around t = " << t;
    EXPECT_NEAR(val(slots[1]), want, 1e-9) << "the signal is linear: exact wherever the samples are";
  }
  EXPECT_GT(st.counters(1).dropped_queue_full, 300u);
}

}  // namespace skyfix

namespace skyfix {

TEST(InputState, MakeRoomNeverDropsALosslessPort) {
  NodeContract c = contract({InputPolicy::kAny});
  c.inputs[0].lossless = true;
  InputState st(c, {true});
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(st.make_room(0, 4), 0u);
    st.push(0, s(k, k));
  }
  EXPECT_EQ(st.queued(0), 10u);
  EXPECT_EQ(st.counters(0).dropped_queue_full, 0u);
  EXPECT_EQ(st.counters(0).high_water, 10u);
}

TEST(InputState, MakeRoomDropsTheOldestTrigger) {
  InputState st(contract({InputPolicy::kAny}), {true});
  for (int k = 0; k < 6; ++k) {
    st.make_room(0, 4);
    st.push(0, s(k, k));
  }
  EXPECT_EQ(st.queued(0), 4u);
  EXPECT_EQ(st.counters(0).dropped_queue_full, 2u);
}

// A slow consumer with two frames waiting and a fast signal behind them: making room keeps the
// samples either side of each waiting frame, so both still interpolate exactly.
TEST(InputState, MakeRoomOnAnInterpolatedPortKeepsWhatPendingTriggersNeed) {
  InputState st(contract({InputPolicy::kAny, InputPolicy::kInterpolate}), {true, true});
  st.push(0, s(105, 0));
  st.push(0, s(205, 0));
  st.raise_bound(0, 300);  // the next frame comes at 300 or later
  for (int k = 0; k <= 40; ++k) {
    st.make_room(1, 8);
    st.push(1, s(10 * k, k));  // value = t / 10
  }
  EXPECT_LE(st.queued(1), 10u) << "bounded";
  std::vector<Packet> slots;
  Timestamp t;
  std::size_t trig;
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(t, 105);
  ASSERT_TRUE(slots[1]);
  EXPECT_DOUBLE_EQ(val(slots[1]), 10.5);
  ASSERT_EQ(st.next(slots, t, trig), InputState::Status::kReady);
  EXPECT_EQ(t, 205);
  ASSERT_TRUE(slots[1]);
  EXPECT_DOUBLE_EQ(val(slots[1]), 20.5);
}

}  // namespace skyfix
