// ReplayService, stats thread: REPLAY_STATS and re-acknowledgements every
// stats_every_s, priority snapshots every snapshot_every_s.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "common/time.h"
#include "replay_server/priority_snapshot.h"
#include "replay_server/replay_service.h"
#include "common/process/process_identity.h"

namespace ddpgfd::replay {

ddpgfd_msgs::replay_stats_t ReplayService::MakeStats() {
  const ReplayCounters rc = replay_->counters();
  ddpgfd_msgs::replay_stats_t s{};
  s.utime = NowUtime();
  s.seq = stats_seq_++;
  s.host = ThisProcess().host;
  s.pid = ThisProcess().pid;
  s.start_utime = ThisProcess().start_utime;
  s.size = replay_->size();
  s.num_demos = replay_->num_demos();
  s.capacity = config_.capacity;
  s.inserted_total = limiter_.inserted();
  s.sampled_total = rc.sampled;
  s.priority_updates_total = rc.priority_updates;
  s.stale_updates_total = rc.stale_updates;
  s.rejected_priorities_total = rc.rejected_priorities;
  s.refused_requests_total = counters_.refused_requests;
  int64_t dropped = counters_.rejected_batches + counters_.bad_requests;
  for (const char* channel : {"TRANSITIONS", "SAMPLE_REQUEST", "PRIORITY_UPDATE"}) {
    dropped += bus_.Stats(channel).decode_errors();
  }
  s.dropped_messages_total = dropped;
  s.mismatched_batches_total = counters_.mismatched_batches;
  s.log_failures_total = counters_.log_failures;
  s.skipped_batches_total = counters_.skipped_batches;
  s.replay_ratio = static_cast<float>(limiter_.ratio());
  s.inserts_blocked = inserts_blocked_;
  s.samples_blocked = samples_blocked_;
  s.max_priority = static_cast<float>(replay_->max_priority());
  s.first_sample_latency_ms = -1.0f;
  if (!first_sample_latency_ms_.empty()) {
    auto mid = first_sample_latency_ms_.begin() + static_cast<std::ptrdiff_t>(first_sample_latency_ms_.size() / 2);
    std::nth_element(first_sample_latency_ms_.begin(), mid, first_sample_latency_ms_.end());
    s.first_sample_latency_ms = *mid;
    first_sample_latency_ms_.clear();
  }
  return s;
}

void ReplayService::ReAckAll() {
  std::vector<ddpgfd_msgs::transition_ack_t> acks;
  {
    MutexLock lock(mutex_);
    for (const auto& entry : next_seq_) acks.push_back(MakeAck(entry.first));
  }
  for (const auto& ack : acks) reack_pub_->PublishBestEffort(ack);
}

void ReplayService::SaveSnapshot() const {
  if (config_.data_dir.empty()) return;
  try {
    SavePrioritySnapshot(config_.data_dir + "/priorities.snapshot", replay_->PrioritySnapshot());
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

void ReplayService::StatsLoop() {
  using Clock = std::chrono::steady_clock;
  const auto stats_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.stats_every_s));
  const auto snapshot_period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.snapshot_every_s));
  Clock::time_point next_stats = Clock::now(), next_snapshot = Clock::now() + snapshot_period;
  MutexLock lock(mutex_);
  while (!stop_) {
    lock.WaitUntil(stats_wake_, std::min(next_stats, next_snapshot));
    if (stop_) return;
    const auto now = Clock::now();
    if (now >= next_stats) {
      next_stats = now + stats_period;
      const ddpgfd_msgs::replay_stats_t s = MakeStats();
      lock.Unlock();
      stats_pub_->PublishBestEffort(s);
      ReAckAll();
      lock.Lock();
    }
    if (now >= next_snapshot) {
      next_snapshot = now + snapshot_period;
      lock.Unlock();
      SaveSnapshot();
      lock.Lock();
    }
  }
}

}  // namespace ddpgfd::replay
