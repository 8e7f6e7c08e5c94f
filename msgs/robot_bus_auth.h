#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "common/status.h"

namespace ddpgfd::msgs {

// Authentication of the robot bus (DESIGN.md "Safety"): LCM carries no
// sender address and no authentication, so every robot-bus message carries
// source_id, session_id, a strictly increasing seq and a MAC keyed per role.
// The MAC is HMAC-SHA256 (OpenSSL's libcrypto), truncated to 16 bytes, over
// the channel name, a zero byte, and the encoded message with its MAC field
// zeroed. Checked on the I/O threads, never in the 1 kHz loop.

constexpr size_t kMacBytes = 16;
using Mac = std::array<uint8_t, kMacBytes>;
using Key = std::array<uint8_t, 32>;

// HMAC-SHA256(key, data), all 32 bytes; nullopt when OpenSSL fails.
std::optional<std::array<uint8_t, 32>> HmacSha256(std::span<const uint8_t> key, std::span<const uint8_t> data);

Mac ComputeMac(const Key& key, std::string_view channel, std::span<const uint8_t> payload);
// Constant-time comparison (CRYPTO_memcmp): a forger learns nothing from timing.
bool MacMatches(const Key& key, std::string_view channel, std::span<const uint8_t> payload, const Mac& mac);

// The keys of each role (driver, safety, actor, operator), from a secret file:
// one line per role, "ROLE HEX" with 64 hex digits; '#' starts a comment. The
// file must be readable by its owner only (mode 0600 or stricter): anyone who
// can read a key can command the arm.
// The roles of the robot bus, each with its own key.
inline constexpr const char* kRobotBusRoles[] = {"driver", "safety", "actor", "operator"};

// Writes a new key file at `path` (which must not exist yet), mode 0600: a
// fresh random key (OpenSSL RAND_bytes) for every role of kRobotBusRoles.
Status WriteNewKeyFile(const std::string& path);

class KeyRing {
 public:
  static StatusOr<KeyRing> Load(const std::string& path);
  const Key* Find(const std::string& role) const;
  size_t size() const { return keys_.size(); }

 private:
  std::map<std::string, Key> keys_;
};

// The key of `role` from `key_file`, for a process's start-up: throws
// StartupError naming the file (and the role when it is missing).
Key RoleKey(const std::string& key_file, const std::string& role);

// Per source: a message is accepted only from the source's current session
// (a new one only with a larger session id, the sender's start time),
// with a seq above every one accepted before, and a timestamp within
// max_skew of the receiver's clock. A new session of a source is accepted
// only with a later timestamp than the newest message of the one before (a
// recorded old session cannot be replayed to take over). Fixed capacity: no
// allocation after construction.
class ReplayGuard {
 public:
  enum class Verdict : uint8_t { kAccepted, kReplayed, kOldSession, kClockSkew, kTooManySources };

  explicit ReplayGuard(int64_t max_skew_us = 100'000) : max_skew_us_(max_skew_us) {}
  Verdict Check(int32_t source_id, int64_t session_id, int64_t seq, int64_t utime, int64_t now_utime);
  // Seq numbers the last accepted message skipped in its source's session
  // (0 for a session's first): messages sent that were never accepted.
  int64_t last_skipped() const { return last_skipped_; }

 private:
  struct Source {
    int32_t id = 0;
    int64_t session = 0, seq = 0, utime = 0;
    bool used = false;
  };
  static constexpr size_t kMaxSources = 16;
  int64_t max_skew_us_;
  int64_t last_skipped_ = 0;
  std::array<Source, kMaxSources> sources_{};
};

}  // namespace ddpgfd::msgs
