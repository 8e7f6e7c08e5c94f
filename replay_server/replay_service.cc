#include "replay_server/replay_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>

#include "actor/nstep.h"
#include "actor/transition_message.h"
#include "common/error.h"
#include "common/time.h"
#include "replay_server/priority_snapshot.h"
#include "tools/demos/demo_log.h"

namespace ddpgfd::replay {

namespace msgs = ::ddpgfd_msgs;

void ReplayServiceConfig::Validate() const {
  if (obs_dim < 0 || act_dim < 0) throw StartupError("obs_dim / act_dim: must be >= 0");
  if (demos.empty() && (obs_dim == 0 || act_dim == 0)) {
    throw StartupError("obs_dim, act_dim: needed when no demonstrations (--demos) give them");
  }
  if (n_step < 1 || n_step > 1000) throw StartupError("n_step: must be in [1, 1000]");
  if (!(gamma >= 0.0 && gamma <= 1.0)) throw StartupError("gamma: must be in [0, 1]");
  if (reward != "sparse" && reward != "shaped") throw StartupError("reward: '" + reward + "' is not sparse or shaped");
  if (capacity < 1) throw StartupError("capacity: must be >= 1");
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw StartupError("alpha: must be in [0, 1]");
  if (!(snapshot_every_s > 0.0)) throw StartupError("snapshot_every_s: must be > 0");
  if (!(stats_every_s > 0.0)) throw StartupError("stats_every_s: must be > 0");
  rate_limiter.Validate();
}

void RegisterReplayServiceConfig(ConfigRegistry& r, ReplayServiceConfig& c) {
  r.Add("demos", &c.demos, "demonstration logs to load (ddpgfd demos), kept forever");
  r.Add("task", &c.task, "the demonstrations must be of this task (empty: any)");
  r.Add("obs_dim", &c.obs_dim, "observation size (0: from the demonstrations)");
  r.Add("act_dim", &c.act_dim, "action size (0: from the demonstrations)");
  r.Add("n_step", &c.n_step, "n of the demonstrations' n-step fields (the actors' n)");
  r.Add("gamma", &c.gamma, "discount of the demonstrations' n-step fields (the actors' gamma)");
  r.Add("reward", &c.reward, "reward the demonstrations carry into training: sparse | shaped");
  r.Add("capacity", &c.capacity, "agent transitions kept (FIFO)");
  r.Add("alpha", &c.alpha, "priority exponent");
  r.Add("rate_limiter.replay_ratio", &c.rate_limiter.replay_ratio, "learner updates per agent transition (0: off)");
  r.Add("rate_limiter.min_size", &c.rate_limiter.min_size, "agent transitions before the first training sample");
  r.Add("rate_limiter.tolerance", &c.rate_limiter.tolerance, "allowed relative deviation of the replay ratio");
  r.Add("data_dir", &c.data_dir, "persistence directory: transitions.lcmlog + priorities.snapshot (empty: none)");
  r.Add("snapshot_every_s", &c.snapshot_every_s, "seconds between priority snapshots");
  r.Add("stats_every_s", &c.stats_every_s, "seconds between REPLAY_STATS messages");
}

ReplayService::ReplayService(bus::Bus& bus, ReplayServiceConfig config)
    : bus_(bus), config_(std::move(config)), server_id_(NowUtime()), limiter_(config_.rate_limiter) {
  config_.Validate();
  LoadDemos();
  if (!config_.data_dir.empty()) {
    const std::string log_path = config_.data_dir + "/transitions.lcmlog";
    log_ = std::make_unique<ReplayLog>(log_path, [this](const msgs::transition_batch_t& b) { Restore(b); });
    restored_batches_ = log_->restored_batches();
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
      spdlog::info("restored {} batches ({} agent transitions, {} actors) from {}; {} priorities from the snapshot; "
                   "cut {} torn bytes",
                   restored_batches_, limiter_.inserted(), next_seq_.size(), log_path, applied, log_->torn_bytes());
    }
  }
  ack_pub_ = std::make_unique<bus::Publisher<msgs::transition_ack_t>>(bus_.MakePublisher(bus::kTransitionAck));
  response_pub_ = std::make_unique<bus::Publisher<msgs::sample_response_t>>(bus_.MakePublisher(bus::kSampleResponse));
  stats_pub_ = std::make_unique<bus::Publisher<msgs::replay_stats_t>>(bus_.MakePublisher(bus::kReplayStats));
  reack_pub_ = std::make_unique<bus::Publisher<msgs::transition_ack_t>>(bus_.MakePublisher(bus::kTransitionAck));
  ingest_thread_ = std::thread([this] { IngestLoop(); });
  sample_thread_ = std::thread([this] { SampleLoop(); });
  stats_thread_ = std::thread([this] { StatsLoop(); });
  subscriptions_.push_back(bus_.Subscribe<msgs::transition_batch_t>(bus::kTransitions, [this](const auto& b) { OnBatch(b); }));
  subscriptions_.push_back(bus_.Subscribe<msgs::sample_request_t>(bus::kSampleRequest, [this](const auto& r) { OnRequest(r); }));
  subscriptions_.push_back(bus_.Subscribe<msgs::priority_update_t>(bus::kPriorityUpdate, [this](const auto& u) { OnPriorities(u); }));
}

ReplayService::~ReplayService() {
  subscriptions_.clear();
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  ingest_wake_.notify_all();
  sample_wake_.notify_all();
  stats_wake_.notify_all();
  for (auto* t : {&ingest_thread_, &sample_thread_, &stats_thread_}) {
    if (t->joinable()) t->join();
  }
  if (!config_.data_dir.empty()) {
    try {
      SavePrioritySnapshot(config_.data_dir + "/priorities.snapshot", replay_->PrioritySnapshot());
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
    }
  }
}

void ReplayService::LoadDemos() {
  std::vector<demos::DemoSet> sets;
  int64_t demo_steps = 0;
  int obs_dim = config_.obs_dim, act_dim = config_.act_dim;
  for (const auto& path : config_.demos) {
    sets.push_back(demos::ReadDemoLog(path, config_.task));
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
  rc.Validate();
  config_.obs_dim = obs_dim;
  config_.act_dim = act_dim;
  replay_ = std::make_unique<PrioritizedReplay>(rc);
  for (auto& set : sets) {
    for (actor::Episode episode : set.episodes) {
      if (config_.reward == "shaped") {
        for (auto& step : episode.steps) step.r = step.shaped;
      }
      for (const auto& t : actor::BuildTransitions(episode, config_.n_step, static_cast<float>(config_.gamma), true, -1)) {
        replay_->AddDemo(t);
      }
    }
  }
  spdlog::info("{} demonstration transitions from {} log(s); obs {} act {}", replay_->num_demos(), config_.demos.size(),
               obs_dim, act_dim);
}

std::string ReplayService::Convert(const msgs::transition_batch_t& batch, std::vector<Transition>* out) const {
  if (batch.num_transitions < 0 || static_cast<size_t>(batch.num_transitions) != batch.transitions.size()) {
    return "num_transitions disagrees with the array";
  }
  out->resize(batch.transitions.size());
  for (size_t i = 0; i < batch.transitions.size(); ++i) {
    const std::string why =
        actor::TransitionFromMessage(batch.transitions[i], config_.obs_dim, config_.act_dim, &(*out)[i]);
    if (!why.empty()) return "transition " + std::to_string(i) + ": " + why;
    if ((*out)[i].is_demo) return "transition " + std::to_string(i) + ": an actor may not add demonstrations";
  }
  return "";
}

void ReplayService::Restore(const msgs::transition_batch_t& batch) {
  next_seq_[batch.actor_id] = batch.seq + 1;
  std::vector<Transition> transitions;
  if (!Convert(batch, &transitions).empty()) return;  // logged as refused: its seq only
  for (const auto& t : transitions) replay_->Add(t);
  limiter_.Inserted(static_cast<int64_t>(transitions.size()));
  counters_.batches_stored++;
  counters_.transitions_stored += static_cast<int64_t>(transitions.size());
}

void ReplayService::OnBatch(const msgs::transition_batch_t& batch) {
  {
    std::lock_guard lock(mutex_);
    pending_batches_.push_back(batch);
  }
  ingest_wake_.notify_one();
}

void ReplayService::OnRequest(const msgs::sample_request_t& request) {
  {
    std::lock_guard lock(mutex_);
    // A learner resends what is in flight when it has heard nothing for a
    // while (this server may be new); a copy still queued here is ignored.
    for (const auto& r : pending_requests_) {
      if (r.request_id == request.request_id && r.learner_id == request.learner_id) return;
    }
    pending_requests_.push_back(request);
  }
  sample_wake_.notify_one();
}

void ReplayService::OnPriorities(const msgs::priority_update_t& update) {
  if (update.num_items < 0 || static_cast<size_t>(update.num_items) != update.keys.size() ||
      update.keys.size() != update.priorities.size()) {
    std::lock_guard lock(mutex_);
    counters_.bad_requests++;
    return;
  }
  for (size_t i = 0; i < update.keys.size(); ++i) {
    replay_->UpdatePriority({update.keys[i].slot, update.keys[i].generation}, update.priorities[i]);
  }
  std::lock_guard lock(mutex_);
  counters_.priority_updates++;
}

msgs::transition_ack_t ReplayService::MakeAck(int32_t actor_id) {
  msgs::transition_ack_t ack{};
  ack.utime = NowUtime();
  ack.seq = ack_seq_++;
  ack.actor_id = actor_id;
  ack.acked_seq = next_seq_[actor_id] - 1;
  ack.server_id = server_id_;
  return ack;
}

void ReplayService::PublishAck(const msgs::transition_ack_t& ack) {
  if (Status s = ack_pub_->Publish(ack); !s.ok()) spdlog::warn("ack to actor {}: {}", ack.actor_id, s.message());
}

void ReplayService::ReAckAll() {
  std::vector<msgs::transition_ack_t> acks;
  {
    std::lock_guard lock(mutex_);
    for (const auto& entry : next_seq_) acks.push_back(MakeAck(entry.first));
  }
  for (const auto& ack : acks) reack_pub_->Publish(ack);
}

void ReplayService::IngestLoop() {
  std::unique_lock lock(mutex_);
  std::vector<Transition> transitions;
  std::vector<ReplayKey> keys;
  while (true) {
    ingest_wake_.wait(lock, [&] { return stop_ || !pending_batches_.empty(); });
    if (stop_) return;
    msgs::transition_batch_t batch = std::move(pending_batches_.front());
    pending_batches_.pop_front();
    // An actor this server has never stored anything from starts its stream
    // here (without persistence a restarted server knows no one).
    if (next_seq_.find(batch.actor_id) == next_seq_.end()) next_seq_[batch.actor_id] = batch.seq;
    const int64_t expected = next_seq_[batch.actor_id];
    if (batch.seq < expected) {
      counters_.duplicate_batches++;
      const msgs::transition_ack_t ack = MakeAck(batch.actor_id);
      lock.unlock();
      PublishAck(ack);
      lock.lock();
      continue;
    }
    if (batch.seq > expected) {
      counters_.out_of_order_batches++;
      continue;
    }
    // The work on the batch runs unlocked, so sampling never waits for it.
    lock.unlock();
    const std::string why = Convert(batch, &transitions);
    if (!why.empty()) {
      spdlog::warn("actor {} batch {}: {}; dropped", batch.actor_id, batch.seq, why);
      transitions.clear();
    }
    lock.lock();
    if (why.empty() && !batch.never_wait) {
      const auto n = static_cast<int64_t>(transitions.size());
      inserts_blocked_ = !limiter_.CanInsert(n);
      ingest_wake_.wait(lock, [&] { return stop_ || limiter_.CanInsert(n); });
      inserts_blocked_ = false;
      if (stop_) return;
    }
    lock.unlock();
    keys.clear();
    for (const auto& t : transitions) keys.push_back(replay_->Add(t));
    // Logged (refused ones too, for their seq) before the acknowledgement.
    const bool logged = !log_ || log_->Append(batch);
    lock.lock();
    for (const ReplayKey& key : keys) {
      const auto i = static_cast<size_t>(key.slot);
      if (sent_utime_.size() <= i) {
        sent_utime_.resize(i + 1, 0);
        sampled_once_.resize(i + 1, 1);
      }
      sent_utime_[i] = batch.utime;
      sampled_once_[i] = 0;
    }
    limiter_.Inserted(static_cast<int64_t>(transitions.size()));
    if (!logged) {
      spdlog::error("cannot append to the transition log; batch {} of actor {} is not acknowledged", batch.seq,
                    batch.actor_id);
      continue;
    }
    if (why.empty()) {
      counters_.batches_stored++;
      counters_.transitions_stored += static_cast<int64_t>(transitions.size());
    } else {
      counters_.rejected_batches++;
    }
    next_seq_[batch.actor_id] = batch.seq + 1;
    const msgs::transition_ack_t ack = MakeAck(batch.actor_id);
    if (samples_blocked_) sample_wake_.notify_one();  // the sampler may go on
    lock.unlock();
    PublishAck(ack);
    lock.lock();
  }
}

void ReplayService::AppendItems(const ReplaySample& sample, msgs::sample_response_t& response) const {
  const TransitionBatch& b = sample.batch;
  const int obs = config_.obs_dim, act = config_.act_dim;
  const size_t first = response.items.size();
  response.items.resize(first + sample.keys.size());
  for (size_t i = 0; i < sample.keys.size(); ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    msgs::sample_item_t& item = response.items[first + i];
    item.key.slot = sample.keys[i].slot;
    item.key.generation = sample.keys[i].generation;
    item.probability = sample.probabilities[i];
    item.is_weight = b.weight[c];
    msgs::transition_t& t = item.transition;
    t.obs_dim = obs;
    t.act_dim = act;
    t.s.assign(b.s.col(c).data(), b.s.col(c).data() + obs);
    t.a.assign(b.a.col(c).data(), b.a.col(c).data() + act);
    t.s_next.assign(b.s_next.col(c).data(), b.s_next.col(c).data() + obs);
    t.s_n.assign(b.s_n.col(c).data(), b.s_n.col(c).data() + obs);
    t.r = b.r[c];
    t.done = b.done[c] > 0.5f;
    t.n_step_return = b.n_step_return[c];
    t.gamma_n = b.gamma_n[c];
    t.n_step_done = b.n_step_done[c] > 0.5f;
    t.is_demo = b.is_demo[c] > 0.5f;
    t.n = 1;  // not kept by the replay; gamma_n carries what the target needs
    t.policy_version = -1;
  }
}

void ReplayService::SampleLoop() {
  std::mt19937_64 rng(static_cast<uint64_t>(server_id_));
  ReplaySample sample;
  std::unique_lock lock(mutex_);
  while (true) {
    sample_wake_.wait(lock, [&] { return stop_ || !pending_requests_.empty(); });
    if (stop_) return;
    const msgs::sample_request_t request = pending_requests_.front();
    msgs::sample_response_t response{};
    response.request_id = request.request_id;
    if (request.batch_size < 1 || request.num_batches < 1 || request.num_batches > 64 ||
        static_cast<int64_t>(request.batch_size) * request.num_batches > 65536 ||
        !(request.beta >= 0.0f && request.beta <= 1.0f)) {
      response.status = msgs::sample_response_t::STATUS_BAD_REQUEST;
      counters_.bad_requests++;
    } else {
      // Each minibatch is sampled (and counted by the limiter) on its own, as
      // if it had been a request of its own.
      bool ok = true;
      response.items.reserve(static_cast<size_t>(request.batch_size) * static_cast<size_t>(request.num_batches));
      for (int32_t k = 0; k < request.num_batches && ok; ++k) {
        if (!request.demos_only) {
          samples_blocked_ = !limiter_.CanSample();
          sample_wake_.wait(lock, [&] { return stop_ || limiter_.CanSample(); });
          samples_blocked_ = false;
          if (stop_) return;
        }
        lock.unlock();
        ok = replay_->Sample(request.batch_size, request.beta, rng, sample, request.demos_only);
        if (ok) AppendItems(sample, response);
        lock.lock();
        if (!ok) break;
        if (!request.demos_only) limiter_.Sampled();
        if (inserts_blocked_) ingest_wake_.notify_one();  // inserts may go on
        const int64_t now = NowUtime();
        for (const auto& key : sample.keys) {
          const auto i = static_cast<size_t>(key.slot);
          if (i < sampled_once_.size() && !sampled_once_[i]) {
            sampled_once_[i] = 1;
            if (first_sample_latency_ms_.size() < 100'000) {
              first_sample_latency_ms_.push_back(static_cast<float>(now - sent_utime_[i]) * 1e-3f);
            }
          }
        }
      }
      // Not enough data can only be the first minibatch (the replay never shrinks).
      response.status = ok ? msgs::sample_response_t::STATUS_OK : msgs::sample_response_t::STATUS_NOT_ENOUGH_DATA;
      if (!ok) response.items.clear();
    }
    pending_requests_.pop_front();
    lock.unlock();
    response.num_items = static_cast<int32_t>(response.items.size());
    response.replay_size = replay_->size();
    response.num_demos = replay_->num_demos();
    response.utime = NowUtime();
    response.seq = response_seq_++;
    if (Status s = response_pub_->Publish(response); !s.ok()) spdlog::warn("sample response: {}", s.message());
    lock.lock();
    counters_.responses++;
  }
}

void ReplayService::StatsLoop() {
  using Clock = std::chrono::steady_clock;
  const auto stats_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.stats_every_s));
  const auto snapshot_period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.snapshot_every_s));
  Clock::time_point next_stats = Clock::now(), next_snapshot = Clock::now() + snapshot_period;
  std::unique_lock lock(mutex_);
  while (!stop_) {
    stats_wake_.wait_until(lock, std::min(next_stats, next_snapshot), [&] { return stop_; });
    if (stop_) return;
    const auto now = Clock::now();
    if (now >= next_stats) {
      next_stats = now + stats_period;
      const ReplayCounters rc = replay_->counters();
      msgs::replay_stats_t s{};
      s.utime = NowUtime();
      s.seq = stats_seq_++;
      s.size = replay_->size();
      s.num_demos = replay_->num_demos();
      s.capacity = config_.capacity;
      s.inserted_total = limiter_.inserted();
      s.sampled_total = rc.sampled;
      s.priority_updates_total = rc.priority_updates;
      s.stale_updates_total = rc.stale_updates;
      s.rejected_priorities_total = rc.rejected_priorities;
      int64_t dropped = counters_.rejected_batches + counters_.bad_requests;
      for (const char* channel : {"TRANSITIONS", "SAMPLE_REQUEST", "PRIORITY_UPDATE"}) {
        dropped += bus_.Stats(channel).decode_errors();
      }
      s.dropped_messages_total = dropped;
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
      lock.unlock();
      stats_pub_->Publish(s);
      ReAckAll();
      lock.lock();
    }
    if (now >= next_snapshot && !config_.data_dir.empty()) {
      next_snapshot = now + snapshot_period;
      lock.unlock();
      try {
        SavePrioritySnapshot(config_.data_dir + "/priorities.snapshot", replay_->PrioritySnapshot());
      } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
      }
      lock.lock();
    }
  }
}

ReplayServiceCounters ReplayService::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::map<int32_t, int64_t> ReplayService::next_seqs() const {
  std::lock_guard lock(mutex_);
  return next_seq_;
}

}  // namespace ddpgfd::replay
