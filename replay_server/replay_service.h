#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/bus/bus.h"
#include "common/config/config_registry.h"
#include "common/mutex.h"
#include "common/process/heartbeat.h"
#include "common/status.h"
#include "core/reward_kind.h"
#include "replay_server/prioritized_replay.h"
#include "replay_server/rate_limiter.h"
#include "replay_server/replay_log.h"

namespace ddpgfd::replay {

struct ReplayServiceConfig {
  std::vector<std::string> demos;  // demonstration logs (ddpgfd demos), loaded at start, kept forever
  std::string task;                // the demonstrations must be of this task ("" any)
  int32_t obs_dim = 0;             // 0: from the demonstrations
  int32_t act_dim = 0;
  // The n and gamma this server trains with: the demonstrations' n-step
  // fields are rebuilt with them, and actors' batches built with others are
  // refused (and counted). Their reward is the one this run trains on.
  int32_t n_step = 10;
  double gamma = 0.97;
  core::RewardKind reward = core::RewardKind::kSparse;
  int64_t capacity = 1'000'000;  // agent transitions kept (FIFO)
  double alpha = 0.3;
  double demo_fraction = 0.0;    // not the paper's: each batch's share of demonstrations (0: one draw over both)
  int64_t seed = 1;              // the sampler's stream: DeriveSeed(seed, "replay-sampler")
  RateLimiterConfig rate_limiter;
  // Persistence: DIR/transitions.lcmlog (every ingested batch) and
  // DIR/priorities.snapshot (every snapshot_every_s). "" keeps nothing.
  std::string data_dir;
  // Acknowledge a batch only once the transition log is synced to disk
  // (fdatasync, one per group of batches taken together). false: acks once
  // the kernel has the write (survives kill -9, not power loss) and a sync
  // every second.
  bool durable_acks = true;
  // Bounded disk: transitions.lcmlog is compacted (ReplayLog::CompactIfLarge)
  // to the batches still held once it is this large and more than twice them.
  double log_compact_min_mb = 64;
  double snapshot_every_s = 10.0;
  double stats_every_s = 1.0;
  // Bounds on what others send (checked whoever sent it: the training bus is
  // not authenticated): batches with values beyond them, and priorities above
  // max_priority, are refused and counted. Actions are the policy's, in [-1, 1].
  double max_abs_obs = 1e6;
  double max_abs_reward = 1e4;
  double max_priority = 1e6;
  // Sample requests queued per learner id, and in all: more are refused and
  // counted (a flood would otherwise starve the learner and grow memory).
  int32_t max_pending_requests_per_learner = 8;
  int32_t max_pending_requests = 64;

  void Validate() const;  // throws StartupError naming the field
};

void RegisterReplayServiceConfig(ConfigRegistry& registry, ReplayServiceConfig& config);

// One actor process's stream of batches: seqs run from 0 within it.
struct StreamKey {
  int32_t actor_id = 0;
  int64_t stream_id = 0;
  auto operator<=>(const StreamKey&) const = default;
};

struct ReplayServiceCounters {
  int64_t batches_stored = 0;
  int64_t transitions_stored = 0;
  int64_t duplicate_batches = 0;     // (actor, stream, seq) already held: acknowledged again, not stored
  int64_t out_of_order_batches = 0;  // a gap before them: the actor resends in order
  int64_t rejected_batches = 0;      // failed validation (sizes, non-finite values, n / gamma)
  int64_t mismatched_batches = 0;    // of those: built with another n or gamma than this server's
  int64_t bad_requests = 0;
  int64_t refused_requests = 0;      // over max_pending_requests(_per_learner): dropped, never answered
  int64_t responses = 0;
  int64_t priority_updates = 0;
  int64_t log_failures = 0;          // appends the transition log refused (disk full): not stored, not acknowledged
  int64_t skipped_batches = 0;       // seqs an actor no longer held (first_unacked_seq): they can never arrive
  int64_t log_syncs = 0;             // group commits: one fdatasync, then the group's acknowledgements
  int64_t sync_failures = 0;         // fdatasync failed: the group's acknowledgements withheld (actors resend)
};

// The standalone prioritized replay (DESIGN.md): demonstrations loaded at
// start; agent transitions ingested from any number of actors over DDS, each
// batch stored exactly once per (actor_id, stream_id, seq), logged and then
// acknowledged; a stream this server has not seen starts at seq 0 (never at
// the first seq that happens to arrive: what came before it would be lost);
// pipelined sample requests answered in order with their request id; priority
// updates applied; a rate limiter holding the replay ratio; stats on LCM.
// After kill -9, a new service on the same data_dir holds every batch it had
// acknowledged (with the snapshot's priorities) and the actors resend the rest.
//
// Three threads share the state under mutex_: ingest (replay_ingest.cc),
// sampling (replay_sampling.cc), stats and snapshots (replay_stats.cc). Each
// does its slow work (conversion, sampling, disk, publishing) unlocked.
class ReplayService {
 public:
  ReplayService(bus::Bus& bus, ReplayServiceConfig config);  // throws StartupError
  ~ReplayService();  // stops the threads, writes a last snapshot
  ReplayService(const ReplayService&) = delete;
  ReplayService& operator=(const ReplayService&) = delete;

  ReplayServiceCounters counters() const EXCLUDES(mutex_);
  int64_t size() const { return replay_->size(); }
  int64_t num_demos() const { return replay_->num_demos(); }
  int64_t restored_batches() const { return restored_batches_; }
  // Next expected seq per stream (what it has acknowledged + 1).
  std::map<StreamKey, int64_t> next_seqs() const EXCLUDES(mutex_);
  // True when the ingest and the sampling loop both ran within max_age_us
  // (idle, each beats every kIdleBeat): the systemd watchdog's evidence.
  bool LoopsAlive(int64_t max_age_us) const {
    return ingest_heartbeat_.age_us() < max_age_us && sample_heartbeat_.age_us() < max_age_us;
  }

 private:
  static constexpr std::chrono::milliseconds kIdleBeat{200};
  void LoadDemos();
  void RestoreFromDisk();
  void Restore(const ddpgfd_msgs::transition_batch_t& batch) EXCLUDES(mutex_);
  void OnBatch(const ddpgfd_msgs::transition_batch_t& batch) EXCLUDES(mutex_);
  void OnRequest(const ddpgfd_msgs::sample_request_t& request) EXCLUDES(mutex_);
  void OnPriorities(const ddpgfd_msgs::priority_update_t& update) EXCLUDES(mutex_);
  void IngestLoop() EXCLUDES(mutex_);
  void CompactLog() EXCLUDES(mutex_);  // ingest thread
  void SampleLoop() EXCLUDES(mutex_);
  void StatsLoop() EXCLUDES(mutex_);
  // Validates and converts (sizes, finiteness, this server's n and gamma, no
  // demonstrations from actors).
  Status Convert(const ddpgfd_msgs::transition_batch_t& batch, std::vector<Transition>* out) const;
  Status WithinBounds(const Transition& t) const;  // max_abs_obs, actions in [-1, 1], max_abs_reward
  // The acknowledgement of everything stored from a stream; published
  // outside the lock.
  ddpgfd_msgs::transition_ack_t MakeAck(const StreamKey& stream) REQUIRES(mutex_);
  void PublishAck(const ddpgfd_msgs::transition_ack_t& ack) EXCLUDES(mutex_);
  // Every known stream's acknowledgement again (stats thread), so actors learn
  // of a restarted server (a new server_id) and resend what it lacks.
  void ReAckAll() EXCLUDES(mutex_);
  ddpgfd_msgs::replay_stats_t MakeStats() REQUIRES(mutex_);
  void SaveSnapshot() const EXCLUDES(mutex_);

  bus::Bus& bus_;
  ReplayServiceConfig config_;
  int64_t server_id_;
  std::unique_ptr<PrioritizedReplay> replay_;  // thread-safe on its own
  std::unique_ptr<ReplayLog> log_;             // ingest thread only (and the constructor)
  int64_t restored_batches_ = 0;

  mutable Mutex mutex_;
  // One per loop: a wake-up is a context switch, and in a VM an expensive one.
  std::condition_variable ingest_wake_, sample_wake_, stats_wake_;
  bool stop_ GUARDED_BY(mutex_) = false;
  RateLimiter limiter_ GUARDED_BY(mutex_);
  std::deque<ddpgfd_msgs::transition_batch_t> pending_batches_ GUARDED_BY(mutex_);
  std::deque<ddpgfd_msgs::sample_request_t> pending_requests_ GUARDED_BY(mutex_);
  std::map<StreamKey, int64_t> next_seq_ GUARDED_BY(mutex_);  // per stream
  // With durable_acks: per stream, the next seq not yet synced to disk; what
  // acknowledgements say (ingest and re-acks alike).
  std::map<StreamKey, int64_t> durable_seq_ GUARDED_BY(mutex_);
  ReplayServiceCounters counters_ GUARDED_BY(mutex_);
  int64_t logged_failures_ GUARDED_BY(mutex_) = 0;  // log_failures when the log last took a batch
  bool inserts_blocked_ GUARDED_BY(mutex_) = false;
  bool samples_blocked_ GUARDED_BY(mutex_) = false;
  // Per agent slot: when its batch was sent (actor's utime), and whether it
  // has been sampled since; latencies of first samplings in this interval.
  std::vector<int64_t> sent_utime_ GUARDED_BY(mutex_);
  std::vector<uint8_t> sampled_once_ GUARDED_BY(mutex_);
  std::vector<float> first_sample_latency_ms_ GUARDED_BY(mutex_);
  int64_t ack_seq_ GUARDED_BY(mutex_) = 0;

  // Each publisher belongs to one thread (they reuse their buffers).
  std::unique_ptr<bus::Publisher<ddpgfd_msgs::transition_ack_t>> ack_pub_;       // ingest thread
  std::unique_ptr<bus::Publisher<ddpgfd_msgs::sample_response_t>> response_pub_; // sample thread
  std::unique_ptr<bus::Publisher<ddpgfd_msgs::replay_stats_t>> stats_pub_;       // stats thread
  std::unique_ptr<bus::Publisher<ddpgfd_msgs::transition_ack_t>> reack_pub_;     // stats thread
  int64_t response_seq_ = 0;  // sample thread
  int64_t stats_seq_ = 0;     // stats thread
  Heartbeat ingest_heartbeat_, sample_heartbeat_;
  std::thread ingest_thread_, sample_thread_, stats_thread_;
  std::vector<bus::Subscription> subscriptions_;  // last: they go first
};

}  // namespace ddpgfd::replay
