#include "msgs/robot_bus_auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <fcntl.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>
#include <unistd.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <fstream>
#include <sstream>
#include <vector>

#include "common/error.h"

namespace ddpgfd::msgs {

std::optional<std::array<uint8_t, 32>> HmacSha256(std::span<const uint8_t> key, std::span<const uint8_t> data) {
  std::array<uint8_t, 32> out{};
  unsigned int length = 0;
  if (HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data.data(), data.size(), out.data(), &length) ==
          nullptr ||
      length != out.size()) {
    return std::nullopt;
  }
  return out;
}

namespace {

// channel || 0x00 || payload: the channel is part of what is signed, so a
// state message cannot be replayed as a command.
std::vector<uint8_t> SignedBytes(std::string_view channel, std::span<const uint8_t> payload) {
  std::vector<uint8_t> bytes(channel.begin(), channel.end());
  bytes.push_back(0);
  bytes.insert(bytes.end(), payload.begin(), payload.end());
  return bytes;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

namespace {
std::optional<Mac> TryComputeMac(const Key& key, std::string_view channel, std::span<const uint8_t> payload) {
  const auto full = HmacSha256(key, SignedBytes(channel, payload));
  if (!full) return std::nullopt;
  Mac mac{};
  std::copy(full->begin(), full->begin() + kMacBytes, mac.begin());
  return mac;
}
}  // namespace

Mac ComputeMac(const Key& key, std::string_view channel, std::span<const uint8_t> payload) {
  const auto mac = TryComputeMac(key, channel, payload);
  if (!mac) throw std::runtime_error("HMAC-SHA256 failed (OpenSSL): the message cannot be signed");
  return *mac;
}

// Fails closed: when OpenSSL cannot compute the MAC, nothing matches.
bool MacMatches(const Key& key, std::string_view channel, std::span<const uint8_t> payload, const Mac& mac) {
  const auto expected = TryComputeMac(key, channel, payload);
  return expected && CRYPTO_memcmp(expected->data(), mac.data(), kMacBytes) == 0;
}

StatusOr<KeyRing> KeyRing::Load(const std::string& path) {
  // Opened once (no symbolic link followed), then checked on that open file:
  // nothing can swap the file between the check and the read.
  const int fd = open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return Status::Invalid("key file " + path + ": cannot be read (" + std::generic_category().message(errno) + ")");
  struct stat st {};
  const bool stat_ok = fstat(fd, &st) == 0;
  std::string text;
  if (stat_ok && S_ISREG(st.st_mode) && (st.st_mode & (S_IRWXG | S_IRWXO)) == 0 && st.st_uid == geteuid()) {
    char buffer[4096];
    for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<size_t>(n));
  }
  close(fd);
  if (!stat_ok || !S_ISREG(st.st_mode)) return Status::Invalid("key file " + path + ": not a regular file");
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    return Status::Invalid("key file " + path + ": readable by others than its owner (chmod 600 it)");
  }
  if (st.st_uid != geteuid()) return Status::Invalid("key file " + path + ": not owned by this process's user");
  std::istringstream in(text);
  KeyRing ring;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string role, hex, extra;
    if (!(fields >> role)) continue;  // blank or comment
    const std::string at = "key file " + path + " line " + std::to_string(number) + ": ";
    if (!(fields >> hex) || (fields >> extra)) return Status::Invalid(at + "expected 'ROLE HEX'");
    if (hex.size() != 64) return Status::Invalid(at + "a key is 64 hex digits (32 bytes)");
    Key key{};
    for (size_t i = 0; i < key.size(); ++i) {
      const int hi = HexDigit(hex[2 * i]), lo = HexDigit(hex[2 * i + 1]);
      if (hi < 0 || lo < 0) return Status::Invalid(at + "not a hex digit");
      key[i] = static_cast<uint8_t>(hi * 16 + lo);
    }
    if (!ring.keys_.emplace(role, key).second) return Status::Invalid(std::string(at).append("role '").append(role) + "' twice");
  }
  if (ring.keys_.empty()) return Status::Invalid("key file " + path + ": no keys");
  return ring;
}

const Key* KeyRing::Find(const std::string& role) const {
  const auto it = keys_.find(role);
  return it == keys_.end() ? nullptr : &it->second;
}

ReplayGuard::Verdict ReplayGuard::Check(int32_t source_id, int64_t session_id, int64_t seq, int64_t utime,
                                        int64_t now_utime) {
  last_skipped_ = 0;
  if (utime < now_utime - max_skew_us_ || utime > now_utime + max_skew_us_) return Verdict::kClockSkew;
  Source* source = nullptr;
  for (auto& s : sources_) {
    if (s.used && s.id == source_id) source = &s;
  }
  if (source == nullptr) {
    for (auto& s : sources_) {
      if (!s.used) {
        s = Source{source_id, session_id, seq, utime, true};
        return Verdict::kAccepted;
      }
    }
    return Verdict::kTooManySources;
  }
  if (session_id != source->session) {
    // A new session must be newer than the current one (session ids are the
    // senders' start times) and than everything it sent: neither a recorded
    // nor a live older session takes a source back.
    if (session_id < source->session || utime <= source->utime) return Verdict::kOldSession;
    *source = Source{source_id, session_id, seq, utime, true};
    return Verdict::kAccepted;
  }
  if (seq <= source->seq) return Verdict::kReplayed;
  last_skipped_ = seq - source->seq - 1;
  source->seq = seq;
  source->utime = utime;
  return Verdict::kAccepted;
}

}  // namespace ddpgfd::msgs

namespace ddpgfd::msgs {

Status WriteNewKeyFile(const std::string& path) {
  // Created owner-only before anything secret is written into it.
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return Status::Invalid("key file " + path + ": cannot be created (" + std::generic_category().message(errno) + ")");
  std::string text = "# ddpgfd robot-bus keys (HMAC-SHA256, one per role). Keep it secret: mode 0600.\n";
  for (const char* role : kRobotBusRoles) {
    Key key{};
    if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1) {
      close(fd);
      return Status::Error(Status::Code::kIoError, "key file " + path + ": no random bytes from OpenSSL");
    }
    text.append(role).append(" ");
    static constexpr char kHex[] = "0123456789abcdef";
    for (const uint8_t b : key) text.append(1, kHex[b >> 4]).append(1, kHex[b & 15]);
    text.append("\n");
  }
  const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const bool closed = close(fd) == 0;
  if (!written || !closed) return Status::Error(Status::Code::kIoError, "key file " + path + ": write failed");
  return Status::Ok();
}

}  // namespace ddpgfd::msgs

namespace ddpgfd::msgs {

Key RoleKey(const std::string& key_file, const std::string& role) {
  StatusOr<KeyRing> ring = KeyRing::Load(key_file);
  if (!ring.ok()) throw StartupError(ring.status().message());
  const Key* key = ring->Find(role);
  if (key == nullptr) throw StartupError("key file " + key_file + ": no key for role '" + role + "'");
  return *key;
}

}  // namespace ddpgfd::msgs
