#include "learner/learner_service.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "msgs/policy_weights.h"
#include "msgs/sample_message.h"
#include "common/config/config_checks.h"
#include "common/error.h"
#include "common/time.h"
#include "nn/param_file.h"
#include "nn/isa_kernels.h"
#include "common/process/process_identity.h"

namespace ddpgfd::learner {

using Clock = std::chrono::steady_clock;

void LearnerServiceConfig::Validate() const {
  if (batch < 1 || batch > 65536) throw StartupError("batch: must be in [1, 65536]");
  if (!(beta >= 0.0 && beta <= 1.0)) throw StartupError("beta: must be in [0, 1]");
  if (requests_in_flight < 1 || requests_in_flight > 64) throw StartupError("requests_in_flight: must be in [1, 64]");
  if (batches_per_request < 1 || batches_per_request > 64) throw StartupError("batches_per_request: must be in [1, 64]");
  if (static_cast<int64_t>(batch) * batches_per_request > 65536) {
    throw StartupError("batches_per_request: batch x batches_per_request must be <= 65536 items");
  }
  if (pretrain_updates < 0) throw StartupError("pretrain_updates: must be >= 0");
  if (publish_every < 1) throw StartupError("publish_every: must be >= 1");
  if (threads < 1 || threads > 256) throw StartupError("threads: must be in [1, 256]");
  RequireSeconds("checkpoint_every_s", checkpoint_every_s);
  if (max_updates < 0) throw StartupError("max_updates: must be >= 0");
  RequireSeconds("request_timeout_s", request_timeout_s);
  RequireSeconds("stats_every_s", stats_every_s);
  // Outputs now, not at the first checkpoint or at shutdown.
  if (!checkpoint_dir.empty()) RequireWritableDirectory("checkpoint_dir", checkpoint_dir);
  if (!policy_out.empty()) RequireWritableFileDirectory("policy_out", policy_out);
}

void RegisterLearnerServiceConfig(ConfigRegistry& r, LearnerServiceConfig& c) {
  r.Add("learner_id", &c.learner_id, "this learner's id in its messages");
  r.Add("batch", &c.batch, "minibatch size");
  r.Add("beta", &c.beta, "importance-sampling exponent");
  r.Add("requests_in_flight", &c.requests_in_flight, "sample requests kept outstanding");
  r.Add("batches_per_request", &c.batches_per_request, "minibatches the replay server sends per sample request");
  r.Add("pretrain_updates", &c.pretrain_updates, "demonstration-only updates before training");
  r.Add("pretrain_critic_only", &c.pretrain_critic_only, "pre-training steps the critic only");
  r.Add("publish_every", &c.publish_every, "K: updates between weight publications");
  r.Add("checkpoint_dir", &c.checkpoint_dir, "checkpoints (and resume) directory; empty: none");
  r.Add("checkpoint_every_s", &c.checkpoint_every_s, "T: seconds between checkpoints");
  r.Add("policy_out", &c.policy_out, "policy file written at shutdown (normalizer, actor, critic)");
  r.Add("max_updates", &c.max_updates, "stop after this many updates (0: until stopped)");
  r.Add("request_timeout_s", &c.request_timeout_s, "resend in-flight sample requests after this long without an answer");
  r.Add("stats_every_s", &c.stats_every_s, "seconds between LEARNER_STATS messages");
  r.Add("threads", &c.threads,
        "threads for the network products: up to this many, the fastest count, measured again every 10-80 s; 1: one");
}

LearnerService::LearnerService(bus::Bus& bus, LearnerServiceConfig config, const DdpgfdConfig& learner_config,
                               core::ObservationNormalizer normalizer)
    : bus_(bus),
      config_((config.Validate(), std::move(config))),
      learner_(learner_config),
      thread_tuner_(config_.threads),
      normalizer_(std::move(normalizer)),
      versions_(config_.checkpoint_dir),
      request_pub_(bus.MakePublisher(bus::kSampleRequest)),
      priority_pub_(bus.MakePublisher(bus::kPriorityUpdate)),
      weights_pub_(bus.MakePublisher(bus::kPolicyWeights)),
      stats_pub_(bus.MakePublisher(bus::kLearnerStats)) {
  spdlog::info("network kernels: {}", nn::DescribeKernels());
  if (!config_.checkpoint_dir.empty()) {
    if (const auto c = LoadCheckpoint(config_.checkpoint_dir, learner_, normalizer_)) {
      resumed_ = true;
      pretrained_ = c->pretrained;
      version_ = c->policy_version;
      spdlog::info("resumed from {} at update {} (weights version {})", config_.checkpoint_dir, c->updates,
                   c->policy_version);
    }
  }
  if (config_.pretrain_updates == 0) pretrained_ = true;
  response_sub_ = bus_.Subscribe<ddpgfd_msgs::sample_response_t>(bus::kSampleResponse,
                                                            [this](const auto& r) { OnResponse(r); });
}

LearnerService::~LearnerService() { response_sub_.reset(); }

void LearnerService::Stop() {
  {
    MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
}

void LearnerService::OnResponse(const ddpgfd_msgs::sample_response_t& response) {
  {
    MutexLock lock(mutex_);
    if (in_flight_.find(response.request_id) == in_flight_.end()) return;  // another learner's, or answered twice
    responses_.push_back(response);
  }
  wake_.notify_all();
}

void LearnerService::Publish(int64_t request_id, const InFlight& what) {
  ddpgfd_msgs::sample_request_t r{};
  r.utime = NowUtime();
  r.seq = request_seq_++;
  r.learner_id = config_.learner_id;
  r.request_id = request_id;
  r.batch_size = config_.batch;
  r.num_batches = what.num_batches;
  r.beta = static_cast<float>(config_.beta);
  r.learner_step = learner_.updates();
  r.demos_only = what.demos_only;
  if (Status s = request_pub_.Publish(r); !s.ok()) spdlog::warn("sample request: {}", s.message());
}

void LearnerService::SendRequest(bool demos_only, int32_t num_batches) {
  const InFlight what{demos_only, num_batches};
  int64_t id;
  {
    MutexLock lock(mutex_);
    id = next_request_id_++;
    in_flight_[id] = what;
  }
  Publish(id, what);
}

void LearnerService::ResendInFlight() {
  std::map<int64_t, InFlight> copy;
  {
    MutexLock lock(mutex_);
    copy = in_flight_;
  }
  for (const auto& [id, what] : copy) Publish(id, what);
}

Status LearnerService::ToBatch(const ddpgfd_msgs::sample_response_t& response, int first, int count) {
  const auto& c = learner_.config();
  if (Status s = msgs::SampleItemsToBatch(response, first, count, c.obs_dim, c.act_dim, &sample_, scratch_); !s.ok()) {
    return s;
  }
  // The 1-step target discounts with this learner's gamma, the n-step one with
  // the item's gamma^n: both must come from the same gamma.
  for (int i = 0; i < count; ++i) {
    if (std::abs(sample_.batch.gamma[i] - c.gamma) > 1e-6f) {
      return Status::Error(Status::Code::kMismatch, "an item built with gamma " + std::to_string(sample_.batch.gamma[i]) +
                                                        " where this learner's is " + std::to_string(c.gamma));
    }
  }
  normalizer_.ApplyToBatch(sample_.batch);
  return Status::Ok();
}

void LearnerService::PublishWeights() {
  const int64_t version = versions_.Next();
  auto m = msgs::ToWeightsMessage(learner_.actor(), normalizer_, version, learner_.updates());
  m.seq = weights_seq_++;
  if (Status s = weights_pub_.Publish(m); !s.ok()) spdlog::warn("weights: {}", s.message());
  version_ = version;
}

void LearnerService::PublishStats(double updates_per_s, bool pretraining) {
  ddpgfd_msgs::learner_stats_t s{};
  s.utime = NowUtime();
  s.seq = stats_seq_++;
  s.learner_id = config_.learner_id;
  s.host = ThisProcess().host;
  s.pid = ThisProcess().pid;
  s.start_utime = ThisProcess().start_utime;
  s.learner_step = learner_.updates();
  s.pretraining = pretraining;
  s.policy_version = version_.load();
  s.updates_per_s = static_cast<float>(updates_per_s);
  s.critic_loss = static_cast<float>(last_.critic_loss);
  s.actor_loss = static_cast<float>(last_.actor_loss);
  s.mean_q = static_cast<float>(last_.mean_q);
  s.mean_abs_td = static_cast<float>(last_.mean_abs_td);
  s.demo_fraction = static_cast<float>(last_.demo_fraction);
  {
    MutexLock lock(mutex_);
    s.requests_in_flight = static_cast<int32_t>(in_flight_.size());
  }
  stats_pub_.PublishBestEffort(s);
}

void LearnerService::Checkpoint() {
  if (config_.checkpoint_dir.empty()) return;
  try {
    SaveCheckpoint(config_.checkpoint_dir, learner_, normalizer_, {learner_.updates(), version_.load(), pretrained_});
  } catch (const std::exception& e) {
    spdlog::error("checkpoint: {}", e.what());
  }
}

bool LearnerService::Learn(const ddpgfd_msgs::sample_response_t& response, const InFlight& what) {
  const int batch = config_.batch;
  if (response.num_items != batch * what.num_batches || static_cast<size_t>(response.num_items) != response.items.size()) {
    return false;
  }
  ddpgfd_msgs::priority_update_t u{};
  u.learner_id = config_.learner_id;
  u.request_id = response.request_id;
  u.keys.reserve(static_cast<size_t>(response.num_items));
  u.priorities.reserve(static_cast<size_t>(response.num_items));
  bool usable = true;
  for (int b = 0; b < what.num_batches; ++b) {
    if (config_.max_updates > 0 && learner_.updates() >= config_.max_updates) break;
    // Minibatches with a non-finite value are skipped; the others still count.
    if (Status s = ToBatch(response, b * batch, batch); !s.ok()) {
      if (++bad_batches_ == 1 || (bad_batches_ & (bad_batches_ - 1)) == 0) {
        spdlog::warn("minibatch skipped ({} so far): {}", bad_batches_, s.message());
      }
      usable = false;
      continue;
    }
    const bool pretraining = !pretrained_;
    const int resets_before = learner_.resets_done();
    thread_tuner_.Run([&] { last_ = learner_.Update(sample_.batch, &priorities_, !(pretraining && config_.pretrain_critic_only)); });
    if (learner_.resets_done() != resets_before) {  // learner.reset_every: the actors act with the fresh networks now
      spdlog::info("networks reset ({} of {}) at update {}", learner_.resets_done(), learner_.config().resets,
                   learner_.updates());
      PublishWeights();
    }
    for (size_t i = 0; i < sample_.keys.size(); ++i) {
      ddpgfd_msgs::replay_key_t k{};
      k.slot = sample_.keys[i].slot;
      k.generation = sample_.keys[i].generation;
      u.keys.push_back(k);
      u.priorities.push_back(static_cast<float>(priorities_[i]));
    }
    if (pretraining && ++pretrain_done_ >= config_.pretrain_updates) {
      pretrained_ = true;
      spdlog::info("pre-training done: {} updates on demonstrations", pretrain_done_);
      PublishWeights();
    }
    if (learner_.updates() % config_.publish_every == 0) PublishWeights();
  }
  if (!u.keys.empty()) {
    // One message for all the minibatches; a key sampled twice gets the later priority.
    u.utime = NowUtime();
    u.seq = priority_seq_++;
    u.learner_step = learner_.updates();
    u.num_items = static_cast<int32_t>(u.keys.size());
    // A lost update leaves the old priorities: counted (publish_errors), training goes on.
    priority_pub_.PublishBestEffort(u);
  }
  return usable;
}

void LearnerService::Run() {
  const auto stats_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.stats_every_s));
  const auto checkpoint_period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.checkpoint_every_s));
  const auto timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.request_timeout_s));
  auto next_stats = Clock::now(), next_checkpoint = Clock::now() + checkpoint_period, last_stats = Clock::now();
  auto last_heard = Clock::now();
  int64_t updates_at_stats = learner_.updates();
  // Actors act once weights exist: after pre-training, or at once when
  // resumed or not pre-training.
  if (pretrained_) PublishWeights();
  while (true) {
    heartbeat_.Beat();
    if (config_.max_updates > 0 && learner_.updates() >= config_.max_updates) break;
    // Keep the pipeline full; pre-training asks for demonstrations only, and
    // for no more minibatches than it has left.
    std::vector<InFlight> outstanding;
    {
      MutexLock lock(mutex_);
      for (const auto& [id, what] : in_flight_) outstanding.push_back(what);
    }
    int64_t pretrain_left = pretrained_ ? 0 : config_.pretrain_updates - pretrain_done_;
    for (const InFlight& what : outstanding) pretrain_left -= what.demos_only ? what.num_batches : 0;
    for (size_t n = outstanding.size(); n < static_cast<size_t>(config_.requests_in_flight); ++n) {
      if (pretrained_) {
        SendRequest(false, config_.batches_per_request);
      } else if (pretrain_left > 0) {
        const auto batches = static_cast<int32_t>(std::min<int64_t>(config_.batches_per_request, pretrain_left));
        SendRequest(true, batches);
        pretrain_left -= batches;
      }
    }
    ddpgfd_msgs::sample_response_t response;
    InFlight what;
    bool got = false;
    {
      MutexLock lock(mutex_);
      if (!stop_ && responses_.empty()) lock.WaitFor(wake_, std::chrono::milliseconds(100));
      if (stop_) break;
      if (!responses_.empty()) {
        response = std::move(responses_.front());
        responses_.pop_front();
        const auto it = in_flight_.find(response.request_id);
        got = it != in_flight_.end();
        if (got) {
          what = it->second;
          in_flight_.erase(it);
        }
      }
    }
    const auto now = Clock::now();
    if (got) {
      last_heard = now;
      if (response.status == ddpgfd_msgs::sample_response_t::STATUS_OK) {
        if (!Learn(response, what)) ++bad_responses_;
      } else if (response.status == ddpgfd_msgs::sample_response_t::STATUS_NOT_ENOUGH_DATA) {
        if (!pretrained_ && response.num_demos == 0) {
          spdlog::warn("no demonstrations in the replay: skipping pre-training");
          pretrained_ = true;
          PublishWeights();
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      } else {
        ++bad_responses_;
      }
    } else if (now - last_heard > timeout) {
      // Nothing for a while: the replay server may have restarted and lost
      // what was in flight (it ignores copies of what it still holds).
      ResendInFlight();
      last_heard = now;
    }
    if (now >= next_stats) {
      const double dt = std::chrono::duration<double>(now - last_stats).count();
      PublishStats(static_cast<double>(learner_.updates() - updates_at_stats) / std::max(dt, 1e-9), !pretrained_);
      last_stats = now;
      updates_at_stats = learner_.updates();
      next_stats = now + stats_period;
    }
    if (now >= next_checkpoint) {
      Checkpoint();
      next_checkpoint = now + checkpoint_period;
    }
  }
  PublishWeights();
  // The last checkpoint and the policy file: a full disk may free up, so a
  // failed write is reported and tried again (3 times, 1 s apart), then the
  // learner stops with the error (exit 2), never a crash.
  for (int attempt = 1;; ++attempt) {
    try {
      if (!config_.checkpoint_dir.empty()) {
        SaveCheckpoint(config_.checkpoint_dir, learner_, normalizer_, {learner_.updates(), version_.load(), pretrained_});
      }
      if (!config_.policy_out.empty()) {
        const nn::Mlp norm = normalizer_.AsNetwork();
        nn::SaveNetworks(config_.policy_out, {{"normalizer", &norm, nullptr},
                                              {"actor", &learner_.actor(), nullptr},
                                              {"critic", &learner_.critic(), nullptr}});
      }
      return;
    } catch (const std::exception& e) {
      if (attempt == 3) throw StartupError(std::string("the final checkpoint or policy_out cannot be written: ") + e.what());
      spdlog::error("final checkpoint / policy_out: {} (trying again in 1 s)", e.what());
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  }
}

}  // namespace ddpgfd::learner
