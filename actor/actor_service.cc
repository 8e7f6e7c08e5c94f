#include "actor/actor_service.h"

#include <nlohmann/json.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <random>

#include "common/seed.h"
#include "core/action_noise.h"
#include "msgs/episode_message.h"
#include "msgs/policy_weights.h"
#include "common/atomic_file.h"
#include "common/config/config_checks.h"
#include "common/error.h"
#include "common/time.h"
#include "common/process/process_identity.h"

namespace ddpgfd::actor {

namespace {

std::unique_ptr<sim::Environment> MakeActorEnvironment(bus::Bus& bus, const ActorServiceConfig& c, Heartbeat* heartbeat) {
  if (c.env == "robot") {
    RobotEnvironmentConfig robot = c.robot;
    robot.hold_at_goal = c.eval || core::EndsOnSuccess(c.reward);
    return std::make_unique<RobotEnvironment>(bus, c.task, c.actor_id, robot, heartbeat);
  }
  return sim::MakeEnvironment(c.task);
}

ActorServiceConfig Checked(ActorServiceConfig c) {
  c.Validate();
  // A robot cannot pause for the learner: its transitions never wait.
  if (c.env == "robot") c.never_wait = true;
  return c;
}

}  // namespace

void ActorServiceConfig::Validate() const {
  if (actor_id < 0) throw StartupError("actor_id: must be >= 0");
  if (env != "sim" && env != "robot") throw StartupError("env: use sim | robot");
  if (env == "robot") {
    if (!sim::IsInsertionTask(task)) throw StartupError("task: a robot actor runs peg | drive | clip | cable, not '" + task + "'");
    robot.Validate();
  }
  if (seed < 0) throw StartupError("seed: must be >= 0");
  if (!(noise >= 0.0 && noise <= 10.0)) throw StartupError("noise: must be in [0, 10]");
  if (!(noise_correlation >= 0.0 && noise_correlation < 1.0)) throw StartupError("noise_correlation: must be in [0, 1)");
  if (n_step < 1 || n_step > 1000) throw StartupError("n_step: must be in [1, 1000]");
  if (!(gamma >= 0.0 && gamma <= 1.0)) throw StartupError("gamma: must be in [0, 1]");
  nn::CheckLayerWidths(hidden, "hidden");
  if (max_unacked < 1) throw StartupError("max_unacked: must be >= 1");
  if (!(max_unacked_mb > 0.0 && max_unacked_mb <= 1e6)) throw StartupError("max_unacked_mb: use (0, 1e6]");
  if (eval_episodes < 1) throw StartupError("eval_episodes: must be >= 1");
  if (eval_every_episodes < 0) throw StartupError("eval_every_episodes: must be >= 0");
  RequireSeconds("resend_after_s", resend_after_s);
  if (max_version_jump < 1) throw StartupError("max_version_jump: must be >= 1");
  if (max_env_steps < 0) throw StartupError("max_env_steps: must be >= 0");
  if (max_episodes < 0) throw StartupError("max_episodes: must be >= 0");
  RequireSeconds("stats_every_s", stats_every_s);
  if (!summary_out.empty()) RequireWritableFileDirectory("summary_out", summary_out);
}

void RegisterActorServiceConfig(ConfigRegistry& r, ActorServiceConfig& c) {
  r.Add("actor_id", &c.actor_id, "this actor's id: (actor_id, stream, seq) names each batch; each process is a new stream");
  r.Add("env", &c.env, "sim (the task simulated here) | robot (the arm through the safety gate; implies never_wait)");
  RegisterRobotEnvironmentConfig(r, c.robot);
  r.Add("task", &c.task, "task: slot, peg, drive, clip, cable");
  r.AddEnum("reward", &c.reward, core::RewardKindNames(), "reward that trains");
  r.Add("seed", &c.seed, "seed of the episodes and the noise");
  r.Add("noise", &c.noise, "std of the Gaussian action noise");
  r.Add("noise_correlation", &c.noise_correlation,
        "not the paper's: the noise's step-to-step correlation rho, an AR(1) process with the same N(0, noise^2) each "
        "step (0: white noise, the paper's)");
  r.Add("eval", &c.eval, "evaluator: no noise, inserts nothing, reports episodes");
  r.Add("eval_episodes", &c.eval_episodes, "evaluator: episodes per weights version (then it waits for a newer one)");
  r.Add("eval_every_episodes", &c.eval_every_episodes,
        "training actor: every k-th episode without noise, reported as an evaluation (still sent; 0: never)");
  r.Add("n_step", &c.n_step, "n of the n-step return");
  r.Add("gamma", &c.gamma, "discount of the n-step return");
  r.Add("summary_out", &c.summary_out,
        "write this process's totals and its last eval_episodes outcomes here as JSON, every stats_every_s and at exit "
        "(empty: none)");
  r.Add("max_version_jump", &c.max_version_jump, "weights more than this many versions past the ones in use are refused");
  r.Add("initial_weights", &c.initial_weights, "act with untrained weights until the learner's arrive");
  r.Add("policy", &c.policy_file, "act with this policy file (policy.nn of ddpgfd train) until the learner's weights arrive");
  r.Add("hidden", &c.hidden, "hidden layer widths of the initial weights");
  r.Add("max_unacked", &c.max_unacked, "unacknowledged batches before a sim actor waits");
  r.Add("max_unacked_mb", &c.max_unacked_mb,
        "memory for unacknowledged batches; over it the oldest are dropped and counted (a never-wait actor "
        "while the replay server is away)");
  r.Add("never_wait", &c.never_wait, "robot actor: never wait for the replay server or its rate limiter");
  r.Add("resend_after_s", &c.resend_after_s, "resend unacknowledged batches after this long without an ack");
  r.Add("max_env_steps", &c.max_env_steps, "stop after this many environment steps (0: until stopped)");
  r.Add("max_episodes", &c.max_episodes, "stop after this many finished episodes (0: until stopped)");
  r.Add("stats_every_s", &c.stats_every_s, "seconds between ACTOR_STATS messages");
}

ActorService::ActorService(bus::Bus& bus, ActorServiceConfig config)
    : bus_(bus),
      config_(Checked(std::move(config))),
      env_(MakeActorEnvironment(bus, config_, &heartbeat_)),
      batch_pub_(config_.eval ? std::nullopt : std::optional(bus.MakePublisher(bus::kTransitions))),
      report_pub_(bus.MakePublisher(bus::kEpisodeReport)),
      stats_pub_(bus.MakePublisher(bus::kActorStats)) {
  if (!config_.policy_file.empty()) {
    auto p = std::make_shared<core::Policy>(core::LoadPolicyFile(config_.policy_file, env_->obs_dim(), env_->act_dim()));
    p->version = -1;  // as initial weights: the learner's first version replaces it
    spdlog::info("acting with {} until newer weights arrive", config_.policy_file);
    MutexLock lock(mutex_);
    policy_ = std::move(p);
  } else if (config_.initial_weights) {
    nn::MlpSpec spec;
    spec.sizes.push_back(env_->obs_dim());
    spec.sizes.insert(spec.sizes.end(), config_.hidden.begin(), config_.hidden.end());
    spec.sizes.push_back(env_->act_dim());
    spec.output = nn::Activation::kTanh;
    auto p = std::make_shared<core::Policy>();
    p->normalizer = core::ObservationNormalizer::Identity(env_->obs_dim());
    p->actor = nn::Mlp(spec, DeriveSeed(static_cast<uint64_t>(config_.seed), "initial-weights",
                                        static_cast<uint64_t>(config_.actor_id)));
    MutexLock lock(mutex_);
    policy_ = std::move(p);
  }
  {
    MutexLock lock(mutex_);
    last_ack_progress_ns_ = MonotonicNs();
  }
  if (config_.never_wait) sender_ = std::thread([this] { SendLoop(); });
  subscriptions_.push_back(bus_.Subscribe<ddpgfd_msgs::policy_weights_t>(bus::kPolicyWeights, [this](const auto& m) { OnWeights(m); }));
  if (!config_.eval) {
    subscriptions_.push_back(bus_.Subscribe<ddpgfd_msgs::transition_ack_t>(bus::kTransitionAck, [this](const auto& a) { OnAck(a); }));
  }
}

ActorService::~ActorService() {
  subscriptions_.clear();
  {
    MutexLock lock(mutex_);
    sender_stop_ = true;
  }
  outbox_wake_.notify_all();
  if (sender_.joinable()) sender_.join();
}

void ActorService::Publish(ddpgfd_msgs::transition_batch_t batch) {
  if (!config_.never_wait) {
    if (Status s = batch_pub_->Publish(batch); !s.ok()) spdlog::warn("batch {}: {} (resent later)", batch.seq, s.message());
    return;
  }
  // A robot actor hands batches to its sender thread: a reliable DDS write
  // to a replay server that died blocks until the writer gives up on it
  // (max_blocking_ms), and the arm must not wait for that.
  {
    MutexLock lock(mutex_);
    outbox_.push_back(std::move(batch));
  }
  outbox_wake_.notify_all();
}

void ActorService::SendLoop() {
  MutexLock lock(mutex_);
  while (true) {
    while (!sender_stop_ && outbox_.empty()) lock.Wait(outbox_wake_);
    if (outbox_.empty()) return;  // stopping, everything handed to DDS
    ddpgfd_msgs::transition_batch_t batch = std::move(outbox_.front());
    outbox_.pop_front();
    lock.Unlock();
    if (Status s = batch_pub_->Publish(batch); !s.ok()) spdlog::warn("batch {}: {} (resent later)", batch.seq, s.message());
    lock.Lock();
    if (sender_stop_) outbox_.clear();  // stopping: what is left stays unacknowledged
  }
}

void ActorService::Stop() {
  {
    MutexLock lock(mutex_);
    stop_ = true;
  }
  env_->Interrupt();
  wake_.notify_all();
}

int64_t ActorService::dropped_batches() const {
  MutexLock lock(mutex_);
  return dropped_batches_;
}

int64_t ActorService::refused_messages() const {
  MutexLock lock(mutex_);
  return refused_messages_;
}

int64_t ActorService::unacked_bytes() const {
  MutexLock lock(mutex_);
  return unacked_bytes_;
}

int64_t ActorService::NewStreamId() {
  std::random_device device;
  const uint64_t bits = (static_cast<uint64_t>(device()) << 32) ^ device();
  return static_cast<int64_t>(bits >> 1) | 1;
}

int64_t ActorService::acked_through() const {
  MutexLock lock(mutex_);
  return acked_through_;
}

int64_t ActorService::policy_version() const {
  MutexLock lock(mutex_);
  return policy_ ? policy_->version : -2;
}

void ActorService::OnWeights(const ddpgfd_msgs::policy_weights_t& m) {
  auto p = std::make_shared<core::Policy>();
  const Status parsed = msgs::FromWeightsMessage(m, env_->obs_dim(), env_->act_dim(), p.get());
  MutexLock lock(mutex_);
  if (!parsed.ok()) {
    Refused("weights version " + std::to_string(m.version) + ": " + parsed.message());
    return;
  }
  if (policy_ && policy_->version >= p->version) return;  // versions only go forward
  // Forward, but not by more than the window (both >= 0: no overflow).
  if (policy_ && policy_->version >= 0 && p->version - policy_->version > config_.max_version_jump) {
    Refused("weights version " + std::to_string(p->version) + ": more than max_version_jump past " +
            std::to_string(policy_->version));
    return;
  }
  const bool first = !policy_ || policy_->version < 0;
  policy_ = std::move(p);
  if (first) spdlog::info("acting with weights version {}", policy_->version);
  wake_.notify_all();
}

void ActorService::Refused(const std::string& what) {
  const int64_t n = ++refused_messages_;
  if ((n & (n - 1)) == 0) spdlog::warn("refused ({} so far): {}", n, what);
}

void ActorService::OnAck(const ddpgfd_msgs::transition_ack_t& ack) {
  if (ack.actor_id != config_.actor_id || ack.stream_id != stream_id_) return;
  MutexLock lock(mutex_);
  if (ack.acked_seq > sent_through_) {
    // Nothing past it was sent: forging it would make this actor forget
    // batches the server never stored.
    Refused("an ack through seq " + std::to_string(ack.acked_seq) + " where " + std::to_string(sent_through_) +
            " is the newest sent");
    return;
  }
  if (ack.server_id != server_id_) {
    if (server_id_ != 0 && !unacked_.empty()) last_ack_progress_ns_ = 0;  // a new server: resend now
    server_id_ = ack.server_id;
  }
  if (ack.acked_seq > acked_through_) {
    acked_through_ = ack.acked_seq;
    const auto end = unacked_.upper_bound(ack.acked_seq);
    for (auto it = unacked_.begin(); it != end; ++it) unacked_bytes_ -= it->second.getEncodedSize();
    unacked_.erase(unacked_.begin(), end);
    last_ack_progress_ns_ = MonotonicNs();
    wake_.notify_all();
  }
}

void ActorService::SendBatch(ddpgfd_msgs::transition_batch_t batch) {
  batch.seq = next_seq_++;
  batch.stream_id = stream_id_;
  batch.utime = NowUtime();
  batch.never_wait = config_.never_wait;
  transitions_sent_ += batch.num_transitions;
  {
    MutexLock lock(mutex_);
    if (unacked_.empty()) last_ack_progress_ns_ = MonotonicNs();
    unacked_bytes_ += batch.getEncodedSize();
    unacked_.emplace(batch.seq, batch);
    sent_through_ = batch.seq;
    // Over the budget: the oldest go (never the newest), counted; the server
    // skips to first_unacked_seq and counts them too.
    const auto budget = static_cast<int64_t>(config_.max_unacked_mb * 1024 * 1024);
    while (unacked_bytes_ > budget && unacked_.size() > 1) {
      unacked_bytes_ -= unacked_.begin()->second.getEncodedSize();
      unacked_.erase(unacked_.begin());
      const int64_t n = ++dropped_batches_;
      if ((n & (n - 1)) == 0) {
        spdlog::warn("{} unacknowledged batch(es) dropped so far: over max_unacked_mb {} while the replay server "
                     "does not acknowledge (is it running?)", n, config_.max_unacked_mb);
      }
    }
    batch.first_unacked_seq = unacked_.begin()->first;
  }
  Publish(std::move(batch));
}

void ActorService::ServiceWindow(bool wait, const std::function<void()>& while_waiting, double resend_after_s) {
  const auto resend_ns = static_cast<int64_t>((resend_after_s < 0 ? config_.resend_after_s : resend_after_s) * 1e9);
  MutexLock lock(mutex_);
  while (true) {
    if (!unacked_.empty() && MonotonicNs() - last_ack_progress_ns_ > resend_ns) {
      // No acknowledgement for a while: the replay server may be new. It
      // drops what it already holds, so resending is safe.
      std::vector<ddpgfd_msgs::transition_batch_t> copy;
      copy.reserve(unacked_.size());
      for (const auto& [seq, b] : unacked_) {
        copy.push_back(b);
        copy.back().first_unacked_seq = unacked_.begin()->first;
      }
      last_ack_progress_ns_ = MonotonicNs();
      lock.Unlock();
      spdlog::info("resending {} unacknowledged batch(es) from seq {}", copy.size(), copy.front().seq);
      for (auto& b : copy) Publish(std::move(b));
      lock.Lock();
    }
    if (!wait || stop_ || unacked_.size() < static_cast<size_t>(config_.max_unacked)) return;
    lock.WaitFor(wake_, std::chrono::milliseconds(100));
    heartbeat_.Beat();  // waiting for acknowledgements is the loop running
    if (while_waiting) {
      lock.Unlock();
      while_waiting();
      lock.Lock();
    }
  }
}

void ActorService::PublishStats(double steps_per_s, bool waiting) {
  ddpgfd_msgs::actor_stats_t s{};
  s.utime = NowUtime();
  s.seq = stats_seq_++;
  s.actor_id = config_.actor_id;
  s.host = ThisProcess().host;
  s.pid = ThisProcess().pid;
  s.start_utime = ThisProcess().start_utime;
  s.is_eval = config_.eval;
  s.env_steps_total = env_steps_.load();
  s.episodes_total = episodes_;
  s.transitions_sent = transitions_sent_;
  s.policy_version = policy_version();
  s.steps_per_s = static_cast<float>(steps_per_s);
  s.waiting = waiting;
  {
    MutexLock lock(mutex_);
    s.unacked_batches = static_cast<int64_t>(unacked_.size());
    s.dropped_batches = dropped_batches_;
    s.refused_messages = refused_messages_;
  }
  stats_pub_.PublishBestEffort(s);
}

void ActorService::WriteSummary() const {
  if (config_.summary_out.empty()) return;
  nlohmann::json recent = {{"episodes", recent_.size()}};
  int64_t successes = 0;
  double sparse = 0, shaped = 0, final_shaped = 0;
  for (const Outcome& o : recent_) {
    successes += o.success ? 1 : 0;
    sparse += o.sparse_return;
    shaped += o.shaped_return;
    final_shaped += o.final_shaped;
  }
  const double n = std::max<double>(1.0, static_cast<double>(recent_.size()));
  recent["successes"] = successes;
  recent["mean_sparse_return"] = sparse / n;
  recent["mean_shaped_return"] = shaped / n;
  recent["mean_final_shaped"] = final_shaped / n;
  nlohmann::json totals = {{"env_steps", env_steps()},          {"episodes", episodes_},
                                 {"successes", successes_},           {"aborted_episodes", aborted_episodes_},
                                 {"batches", batches_sent()},         {"policy_version", policy_version()},
                                 {"dropped_batches", dropped_batches()}, {"refused_messages", refused_messages()},
                                 {"acked_through", acked_through()}, {"recent", recent},
                                 {"noise_free", nlohmann::json::array()}};
  for (const auto& [utime, success] : noise_free_) totals["noise_free"].push_back({utime, success});
  try {
    WriteFileAtomically(config_.summary_out, totals.dump(2) + "\n");
  } catch (const std::runtime_error& e) {
    spdlog::warn("summary_out: {} (tried again with the next stats)", e.what());
  }
}

void ActorService::Run() {
  const auto stats_ns = static_cast<int64_t>(config_.stats_every_s * 1e9);
  int64_t last_stats_ns = MonotonicNs(), steps_at_stats = 0;
  auto maybe_stats = [&](bool waiting) {
    heartbeat_.Beat();  // every step and every wait passes here
    const int64_t now = MonotonicNs();
    if (now - last_stats_ns < stats_ns) return;
    PublishStats(static_cast<double>(env_steps_ - steps_at_stats) * 1e9 / static_cast<double>(now - last_stats_ns), waiting);
    WriteSummary();
    last_stats_ns = now;
    steps_at_stats = env_steps_;
  };
  // Wait for weights (unless acting with initial ones).
  {
    MutexLock lock(mutex_);
    while (!stop_ && !policy_) {
      lock.WaitFor(wake_, std::chrono::milliseconds(100));
      lock.Unlock();
      maybe_stats(true);
      lock.Lock();
    }
    if (stop_) return;
  }
  const auto seed = static_cast<uint64_t>(config_.seed), id = static_cast<uint64_t>(config_.actor_id);
  std::mt19937_64 rng(DeriveSeed(seed, "action-noise", id));
  core::ActionNoise noise(config_.noise, config_.noise_correlation);
  const bool noisy = !config_.eval && config_.noise > 0.0;
  // Episode seeds: a stream per actor, evaluators apart from training actors.
  uint64_t episode_seed = DeriveSeed(seed, config_.eval ? "eval-episodes" : "episodes", id);
  nn::MlpWorkspace ws;
  std::vector<float> action;
  int64_t eval_version = -3;
  int eval_done = 0;
  while (true) {
    if (config_.max_env_steps > 0 && env_steps_ >= config_.max_env_steps) break;
    if (config_.max_episodes > 0 && episodes_ >= config_.max_episodes) break;
    {
      MutexLock lock(mutex_);
      if (config_.eval) {
        // An evaluator scores each weights version it sees over eval_episodes
        // episodes, then waits for a newer one instead of spinning.
        if (policy_->version != eval_version) {
          eval_version = policy_->version;
          eval_done = 0;
        }
        while (!stop_ && eval_done >= config_.eval_episodes && policy_->version == eval_version) {
          lock.WaitFor(wake_, std::chrono::milliseconds(100));
          lock.Unlock();
          maybe_stats(true);
          lock.Lock();
        }
        if (policy_->version != eval_version) {
          eval_version = policy_->version;
          eval_done = 0;
        }
        ++eval_done;
      }
      if (stop_) break;
    }
    const auto start = std::chrono::steady_clock::now();
    core::Episode episode;
    std::shared_ptr<const core::Policy> policy;
    {
      MutexLock lock(mutex_);
      policy = policy_;  // one version per episode
    }
    env_->SetPolicyVersion(policy->version);
    auto obs = env_->Reset(episode_seed++);
    noise.Reset();  // each episode's noise starts afresh
    {
      MutexLock lock(mutex_);
      if (stop_) break;
    }
    // A training actor's noise-free evaluation episode (eval_every_episodes).
    const bool eval_episode = !config_.eval && config_.eval_every_episodes > 0 &&
                              (episodes_ + 1) % config_.eval_every_episodes == 0;
    ddpgfd_msgs::episode_report_t report{};
    bool aborted = false;
    report.steps_to_success = -1;
    for (int t = 0; t < env_->max_steps(); ++t) {
      policy->Act(obs, action, ws);
      if (noisy && !eval_episode) {
        noise.Perturb(action, rng);
      }
      const auto r = env_->Step(action);
      if (r.aborted) {
        aborted = true;
        break;
      }
      const float reward = core::TrainingReward(config_.reward, r.sparse_reward, r.shaped_reward);
      episode.steps.push_back({obs, action, reward, r.shaped_reward});
      report.sparse_return += r.sparse_reward;
      report.shaped_return += r.shaped_reward;
      report.final_shaped = r.shaped_reward;
      obs = r.obs;
      ++env_steps_;
      // Under the shaped reward a training episode runs on past the goal
      // (sim::EndOfEpisode); its success is the first step there.
      if (r.success && !report.success) {
        report.success = true;
        report.steps_to_success = t + 1;
      }
      if (const sim::EpisodeEnd end = sim::EndOfEpisode(r, config_.reward, /*stop_at_goal=*/config_.eval); end.over) {
        episode.terminated = end.terminal;
        break;
      }
    }
    if (aborted) {
      ++aborted_episodes_;
      continue;  // not data: neither sent nor reported
    }
    episode.final_obs = obs;
    const int64_t episode_id = episodes_++;
    successes_ += report.success ? 1 : 0;
    if (!config_.eval) {
      SendBatch(msgs::EpisodeToBatch(episode, config_.n_step, static_cast<float>(config_.gamma), false, policy->version,
                               config_.actor_id, episode_id));
    }
    report.utime = NowUtime();
    report.seq = report_seq_++;
    report.actor_id = config_.actor_id;
    report.episode_id = episode_id;
    report.is_eval = config_.eval || eval_episode;
    report.task = config_.task;
    report.reward = std::string(core::Name(config_.reward));
    report.policy_version = policy->version;
    report.steps = static_cast<int32_t>(episode.steps.size());
    report.wall_s = static_cast<float>(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    report_pub_.PublishBestEffort(report);
    recent_.push_back({report.success != 0, report.sparse_return, report.shaped_return, report.final_shaped});
    if (eval_episode) noise_free_.emplace_back(report.utime, report.success != 0);
    if (noise_free_.size() > 10000) noise_free_.pop_front();
    while (recent_.size() > static_cast<size_t>(config_.eval_episodes)) recent_.pop_front();
    if (!config_.eval) {
      bool waiting;
      {
        MutexLock lock(mutex_);
        waiting = !config_.never_wait && unacked_.size() >= static_cast<size_t>(config_.max_unacked);
      }
      maybe_stats(waiting);
      ServiceWindow(!config_.never_wait, [&] { maybe_stats(true); });
    }
    maybe_stats(false);
  }
  // Give the replay server a moment to acknowledge the last batches: a
  // robot's data must not be lost at the stop. What is unacknowledged is sent
  // again at once and then every second, not every resend_after_s: a server
  // that came up after the last resend hears of it only from a resend (a
  // robot actor stopped just after a replay restart once lost two batches,
  // its next resend due 0.1 s before the end of this wait).
  {
    MutexLock lock(mutex_);
    if (!unacked_.empty()) last_ack_progress_ns_ = 0;
  }
  constexpr double kStopResendS = 1.0;
  const int64_t deadline = MonotonicNs() + static_cast<int64_t>(config_.resend_after_s * 1e9);
  while (true) {
    ServiceWindow(false, {}, kStopResendS);
    MutexLock lock(mutex_);
    if (unacked_.empty() || MonotonicNs() >= deadline) break;
    lock.WaitFor(wake_, std::chrono::milliseconds(50));
  }
  {
    MutexLock lock(mutex_);
    if (!unacked_.empty()) spdlog::warn("stopping with {} unacknowledged batch(es)", unacked_.size());
  }
  PublishStats(0.0, false);
}

}  // namespace ddpgfd::actor
