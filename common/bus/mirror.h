#pragma once

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/bus/bus.h"
#include "common/config/config_registry.h"
#include "common/mutex.h"
#include "common/process/heartbeat.h"

namespace ddpgfd::bus {

struct MirrorConfig {
  // DDS channels to republish; empty: every DDS channel of the table.
  std::vector<std::string> channels;
  // At most this many messages per second per channel reach LCM; in between,
  // only the newest is kept (and sent when its turn comes).
  double max_rate_hz = 10.0;
  // Larger messages are not republished (counted too_large): a 65,536-item
  // SAMPLE_RESPONSE is 8.5 MB, and at 10 Hz a flood of them once put 4.6 GB
  // into an lcm-logger file in 6 minutes.
  int64_t max_message_bytes = int64_t{1} << 20;

  void Validate(const ChannelTable& table) const;  // throws StartupError naming the field
};

void RegisterMirrorConfig(ConfigRegistry& registry, MirrorConfig& config);

struct MirrorStats {
  int64_t received = 0;   // DDS messages seen
  int64_t forwarded = 0;  // republished on LCM
  int64_t skipped = 0;    // replaced by a newer one before their turn
  int64_t errors = 0;     // LCM publish failures
  int64_t too_large = 0;  // over max_message_bytes: not republished
};

// Republishes chosen DDS channels onto the LCM training URL, under the same
// channel names and as the same bytes, at a bounded rate, so lcm-spy and
// lcm-logger see the whole training stack.
class Mirror {
 public:
  Mirror(Bus& bus, MirrorConfig config);  // throws StartupError
  ~Mirror();
  Mirror(const Mirror&) = delete;
  Mirror& operator=(const Mirror&) = delete;

  MirrorStats Stats(const std::string& channel) const EXCLUDES(mutex_);
  // Beaten by the flush loop at least every 200 ms: the systemd watchdog's evidence.
  const Heartbeat& heartbeat() const { return heartbeat_; }
  const std::vector<std::string>& channels() const { return config_.channels; }

 private:
  struct Lane;
  void OnMessage(Lane& lane, std::span<const uint8_t> payload) EXCLUDES(mutex_);
  void FlushLoop() EXCLUDES(mutex_);

  MirrorConfig config_;
  int64_t min_interval_ns_;
  mutable Mutex mutex_;
  std::condition_variable wake_;
  bool stop_ GUARDED_BY(mutex_) = false;
  // Fixed after construction; each Lane's contents are read and written under mutex_.
  std::map<std::string, std::unique_ptr<Lane>> lanes_;
  std::vector<Subscription> subscriptions_;
  Heartbeat heartbeat_;
  std::thread flush_thread_;
};

}  // namespace ddpgfd::bus
