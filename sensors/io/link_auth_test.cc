// Link signing: a datagram verifies under its key once; altered, under another key, replayed,
// out of the time window or truncated, it is refused with the reason.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <fstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/link_auth.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

const LinkKey kKey("0123456789abcdef0123456789abcdef");
constexpr std::int64_t kNow = 1'780'000'000'000'000'000;

TEST(LinkAuth, HmacSha256MatchesRfc4231TestCase2) {
  // RFC 4231, test case 2: key "Jefe", data "what do ya want for nothing?".
  const std::string mac = hmac_sha256("Jefe", "what do ya want for nothing?");
  static const char* hex = "0123456789abcdef";
  std::string h;
  for (unsigned char c : mac) h += hex[c >> 4], h += hex[c & 15];
  EXPECT_EQ(h, "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

TEST(LinkAuth, AGenuineDatagramVerifiesOnceAndLosesItsTrailer) {
  LinkSigner s(kKey, 7);
  LinkVerifier v(kKey, 5);
  std::string d = "payload";
  s.sign(d, kNow);
  EXPECT_EQ(d.size(), 7 + kLinkTrailerBytes);
  std::string copy = d;
  EXPECT_EQ(v.verify(d, kNow + 1'000'000'000), LinkCheck::kOk);
  EXPECT_EQ(d, "payload");
  EXPECT_EQ(v.verify(copy, kNow), LinkCheck::kReplayed) << "the same sequence number again";
}

TEST(LinkAuth, ForgedStaleAndTruncatedDatagramsAreRefused) {
  LinkSigner s(kKey, 7);
  LinkVerifier v(kKey, 5);
  std::string altered = "payload";
  s.sign(altered, kNow);
  altered[2] ^= 1;
  EXPECT_EQ(v.verify(altered, kNow), LinkCheck::kForged);
  LinkSigner other(LinkKey("another key of sixteen bytes"), 7);
  std::string foreign = "payload";
  other.sign(foreign, kNow);
  EXPECT_EQ(v.verify(foreign, kNow), LinkCheck::kForged);
  std::string old = "payload";
  s.sign(old, kNow - 6'000'000'000);
  EXPECT_EQ(v.verify(old, kNow), LinkCheck::kStale) << "sent 6 s before the receiver's clock, window 5 s";
  std::string shorty = "abc";
  EXPECT_EQ(v.verify(shorty, kNow), LinkCheck::kMalformed);
  // None of these advanced the stream: the next genuine datagram is accepted, a gap of the
  // two sequence numbers the refused ones used.
  std::string next = "payload";
  s.sign(next, kNow);
  EXPECT_EQ(v.verify(next, kNow), LinkCheck::kOk);
}

TEST(LinkAuth, ANewSenderStreamIsAcceptedAndGapsAreMeasured) {
  LinkVerifier v(kKey, 5);
  LinkSigner a(kKey, 1), b(kKey, 2);
  std::string d1 = "x", d2 = "y", d3 = "z";
  a.sign(d1, kNow);
  a.sign(d2, kNow);  // lost
  a.sign(d3, kNow);
  EXPECT_EQ(v.verify(d1, kNow), LinkCheck::kOk);
  EXPECT_EQ(v.verify(d3, kNow), LinkCheck::kOk);
  EXPECT_EQ(v.last_gap(), 1u);
  std::string e = "w";
  b.sign(e, kNow);  // a restarted sender: its own stream from sequence 0
  EXPECT_EQ(v.verify(e, kNow), LinkCheck::kOk);
}

TEST(LinkAuth, AKeyFileNeedsSixteenBytes) {
  testing::TempDir dir("link_key");
  dir.write("short.key", "secret\n");
  try {
    LinkKey::read(dir / "short.key");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 16 bytes, this one has 6"), std::string::npos) << e.what();
  }
  dir.write("good.key", "0123456789abcdef0123\n");
  ::chmod((dir / "good.key").c_str(), 0600);
  EXPECT_EQ(LinkKey::read(dir / "good.key").bytes(), "0123456789abcdef0123");
  EXPECT_THROW(LinkKey::read(dir / "none.key"), Error);
}

}  // namespace
}  // namespace skyfix
