// ReplayService, ingest thread: batches from actors are stored once per
// (actor_id, stream_id, seq), in order, logged, and then acknowledged --
// with durable_acks, only after the log is synced to disk: group commit,
// one fdatasync for every batch taken since the last, when no more are
// waiting (or kMaxGroup were taken, or the rate limiter is about to hold
// the next one).
#include <spdlog/spdlog.h>

#include <set>

#include "replay_server/replay_service.h"

namespace ddpgfd::replay {

namespace {
constexpr size_t kMaxGroup = 256;  // batches per fdatasync at most: acks wait no longer than that
}  // namespace

void ReplayService::IngestLoop() {
  std::vector<Transition> transitions;
  std::vector<ReplayKey> keys;
  const bool durable = log_ && config_.durable_acks;
  std::set<StreamKey> unsynced;  // streams with batches logged but not yet synced (durable only)
  size_t group = 0;              // batches taken since the last sync
  bool commit_now = false;
  std::vector<ddpgfd_msgs::transition_ack_t> acks;
  int64_t failed_syncs_said = 0;
  MutexLock lock(mutex_);
  while (true) {
    if (!unsynced.empty() && (commit_now || stop_ || pending_batches_.empty() || group >= kMaxGroup)) {
      lock.Unlock();
      const Status synced = log_->Sync();
      if (synced.ok()) CompactLog();
      lock.Lock();
      acks.clear();
      if (synced.ok()) {
        counters_.log_syncs++;
        for (const StreamKey& s : unsynced) {
          durable_seq_[s] = next_seq_[s];
          acks.push_back(MakeAck(s));
        }
      } else if (counters_.sync_failures++ == failed_syncs_said) {
        spdlog::error("{}; {} batches are not acknowledged until a sync succeeds (the actors resend)", synced.message(),
                      group);
      }
      if (synced.ok()) failed_syncs_said = counters_.sync_failures;
      unsynced.clear();
      group = 0;
      commit_now = false;
      lock.Unlock();
      for (const auto& ack : acks) PublishAck(ack);
      lock.Lock();
      continue;
    }
    while (!stop_ && pending_batches_.empty()) {
      ingest_heartbeat_.Beat();
      lock.WaitFor(ingest_wake_, kIdleBeat);
    }
    ingest_heartbeat_.Beat();
    if (stop_) return;
    ddpgfd_msgs::transition_batch_t batch = std::move(pending_batches_.front());
    pending_batches_.pop_front();
    // A stream this server has never stored anything from starts at seq 0,
    // as every stream does: a later batch that arrives first (the actor ran
    // while this server was away) waits for the ones before it, which the
    // actor resends when it sees this server's acknowledgements.
    const StreamKey stream{batch.actor_id, batch.stream_id};
    int64_t& next = next_seq_.try_emplace(stream, 0).first->second;
    // What the actor no longer holds (an earlier server without a data
    // directory acknowledged it, or the actor dropped it over its budget)
    // can never come: skip to the oldest it holds, never past this batch.
    if (batch.first_unacked_seq > next && batch.first_unacked_seq <= batch.seq) {
      spdlog::warn("actor {} stream {}: batches {}..{} are no longer held by the actor; skipped", batch.actor_id,
                   batch.stream_id, next, batch.first_unacked_seq - 1);
      counters_.skipped_batches += batch.first_unacked_seq - next;
      next = batch.first_unacked_seq;
    }
    const int64_t expected = next;
    if (batch.seq < expected) {
      counters_.duplicate_batches++;
      if (durable) {  // acknowledged again once what it is acknowledged with is on disk
        unsynced.insert(stream);
        ++group;
        continue;
      }
      const ddpgfd_msgs::transition_ack_t ack = MakeAck(stream);
      lock.Unlock();
      PublishAck(ack);
      lock.Lock();
      continue;
    }
    if (batch.seq > expected) {
      counters_.out_of_order_batches++;
      continue;
    }
    // Conversion, storing and logging run unlocked, so sampling never waits for them.
    lock.Unlock();
    const Status converted = Convert(batch, &transitions);
    if (!converted.ok()) {
      spdlog::warn("actor {} batch {}: {}; dropped", batch.actor_id, batch.seq, converted.message());
      transitions.clear();
    }
    lock.Lock();
    if (converted.ok() && !batch.never_wait) {
      const auto n = static_cast<int64_t>(transitions.size());
      if (!unsynced.empty() && !limiter_.CanInsert(n)) {
        // The limiter will hold this one: first acknowledge those before it.
        pending_batches_.push_front(std::move(batch));
        commit_now = true;
        continue;
      }
      inserts_blocked_ = !limiter_.CanInsert(n);
      while (!stop_ && !limiter_.CanInsert(n)) {
        ingest_heartbeat_.Beat();  // held back by the rate limiter: alive
        lock.WaitFor(ingest_wake_, kIdleBeat);
      }
      inserts_blocked_ = false;
      if (stop_) return;
    }
    lock.Unlock();
    // Logged (refused ones too, for their seq) before it is stored or
    // acknowledged: a batch the log refused (disk full) is neither, and its
    // resend is stored once.
    const Status logged = log_ ? log_->Append(batch) : Status::Ok();
    if (logged.ok() && log_ && !durable) CompactLog();
    keys.clear();
    if (logged.ok()) {
      for (const auto& t : transitions) keys.push_back(replay_->Add(t));
    }
    lock.Lock();
    for (const ReplayKey& key : keys) {
      const auto i = static_cast<size_t>(key.slot);
      if (sent_utime_.size() <= i) {
        sent_utime_.resize(i + 1, 0);
        sampled_once_.resize(i + 1, 1);
      }
      sent_utime_[i] = batch.utime;
      sampled_once_[i] = 0;
    }
    if (!logged.ok()) {
      // Once per outage, not per batch: the actors resend until there is space.
      if (counters_.log_failures++ == logged_failures_) {
        spdlog::error("{}; batch {} of actor {} is not acknowledged (the actors resend; samples are still served)",
                      logged.message(), batch.seq, batch.actor_id);
      }
      continue;
    }
    if (counters_.log_failures > logged_failures_) {
      spdlog::info("the transition log takes batches again ({} refused meanwhile)", counters_.log_failures - logged_failures_);
      logged_failures_ = counters_.log_failures;
    }
    limiter_.Inserted(static_cast<int64_t>(transitions.size()));
    if (converted.ok()) {
      counters_.batches_stored++;
      counters_.transitions_stored += static_cast<int64_t>(transitions.size());
    } else {
      counters_.rejected_batches++;
      if (converted.code() == Status::Code::kMismatch) counters_.mismatched_batches++;
    }
    next_seq_[stream] = batch.seq + 1;
    if (samples_blocked_) sample_wake_.notify_one();  // the sampler may go on
    if (durable) {
      unsynced.insert(stream);
      ++group;
      continue;
    }
    const ddpgfd_msgs::transition_ack_t ack = MakeAck(stream);
    lock.Unlock();
    PublishAck(ack);
    lock.Lock();
  }
}

void ReplayService::CompactLog() {
  const int64_t before = log_->size_bytes();
  const StatusOr<bool> compacted =
      log_->CompactIfLarge(config_.capacity, static_cast<int64_t>(config_.log_compact_min_mb * 1024 * 1024));
  if (!compacted.ok()) {
    spdlog::warn("{}", compacted.status().message());
  } else if (*compacted) {
    spdlog::info("compacted the transition log from {} to {} bytes (what the replay's {} agent transitions came from)",
                 before, log_->size_bytes(), config_.capacity);
  }
}

}  // namespace ddpgfd::replay
