// Robot-bus authentication: HMAC-SHA256 against RFC 4231, MACs that bind the
// channel and every byte, the key file's rules, and the replay guard.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "msgs/robot_bus_auth.h"

namespace ddpgfd::msgs {
namespace {

std::span<const uint8_t> Bytes(const std::string& s) { return {reinterpret_cast<const uint8_t*>(s.data()), s.size()}; }

std::string Hex(std::span<const uint8_t> bytes) {
  std::string out;
  char b[3];
  for (uint8_t x : bytes) {
    std::snprintf(b, sizeof(b), "%02x", x);
    out += b;
  }
  return out;
}

TEST(RobotBusAuth, HmacSha256MatchesRfc4231) {
  // RFC 4231, test case 2.
  EXPECT_EQ(Hex(*HmacSha256(Bytes("Jefe"), Bytes("what do ya want for nothing?"))),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

TEST(RobotBusAuth, MacBindsKeyChannelAndEveryByte) {
  Key key{};
  key.fill(7);
  std::string payload = "encoded agent_command_t";
  const Mac mac = ComputeMac(key, "AGENT_COMMAND", Bytes(payload));
  EXPECT_TRUE(MacMatches(key, "AGENT_COMMAND", Bytes(payload), mac));
  EXPECT_FALSE(MacMatches(key, "ROBOT_COMMAND", Bytes(payload), mac));  // another channel
  Key other = key;
  other[31] ^= 1;
  EXPECT_FALSE(MacMatches(other, "AGENT_COMMAND", Bytes(payload), mac));  // another role's key
  for (size_t i = 0; i < payload.size(); ++i) {
    std::string flipped = payload;
    flipped[i] = static_cast<char>(flipped[i] ^ 0x01);
    EXPECT_FALSE(MacMatches(key, "AGENT_COMMAND", Bytes(flipped), mac)) << i;
  }
}

std::string KeyFile(const std::string& name, const std::string& text, mode_t mode) {
  const std::string path = ::testing::TempDir() + "/ddpgfd_keys_" + name;
  std::ofstream(path) << text;
  chmod(path.c_str(), mode);
  return path;
}

TEST(RobotBusAuth, KeyFileRules) {
  const std::string hex(64, 'a');
  const auto good = KeyRing::Load(KeyFile("good", "# roles\nsafety " + hex + "\ndriver " + std::string(64, '0') + "\n", 0600));
  ASSERT_TRUE(good.ok()) << good.status().message();
  EXPECT_EQ(good->size(), 2u);
  ASSERT_NE(good->Find("safety"), nullptr);
  EXPECT_EQ((*good->Find("safety"))[0], 0xaa);
  EXPECT_EQ(good->Find("operator"), nullptr);
  const auto world_readable = KeyRing::Load(KeyFile("open", "safety " + hex + "\n", 0644));
  ASSERT_FALSE(world_readable.ok());
  EXPECT_NE(world_readable.status().message().find("chmod 600"), std::string::npos);
  EXPECT_FALSE(KeyRing::Load(KeyFile("short", "safety abcd\n", 0600)).ok());
  EXPECT_FALSE(KeyRing::Load(KeyFile("nothex", "safety " + std::string(64, 'g') + "\n", 0600)).ok());
  EXPECT_FALSE(KeyRing::Load(KeyFile("twice", "safety " + hex + "\nsafety " + hex + "\n", 0600)).ok());
  EXPECT_FALSE(KeyRing::Load(KeyFile("empty", "# nothing\n", 0600)).ok());
  EXPECT_FALSE(KeyRing::Load("/no/such/keys").ok());
}

TEST(RobotBusAuth, ReplayGuardAcceptsOnlyFreshNewerMessages) {
  using V = ReplayGuard::Verdict;
  ReplayGuard guard(100'000);
  const int64_t now = 1'000'000'000;
  EXPECT_EQ(guard.Check(3, 11, 0, now, now), V::kAccepted);
  EXPECT_EQ(guard.Check(3, 11, 1, now + 10, now + 10), V::kAccepted);
  EXPECT_EQ(guard.Check(3, 11, 1, now + 20, now + 20), V::kReplayed);  // same seq again
  EXPECT_EQ(guard.Check(3, 11, 0, now + 20, now + 20), V::kReplayed);  // older seq
  EXPECT_EQ(guard.Check(3, 11, 2, now - 200'000, now), V::kClockSkew);  // 200 ms old
  EXPECT_EQ(guard.Check(3, 11, 2, now + 200'000, now), V::kClockSkew);  // from the future
  EXPECT_EQ(guard.Check(3, 10, 5, now - 50, now), V::kOldSession);  // a recorded earlier session
  EXPECT_EQ(guard.Check(3, 12, 0, now + 30, now + 30), V::kAccepted);  // a restarted actor
  // A message recorded from the earlier session, replayed now: refused.
  EXPECT_EQ(guard.Check(3, 11, 1, now + 10, now + 35), V::kOldSession);
  // The earlier session still running, sending new messages: it does not take the source back.
  EXPECT_EQ(guard.Check(3, 11, 9, now + 40, now + 40), V::kOldSession);
  EXPECT_EQ(guard.Check(3, 12, 1, now + 50, now + 50), V::kAccepted);  // the newer one carries on
  EXPECT_EQ(guard.Check(4, 1, 0, now, now), V::kAccepted);  // sources are independent
  for (int32_t id = 5; id < 19; ++id) EXPECT_EQ(guard.Check(id, 1, 0, now, now), V::kAccepted) << id;  // 16 in all
  EXPECT_EQ(guard.Check(99, 1, 0, now, now), V::kTooManySources);
}

TEST(RobotBusAuth, ReplayGuardCountsTheSeqNumbersAnAcceptedMessageSkipped) {
  using V = ReplayGuard::Verdict;
  ReplayGuard guard(100'000);
  const int64_t now = 1'000'000'000;
  ASSERT_EQ(guard.Check(3, 11, 4, now, now), V::kAccepted);
  EXPECT_EQ(guard.last_skipped(), 0);  // a session's first: nothing known before it
  ASSERT_EQ(guard.Check(3, 11, 5, now, now), V::kAccepted);
  EXPECT_EQ(guard.last_skipped(), 0);
  ASSERT_EQ(guard.Check(3, 11, 9, now, now), V::kAccepted);
  EXPECT_EQ(guard.last_skipped(), 3);  // 6, 7, 8 never arrived
  ASSERT_EQ(guard.Check(3, 11, 7, now, now), V::kReplayed);
  EXPECT_EQ(guard.last_skipped(), 0);  // a refused one skips nothing
  ASSERT_EQ(guard.Check(3, 11, 12, now - 200'000, now), V::kClockSkew);
  EXPECT_EQ(guard.last_skipped(), 0);
  ASSERT_EQ(guard.Check(3, 11, 13, now, now), V::kAccepted);
  EXPECT_EQ(guard.last_skipped(), 3);  // 10, 11 and the skewed 12
  ASSERT_EQ(guard.Check(3, 12, 50, now + 10, now + 10), V::kAccepted);
  EXPECT_EQ(guard.last_skipped(), 0);  // a new session starts afresh
  ASSERT_EQ(guard.Check(4, 1, 2, now, now), V::kAccepted);
  ASSERT_EQ(guard.Check(3, 12, 52, now + 20, now + 20), V::kAccepted);
  EXPECT_EQ(guard.last_skipped(), 1);  // per source: source 4's messages are not source 3's
}

}  // namespace
}  // namespace ddpgfd::msgs
