#include "replay_server/replay_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "common/config/config_checks.h"
#include "common/error.h"
#include "common/time.h"
#include "core/nstep.h"
#include "msgs/demo_log.h"
#include "msgs/transition_message.h"
#include "replay_server/priority_snapshot.h"

namespace ddpgfd::replay {

void ReplayServiceConfig::Validate() const {
  if (obs_dim < 0 || act_dim < 0) throw StartupError("obs_dim / act_dim: must be >= 0");
  if (demos.empty() && (obs_dim == 0 || act_dim == 0)) {
    throw StartupError("obs_dim, act_dim: needed when no demonstrations (--demos) give them");
  }
  if (n_step < 1 || n_step > 1000) throw StartupError("n_step: must be in [1, 1000]");
  if (!(gamma >= 0.0 && gamma <= 1.0)) throw StartupError("gamma: must be in [0, 1]");
  if (capacity < 1 || capacity >= (int64_t{1} << 31)) throw StartupError("capacity: must be in [1, 2^31)");
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw StartupError("alpha: must be in [0, 1]");
  if (!(demo_fraction >= 0.0 && demo_fraction < 1.0)) throw StartupError("demo_fraction: must be in [0, 1)");
  if (seed < 0) throw StartupError("seed: must be >= 0");
  RequireSeconds("snapshot_every_s", snapshot_every_s);
  RequireSeconds("stats_every_s", stats_every_s);
  if (!data_dir.empty()) RequireWritableDirectory("data_dir", data_dir);
  if (!(max_abs_obs > 0.0 && max_abs_obs <= 1e30)) throw StartupError("max_abs_obs: use (0, 1e30]");
  if (!(max_abs_reward > 0.0 && max_abs_reward <= 1e30)) throw StartupError("max_abs_reward: use (0, 1e30]");
  if (!(max_priority > 0.0 && max_priority <= 1e30)) throw StartupError("max_priority: use (0, 1e30]");
  if (!(log_compact_min_mb > 0.0 && log_compact_min_mb <= 1e6)) throw StartupError("log_compact_min_mb: use (0, 1e6]");
  if (max_pending_requests < 1 || max_pending_requests > 4096) throw StartupError("max_pending_requests: use [1, 4096]");
  if (max_pending_requests_per_learner < 1 || max_pending_requests_per_learner > max_pending_requests) {
    throw StartupError("max_pending_requests_per_learner: use [1, max_pending_requests]");
  }
  rate_limiter.Validate();
}

void RegisterReplayServiceConfig(ConfigRegistry& r, ReplayServiceConfig& c) {
  r.Add("demos", &c.demos, "demonstration logs to load (ddpgfd demos), kept forever");
  r.Add("task", &c.task, "the demonstrations must be of this task (empty: any)");
  r.Add("obs_dim", &c.obs_dim, "observation size (0: from the demonstrations)");
  r.Add("act_dim", &c.act_dim, "action size (0: from the demonstrations)");
  r.Add("n_step", &c.n_step, "n of the n-step returns (the actors' n; batches built with another are refused)");
  r.Add("gamma", &c.gamma, "discount of the n-step returns (the actors' gamma; batches built with another are refused)");
  r.AddEnum("reward", &c.reward, core::RewardKindNames(), "reward the demonstrations carry into training");
  r.Add("capacity", &c.capacity, "agent transitions kept (FIFO)");
  r.Add("alpha", &c.alpha, "priority exponent");
  r.Add("demo_fraction", &c.demo_fraction,
        "not the paper's (RLPD): share of every batch drawn from the demonstrations, weighted per region (0: one "
        "prioritized draw over both, the paper's)");
  r.Add("seed", &c.seed, "seed of the sampler");
  r.Add("rate_limiter.replay_ratio", &c.rate_limiter.replay_ratio, "learner updates per agent transition (0: off)");
  r.Add("rate_limiter.min_size", &c.rate_limiter.min_size, "agent transitions before the first training sample");
  r.Add("rate_limiter.tolerance", &c.rate_limiter.tolerance, "allowed relative deviation of the replay ratio");
  r.Add("data_dir", &c.data_dir, "persistence directory: transitions.lcmlog + priorities.snapshot (empty: none)");
  r.Add("log_compact_min_mb", &c.log_compact_min_mb,
        "compact transitions.lcmlog to the batches the replay still holds once it is this large (and over twice them)");
  r.Add("durable_acks", &c.durable_acks,
        "acknowledge batches only once the log is synced to disk (fdatasync per group of batches); false: once "
        "written (survives kill -9, not power loss)");
  r.Add("snapshot_every_s", &c.snapshot_every_s, "seconds between priority snapshots");
  r.Add("stats_every_s", &c.stats_every_s, "seconds between REPLAY_STATS messages");
  r.Add("max_abs_obs", &c.max_abs_obs, "batches with an observation component beyond +-this are refused");
  r.Add("max_abs_reward", &c.max_abs_reward, "batches with a reward or n-step return beyond +-this are refused");
  r.Add("max_priority", &c.max_priority, "priority updates above this are refused");
  r.Add("max_pending_requests_per_learner", &c.max_pending_requests_per_learner,
        "sample requests queued per learner id; more are refused");
  r.Add("max_pending_requests", &c.max_pending_requests, "sample requests queued in all; more are refused");
}

ReplayService::ReplayService(bus::Bus& bus, ReplayServiceConfig config)
    : bus_(bus), config_(std::move(config)), server_id_(NowUtime()), limiter_(config_.rate_limiter) {
  config_.Validate();
  LoadDemos();
  RestoreFromDisk();
  ack_pub_ = std::make_unique<bus::Publisher<ddpgfd_msgs::transition_ack_t>>(bus_.MakePublisher(bus::kTransitionAck));
  response_pub_ =
      std::make_unique<bus::Publisher<ddpgfd_msgs::sample_response_t>>(bus_.MakePublisher(bus::kSampleResponse));
  stats_pub_ = std::make_unique<bus::Publisher<ddpgfd_msgs::replay_stats_t>>(bus_.MakePublisher(bus::kReplayStats));
  reack_pub_ = std::make_unique<bus::Publisher<ddpgfd_msgs::transition_ack_t>>(bus_.MakePublisher(bus::kTransitionAck));
  ingest_thread_ = std::thread([this] { IngestLoop(); });
  sample_thread_ = std::thread([this] { SampleLoop(); });
  stats_thread_ = std::thread([this] { StatsLoop(); });
  subscriptions_.push_back(bus_.Subscribe<ddpgfd_msgs::transition_batch_t>(
      bus::kTransitions, [this](const auto& b) { OnBatch(b); }));
  subscriptions_.push_back(bus_.Subscribe<ddpgfd_msgs::sample_request_t>(
      bus::kSampleRequest, [this](const auto& r) { OnRequest(r); }));
  subscriptions_.push_back(bus_.Subscribe<ddpgfd_msgs::priority_update_t>(
      bus::kPriorityUpdate, [this](const auto& u) { OnPriorities(u); }));
}

ReplayService::~ReplayService() {
  subscriptions_.clear();
  {
    MutexLock lock(mutex_);
    stop_ = true;
  }
  ingest_wake_.notify_all();
  sample_wake_.notify_all();
  stats_wake_.notify_all();
  for (auto* t : {&ingest_thread_, &sample_thread_, &stats_thread_}) {
    if (t->joinable()) t->join();
  }
  SaveSnapshot();
}

void ReplayService::LoadDemos() {
  std::vector<core::DemoSet> sets;
  int64_t demo_steps = 0;
  int obs_dim = config_.obs_dim, act_dim = config_.act_dim;
  for (const auto& path : config_.demos) {
    sets.push_back(msgs::ReadDemoLog(path, config_.task));
    for (const auto& e : sets.back().episodes) {
      demo_steps += static_cast<int64_t>(e.steps.size());
      const int o = static_cast<int>(e.steps.front().s.size()), a = static_cast<int>(e.steps.front().a.size());
      if (obs_dim == 0) obs_dim = o, act_dim = a;
      if (o != obs_dim || a != act_dim) throw StartupError("--demos: " + path + " has observations or actions of another size");
    }
  }
  ReplayConfig rc;
  rc.obs_dim = obs_dim;
  rc.act_dim = act_dim;
  rc.capacity = config_.capacity;
  rc.demo_capacity = std::max<int64_t>(1, demo_steps);
  rc.alpha = config_.alpha;
  rc.demo_fraction = config_.demo_fraction;
  rc.max_priority = config_.max_priority;
  rc.Validate();
  config_.obs_dim = obs_dim;
  config_.act_dim = act_dim;
  replay_ = std::make_unique<PrioritizedReplay>(rc);
  for (auto& set : sets) {
    for (core::Episode episode : set.episodes) {
      core::UseTrainingReward(episode, config_.reward);
      for (const auto& t : core::BuildTransitions(episode, config_.n_step, static_cast<float>(config_.gamma), true, -1)) {
        (void)replay_->AddDemo(t);  // the region was sized for every demonstration step
      }
    }
  }
  spdlog::info("{} demonstration transitions from {} log(s); obs {} act {}", replay_->num_demos(), config_.demos.size(),
               obs_dim, act_dim);
}

void ReplayService::RestoreFromDisk() {
  if (config_.data_dir.empty()) return;
  const std::string log_path = config_.data_dir + "/transitions.lcmlog";
  log_ = std::make_unique<ReplayLog>(log_path, [this](const ddpgfd_msgs::transition_batch_t& b) { Restore(b); },
                                     config_.durable_acks ? 0 : 1000);
  restored_batches_ = log_->restored_batches();
  MutexLock lock(mutex_);  // no other thread runs yet
  limiter_.Restore(limiter_.inserted());
  const std::string snapshot_path = config_.data_dir + "/priorities.snapshot";
  int64_t applied = 0;
  try {
    if (const auto snapshot = LoadPrioritySnapshot(snapshot_path)) {
      for (const auto& item : *snapshot) {
        if (replay_->UpdatePriority(item.key, item.priority) == PrioritizedReplay::UpdateResult::kApplied) ++applied;
      }
    }
  } catch (const std::exception& e) {
    spdlog::warn("{} (the restored items keep the max priority)", e.what());
  }
  if (restored_batches_ > 0 || log_->torn_bytes() > 0) {
    spdlog::info("restored {} batches ({} agent transitions, {} actor streams) from {}; {} priorities from the snapshot; "
                 "cut {} torn bytes",
                 restored_batches_, limiter_.inserted(), next_seq_.size(), log_path, applied, log_->torn_bytes());
  }
  if (log_->damaged_regions() > 0) {
    spdlog::warn("{}: skipped {} damaged region(s), {} bytes, between intact batches (the batches in them are lost; "
                 "the log is otherwise damaged on disk: check the disk)",
                 log_path, log_->damaged_regions(), log_->skipped_bytes());
  }
}

Status ReplayService::Convert(const ddpgfd_msgs::transition_batch_t& batch, std::vector<Transition>* out) const {
  if (Status s = msgs::TransitionsFromBatch(batch, config_.obs_dim, config_.act_dim, out); !s.ok()) return s;
  for (size_t i = 0; i < out->size(); ++i) {
    const Transition& t = (*out)[i];
    const std::string at = "transition " + std::to_string(i) + ": ";
    if (t.is_demo) return Status::Invalid(at + "an actor may not add demonstrations");
    if (Status s = WithinBounds(t); !s.ok()) return s.WithContext(at);
    // A target built with another n or gamma than the learner's is silently wrong.
    if (t.n_step != config_.n_step || std::abs(static_cast<double>(t.gamma) - config_.gamma) > 1e-6) {
      return Status::Error(Status::Code::kMismatch,
                           at + "built with n " + std::to_string(t.n_step) + ", gamma " + std::to_string(t.gamma) +
                               " where this server trains with n " + std::to_string(config_.n_step) + ", gamma " +
                               std::to_string(config_.gamma));
    }
  }
  return Status::Ok();
}

Status ReplayService::WithinBounds(const Transition& t) const {
  const auto beyond = [](const std::vector<float>& v, double bound) {
    return std::any_of(v.begin(), v.end(), [bound](float x) { return std::abs(static_cast<double>(x)) > bound; });
  };
  if (beyond(t.s, config_.max_abs_obs) || beyond(t.s_next, config_.max_abs_obs) || beyond(t.s_n, config_.max_abs_obs)) {
    return Status::Invalid("an observation beyond max_abs_obs");
  }
  if (beyond(t.a, 1.0 + 1e-6)) return Status::Invalid("an action outside [-1, 1]");
  if (std::abs(static_cast<double>(t.r)) > config_.max_abs_reward ||
      std::abs(static_cast<double>(t.n_step_return)) > config_.max_abs_reward * t.n) {
    return Status::Invalid("a reward beyond max_abs_reward");
  }
  return Status::Ok();
}

void ReplayService::Restore(const ddpgfd_msgs::transition_batch_t& batch) {
  MutexLock lock(mutex_);
  next_seq_[{batch.actor_id, batch.stream_id}] = batch.seq + 1;
  durable_seq_[{batch.actor_id, batch.stream_id}] = batch.seq + 1;  // read back from the disk
  std::vector<Transition> transitions;
  if (!Convert(batch, &transitions).ok()) return;  // logged as refused: its seq only
  for (const auto& t : transitions) replay_->Add(t);
  limiter_.Inserted(static_cast<int64_t>(transitions.size()));
  counters_.batches_stored++;
  counters_.transitions_stored += static_cast<int64_t>(transitions.size());
}

void ReplayService::OnBatch(const ddpgfd_msgs::transition_batch_t& batch) {
  {
    MutexLock lock(mutex_);
    pending_batches_.push_back(batch);
  }
  ingest_wake_.notify_one();
}

void ReplayService::OnRequest(const ddpgfd_msgs::sample_request_t& request) {
  {
    MutexLock lock(mutex_);
    // A learner resends what is in flight when it has heard nothing for a
    // while (this server may be new); a copy still queued here is ignored.
    int32_t from_this_learner = 0;
    for (const auto& r : pending_requests_) {
      if (r.request_id == request.request_id && r.learner_id == request.learner_id) return;
      from_this_learner += r.learner_id == request.learner_id ? 1 : 0;
    }
    if (from_this_learner >= config_.max_pending_requests_per_learner ||
        pending_requests_.size() >= static_cast<size_t>(config_.max_pending_requests)) {
      const int64_t n = ++counters_.refused_requests;
      if ((n & (n - 1)) == 0) {
        spdlog::warn("sample request refused ({} so far): {} queued from learner {}, {} in all (a flood?)", n,
                     from_this_learner, request.learner_id, pending_requests_.size());
      }
      return;
    }
    pending_requests_.push_back(request);
  }
  sample_wake_.notify_one();
}

void ReplayService::OnPriorities(const ddpgfd_msgs::priority_update_t& update) {
  if (update.num_items < 0 || static_cast<size_t>(update.num_items) != update.keys.size() ||
      update.keys.size() != update.priorities.size()) {
    MutexLock lock(mutex_);
    counters_.bad_requests++;
    return;
  }
  for (size_t i = 0; i < update.keys.size(); ++i) {
    replay_->UpdatePriority({update.keys[i].slot, update.keys[i].generation}, update.priorities[i]);
  }
  MutexLock lock(mutex_);
  counters_.priority_updates++;
}

ddpgfd_msgs::transition_ack_t ReplayService::MakeAck(const StreamKey& stream) {
  ddpgfd_msgs::transition_ack_t ack{};
  ack.utime = NowUtime();
  ack.seq = ack_seq_++;
  ack.actor_id = stream.actor_id;
  ack.stream_id = stream.stream_id;
  ack.acked_seq = (log_ && config_.durable_acks ? durable_seq_[stream] : next_seq_[stream]) - 1;
  ack.server_id = server_id_;
  return ack;
}

void ReplayService::PublishAck(const ddpgfd_msgs::transition_ack_t& ack) {
  if (Status s = ack_pub_->Publish(ack); !s.ok()) spdlog::warn("ack to actor {}: {}", ack.actor_id, s.message());
}

ReplayServiceCounters ReplayService::counters() const {
  MutexLock lock(mutex_);
  return counters_;
}

std::map<StreamKey, int64_t> ReplayService::next_seqs() const {
  MutexLock lock(mutex_);
  return next_seq_;
}

}  // namespace ddpgfd::replay
