#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "common/status.h"
#include "lcmtypes/ddpgfd_msgs/transition_batch_t.hpp"

namespace ddpgfd::replay {

// The replay server's append-only log of ingested agent transitions: an LCM
// event log (channel TRANSITIONS, one transition_batch_t per event), so
// lcm-logplayer and lcm-spy read it too. Every Append reaches the kernel before
// it returns (one write() per event), so it survives kill -9 of the server.
// For power loss, Sync() (fdatasync) makes what was appended durable: the
// server calls it before it acknowledges (group commit: once per group of
// batches taken together); with sync_interval_ms > 0, Append also syncs at
// most that often by itself.
class ReplayLog {
 public:
  // Opens or creates `path`. Every intact event already in it goes to
  // `on_batch`, in order, with every length checked against the file
  // (common/lcm_event_log.h). A damaged region (a flipped byte, an event
  // that does not decode) is skipped up to the next intact event and
  // counted; damage that runs to the end (a crash mid-write) is cut off.
  // Throws StartupError when the file cannot be opened or its first event
  // is on another channel (not a replay log).
  ReplayLog(const std::string& path, const std::function<void(const ddpgfd_msgs::transition_batch_t&)>& on_batch,
            int64_t sync_interval_ms = 0);
  ~ReplayLog();
  ReplayLog(const ReplayLog&) = delete;
  ReplayLog& operator=(const ReplayLog&) = delete;

  // An error when the write failed (disk full): what it wrote is cut off
  // again, so the log ends with a whole event and the next Append (once
  // there is space) follows it; the batch must not be acknowledged.
  Status Append(const ddpgfd_msgs::transition_batch_t& batch);
  // fdatasync: everything appended so far is on disk when it returns ok; an
  // error (EIO, ENOSPC on a thin device) means it may not be: acknowledge nothing.
  Status Sync();

  // Bounded disk: when the events before the newest ones holding
  // `keep_transitions` transitions (the replay's capacity: older ones were
  // evicted) take more bytes than those newest ones, and the file is at least
  // `min_bytes`, the log is rewritten to hold only the newest ones -- plus,
  // for each stream that has no event left among them, one empty batch
  // carrying its last seq, so a restart still knows where that stream is
  // (exactly-once across compaction). Written to path.tmp, synced, renamed
  // over the log: a crash leaves the old log or the new one. Returns whether
  // it compacted; an error leaves the old log as it was. O(kept bytes), at
  // most once per doubling of the file.
  StatusOr<bool> CompactIfLarge(int64_t keep_transitions, int64_t min_bytes);

  int64_t restored_batches() const { return restored_batches_; }
  int64_t torn_bytes() const { return torn_bytes_; }          // cut off at the end at open
  int64_t skipped_bytes() const { return skipped_bytes_; }    // damaged regions skipped at open
  int64_t damaged_regions() const { return damaged_regions_; }
  int64_t failed_appends() const { return failed_appends_; }
  int64_t syncs() const { return syncs_; }
  int64_t compactions() const { return compactions_; }
  int64_t size_bytes() const { return end_; }

 private:
  struct Entry {  // one batch event in the file
    int64_t offset, bytes, transitions;
    int32_t actor_id;
    int64_t stream_id, seq;
  };
  void Index(int64_t offset, int64_t bytes, const ddpgfd_msgs::transition_batch_t& batch);

  std::string path_;
  std::deque<Entry> entries_;  // in file order
  int64_t next_check_ = 0;     // CompactIfLarge scans again once the file is this large
  int fd_ = -1;
  int64_t end_ = 0;          // the file's size: the end of its last whole event
  int64_t next_number_ = 0;  // the LCM event number of the next event
  int64_t sync_interval_ms_;
  int64_t last_sync_ms_ = 0;
  int64_t restored_batches_ = 0;
  int64_t torn_bytes_ = 0, skipped_bytes_ = 0, damaged_regions_ = 0, failed_appends_ = 0, syncs_ = 0, compactions_ = 0;
  std::vector<uint8_t> data_, event_;
};

}  // namespace ddpgfd::replay
