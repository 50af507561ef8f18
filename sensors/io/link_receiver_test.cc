// The link receiver's rules: which datagrams it takes, which it drops and under what reason,
// how it counts the lost ones; and the sender's injected faults.
#include <gtest/gtest.h>

#include "skyfix/sensors/io/link_receiver.h"

namespace skyfix {
namespace {

const LinkKey kKey("0123456789abcdef0123456789abcdef");
constexpr std::int64_t kNow = 1'780'000'000'000'000'000;

std::string datagram(bool sign, LinkKind kind, std::uint32_t seq, const std::string& type, const std::string& payload) {
  std::string d = encode_link_header(sign, kind, seq, type, 42);
  return d + payload;
}

TEST(LinkReceiver, TakesAnUnsignedDatagramOfItsTypeAndPointsAtThePayload) {
  LinkReceiver rx("AgentState", std::nullopt);
  std::string d = datagram(false, LinkKind::kData, 0, "AgentState", "xyz");
  const LinkReceipt r = rx.accept(d, kNow);
  ASSERT_EQ(r.kind, LinkReceipt::kData);
  EXPECT_EQ(r.body.t, 42);
  EXPECT_EQ(d.substr(r.body.payload_offset), "xyz");
  EXPECT_FALSE(r.unverified);
}

TEST(LinkReceiver, DropsOtherTypesNotSkyfixAndCutBodiesAsMalformed) {
  LinkReceiver rx("AgentState", std::nullopt);
  std::string other = datagram(false, LinkKind::kData, 0, "PoseEstimate", "");
  LinkReceipt r = rx.accept(other, kNow);
  EXPECT_EQ(r.kind, LinkReceipt::kDropped);
  EXPECT_EQ(r.reason, "wrong-type");
  EXPECT_NE(r.detail.find("set message = \"PoseEstimate\""), std::string::npos) << r.detail;
  std::string junk = "hello, world";
  EXPECT_EQ(rx.accept(junk, kNow).reason, "malformed");
  std::string cut = datagram(false, LinkKind::kData, 1, "AgentState", "").substr(0, kLinkPrefixBytes + 2);
  r = rx.accept(cut, kNow);
  EXPECT_EQ(r.kind, LinkReceipt::kDropped);
  EXPECT_EQ(r.reason, "malformed");
}

TEST(LinkReceiver, WithAKeyTakesOnlyVerifiedDatagrams) {
  LinkReceiver rx("AgentState", LinkVerifier(kKey, 5));
  std::string plain = datagram(false, LinkKind::kData, 0, "AgentState", "");
  EXPECT_EQ(rx.accept(plain, kNow).reason, "unsigned");
  LinkSigner s(kKey, 3);
  std::string d = datagram(true, LinkKind::kData, 0, "AgentState", "p");
  s.sign(d, kNow);
  std::string replay = d;
  const LinkReceipt ok = rx.accept(d, kNow);
  ASSERT_EQ(ok.kind, LinkReceipt::kData);
  EXPECT_EQ(d.substr(ok.body.payload_offset), "p");  // the trailer is gone
  EXPECT_EQ(rx.accept(replay, kNow).reason, "replayed");
  std::string forged = datagram(true, LinkKind::kData, 1, "AgentState", "p");
  LinkSigner(LinkKey("another key of sixteen bytes"), 3).sign(forged, kNow);
  EXPECT_EQ(rx.accept(forged, kNow).reason, "forged");
}

TEST(LinkReceiver, WithoutAKeyStripsASignatureUnverified) {
  LinkReceiver rx("AgentState", std::nullopt);
  std::string d = datagram(true, LinkKind::kData, 0, "AgentState", "p");
  LinkSigner(kKey, 1).sign(d, kNow);
  const LinkReceipt r = rx.accept(d, kNow);
  ASSERT_EQ(r.kind, LinkReceipt::kData);
  EXPECT_TRUE(r.unverified);
  EXPECT_EQ(d.substr(r.body.payload_offset), "p");
  std::string short_one = encode_link_header(true, LinkKind::kData, 0, "A", 0).substr(0, kLinkPrefixBytes + 3);
  const LinkReceipt s = rx.accept(short_one, kNow);
  EXPECT_EQ(s.reason, "malformed");
  EXPECT_EQ(s.detail, "too short for its signature");
}

TEST(LinkReceiver, CountsSequenceGapsAndEndsOnTheEndDatagram) {
  LinkReceiver rx("AgentState", std::nullopt);
  for (std::uint32_t seq : {0u, 1u, 4u, 5u, 9u}) {
    std::string d = datagram(false, LinkKind::kData, seq, "AgentState", "");
    ASSERT_EQ(rx.accept(d, kNow).kind, LinkReceipt::kData);
  }
  EXPECT_EQ(rx.lost(), 2u + 3u);
  std::string late = datagram(false, LinkKind::kData, 3, "AgentState", "");  // reordered: not a gap again
  rx.accept(late, kNow);
  EXPECT_EQ(rx.lost(), 5u);
  std::string end = datagram(false, LinkKind::kEnd, 10, "", "");
  EXPECT_EQ(rx.accept(end, kNow).kind, LinkReceipt::kEnd);
}

TEST(LinkFaults, DropsInsideOutagesAndSaysWhenOneStarts) {
  LinkFaults f(0, {1.0, 2.0, 5.0, 6.0}, 1);
  auto at = [](double s) { return seconds_to_ns(100 + s); };
  EXPECT_FALSE(f.next(at(0)).drop);  // the first datagram sets the clock
  EXPECT_FALSE(f.next(at(0.9)).drop);
  const LinkFaults::Verdict start = f.next(at(1.0));
  EXPECT_TRUE(start.drop);
  EXPECT_EQ(start.outage_started, 0);
  const LinkFaults::Verdict inside = f.next(at(1.5));
  EXPECT_TRUE(inside.drop);
  EXPECT_EQ(inside.outage_started, -1);
  EXPECT_FALSE(f.next(at(2.0)).drop);
  EXPECT_EQ(f.next(at(5.5)).outage_started, 1);
}

TEST(LinkFaults, LosesTheStatedFractionFromItsSeed) {
  LinkFaults a(0.3, {}, 7), b(0.3, {}, 7);
  int lost = 0, same = 0;
  for (int i = 0; i < 10000; ++i) {
    const bool da = a.next(i).drop;
    lost += da;
    same += da == b.next(i).drop;
  }
  EXPECT_EQ(same, 10000);
  EXPECT_NEAR(lost / 10000.0, 0.3, 0.02);
}

}  // namespace
}  // namespace skyfix
