#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "common/bus/bus.h"
#include "common/config/config_registry.h"
#include "learner/checkpoint.h"
#include "learner/ddpgfd_update.h"
#include "common/mutex.h"
#include "common/process/heartbeat.h"
#include "core/observation_normalizer.h"
#include "core/sampled_batch.h"
#include "nn/compute_thread_tuner.h"

namespace ddpgfd::learner {

struct LearnerServiceConfig {
  int32_t learner_id = 0;
  int32_t batch = 64;
  double beta = 1.0;                // importance-sampling exponent
  int32_t requests_in_flight = 2;   // sample requests kept outstanding (pipelining)
  // Minibatches per sample request: the server answers with this many
  // minibatches in one message (each one sample for the rate limiter) and the
  // learner returns their priorities in one message, so the per-message costs
  // (wake-ups, DDS, encoding) are paid once per this many updates.
  int32_t batches_per_request = 32;  // bench/run stack: 8 -> ~0.8, 32 -> ~0.9-1.0 of one process
  int32_t pretrain_updates = 500;   // demonstration-only updates before training
  bool pretrain_critic_only = false;
  int32_t publish_every = 100;      // K: updates between weight publications
  std::string checkpoint_dir;       // "" : no checkpoints, no resume
  double checkpoint_every_s = 60.0; // T
  std::string policy_out;           // written at shutdown: normalizer, actor, critic (policy.nn)
  int64_t max_updates = 0;          // stop after this many updates (0: until stopped)
  double request_timeout_s = 2.0;   // resend what is in flight after hearing nothing this long
  double stats_every_s = 1.0;
  // Up to this many threads for the network products, the count picked by
  // measurement (nn/compute_thread_tuner.h); 1: one, reproducibly.
  int32_t threads = 1;

  void Validate() const;  // throws StartupError naming the field
};

void RegisterLearnerServiceConfig(ConfigRegistry& registry, LearnerServiceConfig& config);

// The learner as a process (DESIGN.md): k pre-training updates on
// demonstrations, then DDPGfD updates on minibatches it keeps
// requests_in_flight requests ahead for; new priorities back to the replay;
// versioned weights (with the observation normaliser) every K updates on the
// transient-local POLICY_WEIGHTS channel; checkpoints every T seconds and at
// the end; resumes from the latest checkpoint in checkpoint_dir.
class LearnerService {
 public:
  LearnerService(bus::Bus& bus, LearnerServiceConfig config, const DdpgfdConfig& learner_config,
                 core::ObservationNormalizer normalizer);  // throws StartupError
  ~LearnerService();
  LearnerService(const LearnerService&) = delete;
  LearnerService& operator=(const LearnerService&) = delete;

  // Learns until Stop() or max_updates; then checkpoints and writes policy_out.
  void Run() EXCLUDES(mutex_);
  void Stop() EXCLUDES(mutex_);

  int64_t updates() const { return learner_.updates(); }
  int64_t policy_version() const { return version_.load(); }
  bool resumed() const { return resumed_; }
  // Beaten by every pass of Run() (it waits at most 100 ms per pass): the
  // systemd watchdog's evidence that the learner's loop runs.
  const Heartbeat& heartbeat() const { return heartbeat_; }

 private:
  void OnResponse(const ddpgfd_msgs::sample_response_t& response) EXCLUDES(mutex_);
  struct InFlight {
    bool demos_only = false;
    int32_t num_batches = 1;
  };
  void SendRequest(bool demos_only, int32_t num_batches) EXCLUDES(mutex_);
  void Publish(int64_t request_id, const InFlight& what);
  // Updates on the minibatches of one OK response; false when its items are unusable.
  bool Learn(const ddpgfd_msgs::sample_response_t& response, const InFlight& what);
  void ResendInFlight() EXCLUDES(mutex_);
  void PublishWeights();
  void PublishStats(double updates_per_s, bool pretraining) EXCLUDES(mutex_);
  void Checkpoint();
  // Items [first, first + count) of a response -> a normalised minibatch in
  // sample_; an error when the items are unusable (sizes, non-finite values,
  // built with another gamma than this learner's).
  Status ToBatch(const ddpgfd_msgs::sample_response_t& response, int first, int count);

  bus::Bus& bus_;
  LearnerServiceConfig config_;
  DdpgfdLearner learner_;
  nn::ComputeThreadTuner thread_tuner_;  // the learning thread's
  core::ObservationNormalizer normalizer_;
  VersionReservation versions_;
  std::atomic<int64_t> version_{-1};
  bool pretrained_ = false;
  bool resumed_ = false;
  int64_t pretrain_done_ = 0;

  // Shared with the bus thread that delivers responses; the rest belongs to
  // the thread in Run().
  Mutex mutex_;
  std::condition_variable wake_;
  bool stop_ GUARDED_BY(mutex_) = false;
  std::deque<ddpgfd_msgs::sample_response_t> responses_ GUARDED_BY(mutex_);
  std::map<int64_t, InFlight> in_flight_ GUARDED_BY(mutex_);  // by request id
  int64_t next_request_id_ GUARDED_BY(mutex_) = 0;

  core::SampledBatch sample_;
  core::Transition scratch_;
  std::vector<double> priorities_;
  UpdateMetrics last_;
  bus::Publisher<ddpgfd_msgs::sample_request_t> request_pub_;
  bus::Publisher<ddpgfd_msgs::priority_update_t> priority_pub_;
  bus::Publisher<ddpgfd_msgs::policy_weights_t> weights_pub_;
  bus::Publisher<ddpgfd_msgs::learner_stats_t> stats_pub_;
  int64_t request_seq_ = 0, priority_seq_ = 0, weights_seq_ = 0, stats_seq_ = 0;
  int64_t bad_responses_ = 0;
  int64_t bad_batches_ = 0;  // minibatches skipped: unusable items
  Heartbeat heartbeat_;
  bus::Subscription response_sub_;  // last: goes first
};

}  // namespace ddpgfd::learner
