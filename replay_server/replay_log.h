#pragma once

#include <lcm/eventlog.h>

#include <cstdint>
#include <functional>
#include <string>

#include "common/status.h"
#include "lcmtypes/ddpgfd_msgs/transition_batch_t.hpp"

namespace ddpgfd::replay {

// The replay server's append-only log of ingested agent transitions: an LCM
// event log (channel TRANSITIONS, one transition_batch_t per event), so
// lcm-logplayer and lcm-spy read it too. Every Append reaches the kernel before
// it returns (fflush), so it survives kill -9 of the server; fdatasync runs at
// most every sync_interval_ms for power loss.
class ReplayLog {
 public:
  // Opens or creates `path`. Every intact event already in it goes to
  // `on_batch`, in order; a torn last event (a crash mid-write) is cut off.
  // Throws StartupError when the file cannot be opened or holds an event
  // that is not a transition batch.
  ReplayLog(const std::string& path, const std::function<void(const ddpgfd_msgs::transition_batch_t&)>& on_batch,
            int64_t sync_interval_ms = 1000);
  ~ReplayLog();
  ReplayLog(const ReplayLog&) = delete;
  ReplayLog& operator=(const ReplayLog&) = delete;

  // An error when the write failed (disk full): the batch must not be acknowledged.
  Status Append(const ddpgfd_msgs::transition_batch_t& batch);

  int64_t restored_batches() const { return restored_batches_; }
  int64_t torn_bytes() const { return torn_bytes_; }  // cut off at open

 private:
  std::string path_;
  lcm_eventlog_t* log_ = nullptr;
  int64_t sync_interval_ms_;
  int64_t last_sync_ms_ = 0;
  int64_t restored_batches_ = 0;
  int64_t torn_bytes_ = 0;
  std::vector<uint8_t> buffer_;
};

}  // namespace ddpgfd::replay
