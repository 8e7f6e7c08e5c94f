#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <functional>
#include <memory>
#include <optional>
#include <thread>
#include <string>
#include <vector>

#include "common/bus/bus.h"
#include "common/config/config_registry.h"
#include "common/mutex.h"
#include "common/process/heartbeat.h"
#include "core/policy.h"
#include "actor/robot_environment.h"
#include "core/reward_kind.h"
#include "sim/environment.h"

namespace ddpgfd::actor {

struct ActorServiceConfig {
  int32_t actor_id = 0;
  std::string env = "sim";        // sim: the task simulated in this process | robot: the arm through the gate (never_wait)
  RobotEnvironmentConfig robot;   // env=robot
  std::string task = "slot";
  core::RewardKind reward = core::RewardKind::kSparse;  // the reward that trains
  int64_t seed = 1;               // base of the episode seeds and the noise (DeriveSeed with actor_id)
  double noise = 0.3;             // std of the Gaussian action noise (evaluator: none)
  double noise_correlation = 0.0; // its step-to-step correlation rho (core/action_noise.h); 0: white, the paper's
  bool eval = false;              // evaluator: no noise, inserts nothing, reports only
  int32_t eval_episodes = 20;     // evaluator: episodes per weights version, then it waits for a newer one
  // A training actor's every k-th episode acts without noise and is reported
  // as an evaluation (its transitions still train: robot time is not wasted). 0: never.
  int32_t eval_every_episodes = 0;
  int32_t n_step = 10;
  double gamma = 0.97;
  bool initial_weights = false;   // act before any weights arrive, with untrained ones
  std::string policy_file;        // act with this policy file (`ddpgfd train`'s policy.nn) until newer weights arrive
  std::vector<int32_t> hidden{64, 64};  // their shape (initial_weights)
  // Batches in flight before a sim actor waits. 1: what the replay holds back
  // (its rate limiter holds inserts while the learner catches up) is data
  // from older policies, and learning waits for it: with 8, two actors on
  // slot swung from 100% to 0% and back (3 of 8 runs ended below 90%); with
  // 1, 6 of 6 held 100% from env step 1000 on (docs/RESULTS.md).
  int32_t max_unacked = 1;
  // Memory for unacknowledged batches (a never-wait actor keeps acting while
  // the replay server is away): over it, the oldest are dropped and counted.
  double max_unacked_mb = 1024;
  bool never_wait = false;        // robot actor: never waits for the replay (and the rate limiter)
  // Unacknowledged batches are resent at once when a new replay server shows
  // itself (another server_id in its acks), and after this long without any ack.
  double resend_after_s = 10.0;
  // A weights version more than this many past the one in use is refused and
  // counted (a forged 2^62 would otherwise shadow the learner for good); a
  // restarted learner jumps by at most its reservation block (1000).
  int64_t max_version_jump = 100000;
  int64_t max_env_steps = 0;      // stop after this many steps (0: until stopped)
  int64_t max_episodes = 0;       // stop after this many (finished, not aborted) episodes (0: until stopped)
  double stats_every_s = 1.0;
  // At exit: this process's own totals as JSON (env_steps, episodes, batches,
  // ...), for a launcher that must not trust what anyone can send on the bus.
  std::string summary_out;

  void Validate() const;  // throws StartupError naming the field
};

void RegisterActorServiceConfig(ConfigRegistry& registry, ActorServiceConfig& config);

// One environment (simulated, or the robot: RobotEnvironment) acting with the
// newest policy weights plus Gaussian noise:
// each episode becomes one transition batch (1-step and n-step fields,
// tagged with the weights version), streamed to the replay server and kept
// until acknowledged, resent after a replay restart; every episode is
// reported on EPISODE_REPORT. An evaluator acts without noise and sends
// nothing but reports.
class ActorService {
 public:
  ActorService(bus::Bus& bus, ActorServiceConfig config);  // throws StartupError
  ~ActorService();
  ActorService(const ActorService&) = delete;
  ActorService& operator=(const ActorService&) = delete;

  void Run() EXCLUDES(mutex_);  // until Stop() or max_env_steps
  void Stop() EXCLUDES(mutex_);

  int64_t env_steps() const { return env_steps_.load(); }
  int64_t batches_sent() const { return next_seq_; }
  int64_t aborted_episodes() const { return aborted_episodes_; }
  int64_t episodes() const { return episodes_; }
  int64_t successes() const { return successes_; }
  int64_t dropped_batches() const EXCLUDES(mutex_);
  int64_t refused_messages() const EXCLUDES(mutex_);  // weights and acks refused (see actor_stats_t)
  int64_t unacked_bytes() const EXCLUDES(mutex_);
  int64_t policy_version() const EXCLUDES(mutex_);
  int64_t acked_through() const EXCLUDES(mutex_);  // the newest seq the replay server acknowledged (-1: none)
  // Writes config.summary_out (if set), atomically: the totals above and
  // "recent", the outcomes of the last eval_episodes episodes. Run() writes
  // it with every ACTOR_STATS and at its end: the launcher reads its own
  // children's files for progress, the curve and its summary, never telemetry.
  void WriteSummary() const EXCLUDES(mutex_);
  // Beaten by Run() on every step and in every wait (the robot's included):
  // the systemd watchdog's evidence that the actor's loop runs.
  const Heartbeat& heartbeat() const { return heartbeat_; }

 private:
  static int64_t NewStreamId();  // random, positive
  void OnWeights(const ddpgfd_msgs::policy_weights_t& m) EXCLUDES(mutex_);
  void OnAck(const ddpgfd_msgs::transition_ack_t& ack) EXCLUDES(mutex_);
  void Refused(const std::string& what) REQUIRES(mutex_);  // counted, logged at powers of two
  void SendBatch(ddpgfd_msgs::transition_batch_t batch) EXCLUDES(mutex_);
  // Publishes a batch: at once (sim actors), or through the sender thread (never_wait).
  void Publish(ddpgfd_msgs::transition_batch_t batch) EXCLUDES(mutex_);
  void SendLoop() EXCLUDES(mutex_);
  // Waits while max_unacked batches are out (sim actors); resends stale ones.
  // `while_waiting` runs about every 100 ms while it waits (the actor's
  // telemetry: an actor held by the replay server's rate limiter is waiting,
  // not silent). Stale: no ack progress for `resend_after_s` (negative: the
  // config's).
  void ServiceWindow(bool wait, const std::function<void()>& while_waiting = {}, double resend_after_s = -1)
      EXCLUDES(mutex_);
  void PublishStats(double steps_per_s, bool waiting) EXCLUDES(mutex_);

  bus::Bus& bus_;
  ActorServiceConfig config_;
  Heartbeat heartbeat_;  // before env_: the robot environment beats it too
  std::unique_ptr<sim::Environment> env_;

  // Shared with the bus threads that deliver weights and acks; the rest
  // belongs to the thread in Run().
  mutable Mutex mutex_;
  std::condition_variable wake_;
  bool stop_ GUARDED_BY(mutex_) = false;
  std::shared_ptr<const core::Policy> policy_ GUARDED_BY(mutex_);  // newest weights
  std::map<int64_t, ddpgfd_msgs::transition_batch_t> unacked_ GUARDED_BY(mutex_);  // seq -> batch
  int64_t acked_through_ GUARDED_BY(mutex_) = -1;
  int64_t unacked_bytes_ GUARDED_BY(mutex_) = 0;  // their encoded sizes
  int64_t dropped_batches_ GUARDED_BY(mutex_) = 0;
  int64_t server_id_ GUARDED_BY(mutex_) = 0;  // of the replay server that acknowledged last
  int64_t last_ack_progress_ns_ GUARDED_BY(mutex_) = 0;
  int64_t sent_through_ GUARDED_BY(mutex_) = -1;  // the newest seq sent: acks beyond it are forged
  int64_t refused_messages_ GUARDED_BY(mutex_) = 0;  // weights and acks
  std::deque<ddpgfd_msgs::transition_batch_t> outbox_ GUARDED_BY(mutex_);  // never_wait: for the sender thread
  bool sender_stop_ GUARDED_BY(mutex_) = false;
  std::condition_variable outbox_wake_;

  std::atomic<int64_t> env_steps_{0};
  struct Outcome {
    bool success;
    double sparse_return, shaped_return, final_shaped;
  };
  std::deque<Outcome> recent_;  // the last eval_episodes reported episodes
  // A training (robot) actor's noise-free episodes, every
  // eval_every_episodes-th: (end utime, success), the newest 10000. (An
  // evaluator's are all noise-free: "recent" holds its last ones.)
  std::deque<std::pair<int64_t, bool>> noise_free_;
  int64_t episodes_ = 0;
  int64_t aborted_episodes_ = 0;
  int64_t successes_ = 0;  // not data (robot: a gate fault or restart, stale state)
  // This process's stream: random, so a restarted actor (the same id) never
  // continues or collides with its earlier stream, whose seqs also ran from 0.
  const int64_t stream_id_ = NewStreamId();
  int64_t next_seq_ = 0;
  int64_t transitions_sent_ = 0;
  // None for an evaluator: it inserts nothing (and its DDS Security role may not).
  std::optional<bus::Publisher<ddpgfd_msgs::transition_batch_t>> batch_pub_;
  bus::Publisher<ddpgfd_msgs::episode_report_t> report_pub_;
  bus::Publisher<ddpgfd_msgs::actor_stats_t> stats_pub_;
  int64_t report_seq_ = 0, stats_seq_ = 0;
  std::thread sender_;  // never_wait only
  std::vector<bus::Subscription> subscriptions_;  // last: they go first
};

}  // namespace ddpgfd::actor
