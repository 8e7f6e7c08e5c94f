// The checked decode (lcmtypes/message_checks.h) in front of lcm-gen's decoders:
// good encodings pass, and no corruption can make decode() read past the buffer.
#include "lcmtypes/message_checks.h"

#include <gtest/gtest.h>

#include <random>
#include <tuple>

#include "lcmtypes/ddpgfd_msgs/safety_control_t.hpp"
#include "lcmtypes/message_fill.h"
#include "lcmtypes/message_list.h"
#include "tests/support/payload_hash.h"

namespace ddpgfd::lcmtypes {
namespace {

using testing::Encode;

template <typename T>
class MessageChecksTest : public ::testing::Test {};

template <typename Tuple>
struct ToTypes;
template <typename... Ts>
struct ToTypes<std::tuple<Ts...>> {
  using type = ::testing::Types<Ts...>;
};
TYPED_TEST_SUITE(MessageChecksTest, ToTypes<AllMessageTypes>::type);

// Decodes only what the check accepted, as the bus does.
template <typename T>
CheckResult CheckThenDecode(const std::vector<uint8_t>& bytes) {
  const CheckResult r = CheckEncoded<T>(bytes.data(), bytes.size());
  if (r == CheckResult::kOk) {
    T decoded{};
    EXPECT_EQ(decoded.decode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
    EXPECT_EQ(decoded.getEncodedSize(), static_cast<int>(bytes.size()));
  }
  return r;
}

TYPED_TEST(MessageChecksTest, RandomMessagesPassAndRoundTrip) {
  for (uint64_t seed = 0; seed < 50; ++seed) {
    TypeParam message{};
    RandomFiller filler(seed);
    FillRandom(message, filler);
    const auto bytes = Encode(message);
    ASSERT_EQ(CheckEncoded<TypeParam>(bytes.data(), bytes.size()), CheckResult::kOk) << "seed " << seed;
    TypeParam decoded{};
    ASSERT_GT(decoded.decode(bytes.data(), 0, static_cast<int>(bytes.size())), 0);
    EXPECT_EQ(Encode(decoded), bytes);
  }
}

TYPED_TEST(MessageChecksTest, EveryTruncationIsRejected) {
  TypeParam message{};
  RandomFiller filler(7);
  FillRandom(message, filler);
  const auto bytes = Encode(message);
  for (size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_NE(CheckEncoded<TypeParam>(cut.data(), cut.size()), CheckResult::kOk) << "kept " << n << " bytes";
  }
  EXPECT_EQ(CheckEncoded<TypeParam>(bytes.data(), 7), CheckResult::kTooShort);
}

TYPED_TEST(MessageChecksTest, TrailingBytesAndForeignFingerprintAreRejected) {
  TypeParam message{};
  RandomFiller filler(3);
  FillRandom(message, filler);
  auto bytes = Encode(message);
  bytes.push_back(0);
  EXPECT_EQ(CheckEncoded<TypeParam>(bytes.data(), bytes.size()), CheckResult::kTrailingBytes);
  bytes.pop_back();
  bytes[0] ^= 0x01;
  EXPECT_EQ(CheckEncoded<TypeParam>(bytes.data(), bytes.size()), CheckResult::kFingerprint);
}

// Flip bits and overwrite 4-byte words with hostile lengths everywhere; whatever
// passes the check must decode inside the buffer (run under ASan/valgrind this
// is the proof; without, a wild read would crash the test).
TYPED_TEST(MessageChecksTest, CorruptedCopiesNeverDecodeOutOfBounds) {
  std::mt19937_64 rng(11);
  int rejected = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    TypeParam message{};
    RandomFiller filler(seed, 3);
    FillRandom(message, filler);
    const auto bytes = Encode(message);
    for (int trial = 0; trial < 200; ++trial) {
      auto copy = bytes;
      const size_t at = 8 + rng() % (copy.size() - 8);
      if (trial % 2 == 0) {
        copy[at] ^= static_cast<uint8_t>(1u << (rng() % 8));
      } else {
        constexpr uint32_t kHostile[] = {0x7fffffffu, 0x80000000u, 0xffffffffu, 0x20000000u, 0x40000001u};
        const uint32_t v = kHostile[rng() % 5];
        for (size_t k = 0; k < 4 && at + k < copy.size(); ++k) copy[at + k] = static_cast<uint8_t>(v >> (24 - 8 * k));
      }
      if (CheckThenDecode<TypeParam>(copy) != CheckResult::kOk) ++rejected;
    }
  }
  this->RecordProperty("rejected", rejected);
}

TEST(MessageChecks, HugeArrayLengthIsMalformed) {
  ddpgfd_msgs::priority_update_t update{};
  update.num_items = 7;
  update.keys.resize(7);
  update.priorities.assign(7, 0.5f);
  auto bytes = Encode(update);
  ASSERT_EQ(CheckEncoded<ddpgfd_msgs::priority_update_t>(bytes.data(), bytes.size()), CheckResult::kOk);
  // num_items sits after the fingerprint (8), utime (8), seq (8), learner_id (4),
  // learner_step (8) and request_id (8).
  constexpr size_t kNumItems = 44;
  ASSERT_EQ(bytes[kNumItems + 3], 7);
  for (const uint32_t hostile : {0x7fffffffu, 0x20000000u, 0x80000000u, 8u}) {
    auto copy = bytes;
    for (size_t k = 0; k < 4; ++k) copy[kNumItems + k] = static_cast<uint8_t>(hostile >> (24 - 8 * k));
    EXPECT_EQ(CheckEncoded<ddpgfd_msgs::priority_update_t>(copy.data(), copy.size()), CheckResult::kMalformed)
        << std::hex << hostile;
  }
}

TEST(MessageChecks, ZeroLengthStringIsMalformed) {
  ddpgfd_msgs::episode_report_t report{};
  report.task = "";
  report.reward = "sparse";
  auto bytes = Encode(report);
  // task's length (1: just the NUL) follows fingerprint, utime, seq, actor_id,
  // episode_id and is_eval: 8 + 8 + 8 + 4 + 8 + 1.
  constexpr size_t kTaskLength = 37;
  ASSERT_EQ(bytes[kTaskLength + 3], 1);
  bytes[kTaskLength + 3] = 0;
  EXPECT_EQ(CheckEncoded<ddpgfd_msgs::episode_report_t>(bytes.data(), bytes.size()), CheckResult::kMalformed);
}

TEST(MessageChecks, NestedCountIsBoundedByTheirMinimumSize) {
  ddpgfd_msgs::transition_batch_t batch{};
  batch.num_transitions = 0;
  auto bytes = Encode(batch);
  // Claim 3 transitions in 3 spare bytes: each needs far more than one byte.
  bytes.back() = 3;
  bytes.insert(bytes.end(), {0, 0, 0});
  EXPECT_EQ(CheckEncoded<ddpgfd_msgs::transition_batch_t>(bytes.data(), bytes.size()), CheckResult::kMalformed);
}

TEST(MessageList, FingerprintsNameTheirTypes) {
  EXPECT_EQ(TypeNameForFingerprint(ddpgfd_msgs::robot_state_t::getHash()), "ddpgfd_msgs.robot_state_t");
  EXPECT_EQ(TypeNameForFingerprint(0x1234), "");
  EXPECT_STREQ(FullTypeName<ddpgfd_msgs::transition_t>(), "ddpgfd_msgs.transition_t");
  EXPECT_EQ(TypeNameForFingerprint(ddpgfd_msgs::safety_control_t::getHash()), "ddpgfd_msgs.safety_control_t");
  // The top-level types (those a channel carries): 18 since SCENE_STATE and SCENE_RESET.
  EXPECT_EQ(std::tuple_size_v<AllMessageTypes>, 18u);
}

}  // namespace
}  // namespace ddpgfd::lcmtypes
