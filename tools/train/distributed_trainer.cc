#include "tools/train/distributed_trainer.h"

#include <csignal>
#include <cstring>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "core/policy.h"
#include "common/bus/bus.h"
#include "tools/security/dds_credentials.h"
#include "common/error.h"
#include "common/time.h"
#include "common/process/child_process.h"
#include "core/observation_normalizer.h"
#include "nn/param_file.h"
#include "tools/train/task_normalizer.h"
#include "sim/environment.h"
#include "sim/insertion_task.h"
#include "msgs/demo_log.h"
#include "tools/demos/demo_recorder.h"
#include "tools/train/train_outputs.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_watch.h"
#include "tools/robot/operator_clear.h"
#include <fstream>

#include <nlohmann/json.hpp>

namespace ddpgfd::train {

namespace fs = std::filesystem;

namespace {

std::string FindProgram(const std::string& bin_dir, const std::string& name, const std::string& build_subdir) {
  std::string dir = bin_dir;
  if (dir.empty()) dir = fs::read_symlink("/proc/self/exe").parent_path().string();
  for (const fs::path& candidate : {fs::path(dir) / name, fs::path(dir) / ".." / build_subdir / name}) {
    if (fs::exists(candidate)) return fs::canonical(candidate).string();
  }
  throw StartupError("--distributed: cannot find " + name + " next to ddpgfd (" + dir + ")");
}

std::string Str(double v) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.9g", v);
  return b;
}

// What the launcher hears from the stack.
struct StackView {
  std::mutex mutex;
  std::map<int32_t, int64_t> actor_steps;  // sim actors' env steps (--robot: from their files)
  int64_t learner_step = 0, policy_version = -1;
  double updates_per_s = 0, replay_ratio = 0;
  int64_t replay_size = 0;
  // The robot actors (ids from RobotOptions::kFirstActorId): their steps, and
  // their noise-free episodes (robot minutes since the start, success), all
  // from the actors' --summary_out files.
  std::map<int32_t, int64_t> robot_steps;
  std::vector<std::pair<double, bool>> robot_evals;
  int64_t robot_episodes = 0, robot_successes = 0;

  int64_t EnvSteps() {
    int64_t total = 0;
    for (const auto& [id, steps] : actor_steps) total += steps;
    return total;
  }
  int64_t RobotSteps() {
    int64_t total = 0;
    for (const auto& [id, steps] : robot_steps) total += steps;
    return total;
  }
  // Success of the last `n` noise-free robot episodes (-1: none yet).
  double RobotSuccess(size_t n) {
    if (robot_evals.empty()) return -1;
    const size_t from = robot_evals.size() > n ? robot_evals.size() - n : 0;
    int ok = 0;
    for (size_t i = from; i < robot_evals.size(); ++i) ok += robot_evals[i].second ? 1 : 0;
    return static_cast<double>(ok) / static_cast<double>(robot_evals.size() - from);
  }
};

bool IsRobotActor(int32_t id) { return id >= RobotOptions::kFirstActorId && id < 1000; }

std::string ActorSummaryPath(const std::string& out, int id) { return out + "/logs/actor-" + std::to_string(id) + ".json"; }

std::string EvaluatorSummaryPath(const std::string& out) { return out + "/logs/evaluator.json"; }

// A JSON object a child wrote (atomically), or nullopt while there is none.
std::optional<nlohmann::json> ReadChildJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return std::nullopt;
  return j;
}

int64_t JsonCount(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number_integer() ? j[key].get<int64_t>() : 0;
}

// A number from a JSON file a child wrote; throws StartupError naming the file.
int64_t ReadCount(const std::string& path, const char* key) {
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_integer()) {
    throw StartupError("--distributed: " + path + " holds no '" + key + "' (did the process finish?)");
  }
  return j[key].get<int64_t>();
}

// deploy/config/safety-contact.toml of the source tree the binaries were built from.
std::string FindSafetyConfig(const std::string& bin_dir) {
  std::string dir = bin_dir;
  if (dir.empty()) dir = fs::read_symlink("/proc/self/exe").parent_path().string();
  for (const fs::path& candidate : {fs::path(dir) / ".." / ".." / "deploy" / "config" / "safety-contact.toml",
                                    fs::path(dir) / ".." / "deploy" / "config" / "safety-contact.toml",
                                    fs::path("/etc/ddpgfd/safety-contact.toml")}) {
    if (fs::exists(candidate)) return fs::canonical(candidate).string();
  }
  throw StartupError("--robot: cannot find deploy/config/safety-contact.toml beside " + dir + " (give --safety-config)");
}

// Ctrl-C or SIGTERM on the launcher: stop the stack cleanly and still write
// the outputs (the children, in the same process group, may get it too).
std::atomic<bool> g_interrupted{false};
void OnInterrupt(int) { g_interrupted = true; }

void StopChild(ChildProcess& child, const std::string& name, int64_t timeout_ms) {
  child.Signal(SIGTERM);
  if (!child.Wait(timeout_ms)) {
    std::fprintf(stderr, "warning: %s did not stop in %ld ms; killed\n", name.c_str(), static_cast<long>(timeout_ms));
    child.Signal(SIGKILL);
    child.Wait(5000);
  }
}

}  // namespace

TrainResult TrainDistributed(const TrainConfig& config, const DistributedOptions& options,
                             const std::function<void(const std::string&)>& progress) {
  config.Validate();
  if (config.algo != Algo::kDdpgfd) throw StartupError("--distributed: trains ddpgfd (DDPG with --no-demos); --algo bc runs in one process");
  if (config.takeover > 0.0) throw StartupError("--takeover: in one process only (the actors have no demonstrator), not with --distributed");
  if (options.actors < (options.robot.enabled ? 0 : 1) || options.actors > 256) {
    throw StartupError("--actors: must be in [1, 256] ([0, 256] with --robot)");
  }
  if (config.out.empty()) throw StartupError("--out: an output directory is required");
  const RobotOptions& ro = options.robot;
  if (ro.enabled) {
    if (!sim::IsInsertionTask(config.task)) throw StartupError("--robot: the arm runs peg | drive | clip | cable, not '" + config.task + "'");
    if (ro.actors < 1 || ro.actors > 16) throw StartupError("--robot-actors: must be in [1, 16]");
    if (ro.auto_clear && ro.driver_backend != "mujoco_twin") {
      throw StartupError("--auto-clear: only with the twin (on a real arm an operator clears a fault)");
    }
    if (!(ro.minutes >= 0)) throw StartupError("--robot-minutes: must be >= 0");
  }
  const auto start = std::chrono::steady_clock::now();
  const TrainConfig& c = config;
  fs::create_directories(c.out + "/logs");
  // A reused OUT keeps no totals of an earlier run's children (progress reads them).
  for (const auto& entry : fs::directory_iterator(c.out + "/logs")) {
    if (entry.path().extension() == ".json") fs::remove(entry.path());
  }
  auto env = sim::MakeEnvironment(c.task);

  TrainResult result;
  std::string demo_log;
  if (c.HasDemos()) {
    core::DemoSet set;
    if (c.DemoCount() > 0) {
      set = demos::RecordDemos(c.task, c.DemoCount(), static_cast<uint64_t>(c.seed));
      demo_log = c.out + "/demos.lcmlog";
      msgs::WriteDemoLog(demo_log, set, c.n_step, c.learner.gamma);
    } else {
      demo_log = fs::absolute(c.demos).string();
      set = msgs::ReadDemoLog(demo_log, c.task);
    }
    int64_t steps = 0;
    for (const auto& e : set.episodes) steps += static_cast<int64_t>(e.steps.size());
    result.demos = static_cast<int>(set.episodes.size());
    result.demo_success = static_cast<double>(set.episodes.size()) / std::max(1, set.attempts);
    result.demo_mean_steps = static_cast<double>(steps) / std::max<double>(1, static_cast<double>(set.episodes.size()));
  }

  // One-host stacks stay on this host: Cyclone DDS on loopback, on this
  // run's own domain (a quickstart on a lab network joined its domain 0).
  bus::BusConfig bus_config;
  bus_config.dds_domain_id = options.dds_domain >= 0 ? options.dds_domain : 1 + static_cast<int32_t>(getpid() % 230);
  bus_config.dds_config = options.dds_config.empty() ? bus::HostLocalDdsConfig() : options.dds_config;
  bus_config.Validate();
  // Every process presents its role's certificate on the training domain;
  // ephemeral credentials keep a one-host run one command.
  std::unique_ptr<security::TemporaryCredentials> ephemeral_credentials;
  std::string security_dir;
  if (options.dds_security.empty()) {
    ephemeral_credentials = std::make_unique<security::TemporaryCredentials>();
    security_dir = ephemeral_credentials->dir();
  } else if (options.dds_security != "off") {
    security_dir = fs::absolute(options.dds_security).string();
  }
  const std::vector<std::string> bus_args{"--bus.dds_domain_id", std::to_string(bus_config.dds_domain_id),
                                          "--bus.dds_config", bus_config.dds_config};
  auto with_bus = [&](std::vector<std::string> argv, const std::string& role) {
    argv.insert(argv.end(), bus_args.begin(), bus_args.end());
    if (!security_dir.empty()) argv.insert(argv.end(), {"--bus.dds_security", security_dir, "--bus.dds_role", role});
    return argv;
  };
  if (!security_dir.empty()) {  // a bad directory fails here, with one line, before anything starts
    for (const auto& role : bus::DdsRoles()) {
      bus::BusConfig check = bus_config;
      check.dds_security = security_dir;
      check.dds_role = std::string(role.role);
      (void)bus::EffectiveDdsConfig(check);
    }
  }
  // A training sim actor's part of env_steps (rounded up: together they do at least env_steps).
  const int64_t share = (c.env_steps + std::max(1, options.actors) - 1) / std::max(1, options.actors);
  // The stack's view, over the same buses the processes use.
  bus::Bus bus(bus_config);
  StackView view;
  std::vector<bus::Subscription> subs;
  // Telemetry for the progress line's display only (updates, ratio, size,
  // version); steps, episodes and the curves come from the children's files.
  subs.push_back(bus.Subscribe<ddpgfd_msgs::learner_stats_t>(bus::kLearnerStats, [&](const ddpgfd_msgs::learner_stats_t& s) {
    std::lock_guard lock(view.mutex);
    view.learner_step = s.learner_step;
    view.policy_version = s.policy_version;
    view.updates_per_s = s.updates_per_s;
  }));
  subs.push_back(bus.Subscribe<ddpgfd_msgs::replay_stats_t>(bus::kReplayStats, [&](const ddpgfd_msgs::replay_stats_t& s) {
    std::lock_guard lock(view.mutex);
    view.replay_ratio = s.replay_ratio;
    view.replay_size = s.size;
  }));

  const std::string replay_bin = FindProgram(options.bin_dir, "ddpgfd-replay", "replay_server");
  const std::string learner_bin = FindProgram(options.bin_dir, "ddpgfd-learner", "learner");
  const std::string actor_bin = FindProgram(options.bin_dir, "ddpgfd-actor", "actor");
  const std::string gamma = Str(c.learner.gamma), n_step = std::to_string(c.n_step);
  const std::string reward(core::Name(c.reward));
  // The learner links no simulator: the task's normaliser reaches it as a file.
  const std::string normalizer_file = c.out + "/normalizer.nn";
  WriteNormalizer(normalizer_file, TaskNormalizer(c.task));
  std::vector<std::string> replay_args{replay_bin, "--task", c.task, "--obs_dim", std::to_string(env->obs_dim()),
                                       "--act_dim", std::to_string(env->act_dim()), "--n_step", n_step, "--gamma", gamma,
                                       "--reward", reward, "--capacity", std::to_string(c.replay.capacity),
                                       "--alpha", Str(c.replay.alpha), "--demo_fraction", Str(c.replay.demo_fraction),
                                       "--rate_limiter.replay_ratio", std::to_string(c.updates_per_step),
                                       "--rate_limiter.min_size", std::to_string(c.batch), "--seed", std::to_string(c.seed),
                                       "--data_dir", c.out + "/replay"};
  if (!demo_log.empty()) replay_args.insert(replay_args.end(), {"--demos", demo_log});
  std::vector<std::string> learner_args{learner_bin, "--normalizer", normalizer_file, "--seed", std::to_string(c.seed),
                                        "--threads", std::to_string(c.threads), "--batch", std::to_string(c.batch),
                                        "--beta", Str(c.beta), "--pretrain_updates", std::to_string(c.HasDemos() ? c.pretrain_updates : 0),
                                        "--pretrain_critic_only", c.pretrain_critic_only ? "true" : "false",
                                        "--publish_every", std::to_string(options.publish_every),
                                        "--checkpoint_dir", c.out + "/checkpoints", "--policy_out", c.out + "/policy.nn",
                                        "--learner.actor_lr", Str(c.learner.actor_lr), "--learner.critic_lr", Str(c.learner.critic_lr),
                                        "--learner.gamma", gamma, "--learner.lambda1", Str(c.learner.lambda1),
                                        "--learner.lambda2", Str(c.learner.lambda2), "--learner.lambda3", Str(c.learner.lambda3),
                                        "--learner.eps", Str(c.learner.eps), "--learner.eps_demo", Str(c.learner.eps_demo),
                                        "--learner.target_period", std::to_string(c.learner.target_period),
                                        "--learner.tau", Str(c.learner.tau), "--learner.bc_weight", Str(c.learner.bc_weight),
                                        "--learner.bc_halflife", Str(c.learner.bc_halflife),
                                        "--learner.q_filter", c.learner.q_filter ? "true" : "false",
                                        "--learner.critics", std::to_string(c.learner.critics),
                                        "--learner.target_clip", c.learner.target_clip ? "true" : "false", "--reward", reward,
                                        "--learner.reset_every", std::to_string(c.learner.reset_every),
                                        "--learner.resets", std::to_string(c.learner.resets),
                                        "--learner.reset_keep", Str(c.learner.reset_keep),
                                        "--learner.critic_layer_norm", c.learner.critic_layer_norm ? "true" : "false",
                                        "--learner.kernels", c.learner.kernels, "--hidden"};
  for (int32_t width : c.hidden) learner_args.push_back(std::to_string(width));
  auto actor_args = [&](int id, bool eval) {
    // One base seed: each actor derives its own streams from it and its id.
    std::vector<std::string> a{actor_bin, "--task", c.task, "--reward", reward, "--actor_id", std::to_string(id),
                               "--seed", std::to_string(c.seed), "--noise", Str(c.noise), "--noise_correlation",
                               Str(c.noise_correlation), "--n_step", n_step,
                               "--gamma", gamma};
    // The evaluator's file holds its last eval_episodes outcomes: the curve's points.
    if (eval) {
      a.insert(a.end(), {"--eval", "true", "--eval_episodes", std::to_string(c.eval_episodes), "--summary_out",
                         EvaluatorSummaryPath(c.out)});
    }
    // Training sim actors stop on their own at their share of the budget and
    // say what they did in a file: the run's length and its summary come
    // from the launcher's own children, not from telemetry anyone on the bus
    // can send (a forged ACTOR_STATS once ended a run after 515 steps).
    if (!eval && !ro.enabled && !IsRobotActor(id)) a.insert(a.end(), {"--max_env_steps", std::to_string(share)});
    if (!eval) a.insert(a.end(), {"--summary_out", ActorSummaryPath(c.out, id)});
    return a;
  };
  const std::string logs = c.out + "/logs/";
  // The robot stack first: the gate holds the arm while the rest starts.
  std::unique_ptr<ChildProcess> driver, gate;
  std::vector<std::unique_ptr<ChildProcess>> robot_actors;
  std::unique_ptr<msgs::RobotBusWatch> robot_watch;
  std::string key_file;
  if (ro.enabled) {
    key_file = ro.key_file.empty() ? c.out + "/robot.keys" : ro.key_file;
    if (ro.key_file.empty() && !fs::exists(key_file)) {
      if (Status st = msgs::WriteNewKeyFile(key_file); !st.ok()) throw StartupError("--robot: " + st.message());
    }
    robot_watch = std::make_unique<msgs::RobotBusWatch>(bus, msgs::LoadWatchKeys(key_file));
    const std::string safety_config = ro.safety_config.empty() ? FindSafetyConfig(options.bin_dir) : ro.safety_config;
    driver = std::make_unique<ChildProcess>(
        std::vector<std::string>{FindProgram(options.bin_dir, "ddpgfd-driver", "robot_driver"), "--driver.key_file",
                                 key_file, "--driver.backend", ro.driver_backend, "--twin.task", c.task, "--twin.seed",
                                 std::to_string(c.seed)},
        logs + "driver.log");
    std::vector<std::string> gate_args{FindProgram(options.bin_dir, "ddpgfd-safety", "safety"), "--config", safety_config,
                                       "--safety.key_file", key_file, "--safety.actor_ids"};
    for (int i = 0; i < ro.actors; ++i) gate_args.push_back(std::to_string(RobotOptions::kFirstActorId + i));
    gate = std::make_unique<ChildProcess>(gate_args, logs + "safety.log");
    if (!robot_watch->WaitForStatus([](const auto&) { return true; }, std::chrono::seconds(20)) ||
        !robot_watch->WaitForState(0, std::chrono::seconds(20))) {
      throw StartupError("--robot: no SAFETY_STATUS and ROBOT_STATE within 20 s (see " + logs + "driver.log, safety.log)");
    }
  }
  auto replay = std::make_unique<ChildProcess>(with_bus(replay_args, "replay"), logs + "replay.log");
  auto learner = std::make_unique<ChildProcess>(with_bus(learner_args, "learner"), logs + "learner.log");
  std::vector<std::unique_ptr<ChildProcess>> actors;
  actors.reserve(static_cast<size_t>(options.actors));
  for (int i = 0; i < options.actors; ++i) {
    actors.push_back(std::make_unique<ChildProcess>(with_bus(actor_args(i, false), "actor"), logs + "actor-" + std::to_string(i) + ".log"));
  }
  for (int i = 0; i < (ro.enabled ? ro.actors : 0); ++i) {
    const int id = RobotOptions::kFirstActorId + i;
    auto a = actor_args(id, false);
    a.insert(a.end(), {"--env", "robot", "--robot.key_file", key_file, "--eval_every_episodes",
                       std::to_string(ro.eval_every_episodes)});
    if (!ro.policy.empty()) {
      a.insert(a.end(), {"--policy", fs::absolute(ro.policy).string()});
    } else {
      a.insert(a.end(), {"--initial_weights", "true"});
    }
    robot_actors.push_back(std::make_unique<ChildProcess>(with_bus(a, "actor"), logs + "robot-actor-" + std::to_string(i) + ".log"));
  }
  std::unique_ptr<ChildProcess> evaluator, mirror;
  if (options.evaluator) evaluator = std::make_unique<ChildProcess>(with_bus(actor_args(1000, true), "evaluator"), logs + "evaluator.log");
  if (options.mirror) {
    mirror = std::make_unique<ChildProcess>(with_bus({FindProgram(options.bin_dir, "ddpgfd-mirror", "tools")}, "mirror"),
                                            logs + "mirror.log");
  }

  // Watch: progress once a second, curve points every eval_every env steps.
  int64_t next_point = 0;
  // The curve: the evaluator's last eval_episodes outcomes, from its own file.
  auto evaluation = [&] {
    CurvePoint p;
    const auto j = ReadChildJson(EvaluatorSummaryPath(c.out));
    if (!j || !j->contains("recent") || !(*j)["recent"].is_object()) return std::make_pair(p, int64_t{0});
    const nlohmann::json& r = (*j)["recent"];
    if (const int64_t n = JsonCount(r, "episodes"); n > 0) {
      p.success_rate = static_cast<double>(JsonCount(r, "successes")) / static_cast<double>(n);
      p.mean_return = r.value(c.reward == core::RewardKind::kSparse ? "mean_sparse_return" : "mean_shaped_return", 0.0);
      p.mean_shaped = r.value("mean_final_shaped", 0.0);
    }
    return std::make_pair(p, JsonCount(*j, "episodes"));
  };
  auto point = [&](int64_t step) {
    CurvePoint p = evaluation().first;
    p.env_step = step;
    p.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.curve.push_back(p);
  };
  // Under --robot: every actor's steps, the robot's episodes and its
  // noise-free outcomes, from the actors' own --summary_out files.
  const int64_t start_utime = NowUtime();
  auto read_robot_files = [&] {
    std::vector<std::pair<int64_t, bool>> evals;  // (utime, success)
    std::lock_guard lock(view.mutex);
    view.robot_episodes = view.robot_successes = 0;
    for (int i = 0; i < options.actors; ++i) {
      if (const auto j = ReadChildJson(ActorSummaryPath(c.out, i))) view.actor_steps[i] = JsonCount(*j, "env_steps");
    }
    for (int i = 0; i < ro.actors; ++i) {
      const int id = RobotOptions::kFirstActorId + i;
      const auto j = ReadChildJson(ActorSummaryPath(c.out, id));
      if (!j) continue;
      view.robot_steps[id] = JsonCount(*j, "env_steps");
      view.robot_episodes += JsonCount(*j, "episodes");
      view.robot_successes += JsonCount(*j, "successes");
      if (!j->contains("noise_free") || !(*j)["noise_free"].is_array()) continue;
      for (const auto& e : (*j)["noise_free"]) {
        if (e.is_array() && e.size() == 2 && e[0].is_number_integer() && e[1].is_boolean()) {
          evals.emplace_back(e[0].get<int64_t>(), e[1].get<bool>());
        }
      }
    }
    std::sort(evals.begin(), evals.end());
    view.robot_evals.clear();
    for (const auto& [utime, success] : evals) {
      view.robot_evals.emplace_back(static_cast<double>(utime - start_utime) / 60e6, success);
    }
  };
  // Training sim actors' progress, from their --summary_out files.
  std::vector<int64_t> file_steps(actors.size(), 0);
  std::vector<std::chrono::steady_clock::time_point> moved(actors.size(), std::chrono::steady_clock::now());
  std::string failure;
  int gate_faults = 0, auto_clears = 0;
  int64_t last_fault_utime = 0;
  bool was_fault = false;
  struct sigaction on_interrupt{};
  on_interrupt.sa_handler = OnInterrupt;
  sigemptyset(&on_interrupt.sa_mask);
  struct sigaction old_int{}, old_term{};
  sigaction(SIGINT, &on_interrupt, &old_int);
  sigaction(SIGTERM, &on_interrupt, &old_term);
  while (!g_interrupted) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    // Every other child must live as long as the run (the evaluator too: it draws the curve).
    const std::vector<std::pair<ChildProcess*, const char*>> services{
        {replay.get(), "ddpgfd-replay"}, {learner.get(), "ddpgfd-learner"}, {driver.get(), "ddpgfd-driver"},
        {gate.get(), "ddpgfd-safety"},   {evaluator.get(), "the evaluator"}, {mirror.get(), "ddpgfd-mirror"}};
    for (const auto& [child, name] : services) {
      if (g_interrupted) break;  // they may be stopping on the terminal's Ctrl-C
      if (child == nullptr) continue;
      if (auto status = child->Wait(0)) failure = std::string(name) + " exited with status " + std::to_string(*status);
    }
    // The actors too: a training sim actor that exits 0 has done its share; any
    // other exit (a crash, kill -9) ends the run with a non-zero status and
    // says so, rather than waiting for steps that will never come.
    size_t sim_done = 0;
    for (size_t i = 0; i < actors.size() + robot_actors.size() && failure.empty() && !g_interrupted; ++i) {
      const bool robot = i >= actors.size();
      ChildProcess& a = robot ? *robot_actors[i - actors.size()] : *actors[i];
      const auto status = a.Wait(0);
      if (status && !robot && !ro.enabled && *status == 0) {
        ++sim_done;
        continue;
      }
      if (!status) {
        if (robot || ro.enabled) continue;
        // Alive: has it moved lately? (A stopped or wedged actor would hang the run.)
        const auto j = ReadChildJson(ActorSummaryPath(c.out, static_cast<int>(i)));
        const int64_t now_steps = std::clamp<int64_t>(j ? JsonCount(*j, "env_steps") : 0, 0, share);
        const auto now = std::chrono::steady_clock::now();
        if (now_steps != file_steps[i]) {
          file_steps[i] = now_steps;
          moved[i] = now;
        } else if (now - moved[i] > std::chrono::duration<double>(options.actor_silence_s)) {
          failure = "actor " + std::to_string(i) + " made no progress for " +
                    std::to_string(static_cast<int>(options.actor_silence_s)) + " s (stuck at " +
                    std::to_string(now_steps) + " env steps in " + ActorSummaryPath(c.out, static_cast<int>(i)) + ")";
        }
        continue;
      }
      failure = (robot ? "robot actor " + std::to_string(i - actors.size()) : "actor " + std::to_string(i)) +
                " exited with status " + std::to_string(*status);
    }
    if (!failure.empty()) break;
    std::string gate_text;
    if (ro.enabled) {
      const auto status = robot_watch->status();
      const bool fault = status && status->state == ddpgfd_msgs::safety_status_t::STATE_FAULT;
      if (fault) {
        // A fault is counted once: when the gate enters FAULT (a fault that
        // follows a clear within the second begins at another tick).
        if (!was_fault || status->state_since_utime != last_fault_utime) {
          last_fault_utime = status->state_since_utime;
          ++gate_faults;
          if (progress) progress("the safety gate FAULTed (code " + std::to_string(status->fault_code) + ")");
        }
        if (ro.auto_clear && NowUtime() - status->state_since_utime > 2'000'000) {
          robot_tools::ClearOptions clear;
          clear.key_file = key_file;
          auto_clears += robot_tools::ClearFault(bus, clear) == 0 ? 1 : 0;
        }
      }
      was_fault = fault;
      static const char* const kStates[] = {"HOLD", "OK", "AGENT_STALE", "FAULT"};
      gate_text = status && status->state >= 0 && status->state <= 3 ? kStates[status->state] : "?";
    }
    int64_t steps = 0;
    for (size_t i = 0; i < actors.size(); ++i) {
      // A finished actor's file holds its last count.
      const auto j = ReadChildJson(ActorSummaryPath(c.out, static_cast<int>(i)));
      steps += std::clamp<int64_t>(j ? JsonCount(*j, "env_steps") : 0, 0, share);
    }
    const auto [eval_now, eval_total] = evaluation();
    if (ro.enabled) read_robot_files();
    char line[384];
    {
      std::lock_guard lock(view.mutex);
      if (ro.enabled) steps = view.RobotSteps();
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::snprintf(line, sizeof(line),
                    "env steps %7ld/%ld  updates %8ld  replay ratio %5.1f  size %7ld  eval success %5.1f%% (%ld episodes)  "
                    "weights v%ld  %.0fs",
                    static_cast<long>(steps), static_cast<long>(c.env_steps), static_cast<long>(view.learner_step),
                    view.replay_ratio, static_cast<long>(view.replay_size),
                    100.0 * eval_now.success_rate, static_cast<long>(eval_total), static_cast<long>(view.policy_version),
                    elapsed);
      if (ro.enabled) {
        const double robot = view.RobotSuccess(10);
        char more[192];
        std::snprintf(more, sizeof(more), "  | robot: %ld episodes, noise-free success %s (last 10), gate %s, %d fault(s)",
                      static_cast<long>(view.robot_episodes),
                      robot < 0 ? "-" : (std::to_string(static_cast<int>(std::lround(100 * robot))) + "%").c_str(),
                      gate_text.c_str(), gate_faults);
        std::strncat(line, more, sizeof(line) - std::strlen(line) - 1);
      }
    }
    if (progress) progress(line);
    while (next_point <= steps && next_point <= c.env_steps) {
      point(next_point);
      next_point += c.eval_every;
    }
    if (!ro.enabled && sim_done == actors.size()) break;  // every actor has done its share
    if (ro.enabled && steps >= c.env_steps) break;
    if (ro.enabled && ro.minutes > 0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(60.0 * ro.minutes)) {
      break;
    }
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (g_interrupted && progress) progress("interrupted: stopping the stack");
  // Clean stop: actors first (their last batches get acknowledged), then the
  // learner (final checkpoint and policy), then the replay server.
  for (auto& a : actors) a->Signal(SIGTERM);
  for (auto& a : robot_actors) a->Signal(SIGTERM);
  if (evaluator) evaluator->Signal(SIGTERM);
  for (size_t i = 0; i < actors.size(); ++i) StopChild(*actors[i], "actor " + std::to_string(i), 20000);
  for (size_t i = 0; i < robot_actors.size(); ++i) StopChild(*robot_actors[i], "robot actor " + std::to_string(i), 20000);
  if (evaluator) StopChild(*evaluator, "evaluator", 20000);
  StopChild(*learner, "learner", 60000);
  StopChild(*replay, "replay", 30000);
  if (mirror) StopChild(*mirror, "mirror", 10000);
  // The robot stack last: with no agent the gate has brought the arm to
  // rest; the driver holds it there as it stops.
  if (gate) StopChild(*gate, "safety gate", 10000);
  if (driver) StopChild(*driver, "driver", 10000);
  robot_watch.reset();
  subs.clear();
  if (!failure.empty()) throw StartupError("--distributed: " + failure + " (see " + logs + ")");

  // Final evaluation of the learner's policy, as the in-process trainer does.
  if (!fs::exists(c.out + "/policy.nn")) throw StartupError("--distributed: the learner left no policy; see " + logs);
  const core::Policy policy = core::LoadPolicyFile(c.out + "/policy.nn", env->obs_dim(), env->act_dim());
  nn::MlpWorkspace ws;
  const ActFn act = [&](const std::vector<float>& obs, std::vector<float>& action) { policy.Act(obs, action, ws); };
  auto eval_env = sim::MakeEnvironment(c.task);
  result.final_eval =
      Evaluate(c, act, *eval_env, c.final_eval_episodes, FinalEvaluationSeed(c.seed), &result.success_mean_steps);
  result.final_eval.env_step = c.env_steps;
  // The last curve points (the actors finished between two seconds).
  while (!ro.enabled && next_point <= c.env_steps) {
    point(next_point);
    next_point += c.eval_every;
  }
  if (ro.enabled) read_robot_files();  // their last words, written as they stopped
  {
    std::lock_guard lock(view.mutex);
    result.env_steps = view.EnvSteps();
    result.updates = view.learner_step;
    if (!ro.enabled) {
      // From the children's own files, never from telemetry.
      result.env_steps = 0;
      for (int i = 0; i < options.actors; ++i) result.env_steps += ReadCount(ActorSummaryPath(c.out, i), "env_steps");
      result.updates = ReadCount(c.out + "/checkpoints/latest.json", "updates");
    }
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json extra = {{"distributed",
                           {{"actors", options.actors}, {"publish_every", options.publish_every},
                            {"dds_domain", bus_config.dds_domain_id},
                            {"dds_host_local", options.dds_config.empty()},
                            {"dds_security", options.dds_security.empty() ? "ephemeral"
                                             : options.dds_security == "off" ? "off" : "credentials"}}}};
  if (ro.enabled) {
    std::lock_guard lock(view.mutex);
    // The robot's own curve: each noise-free robot episode, and the success
    // of the last 10 of them, against robot (wall) minutes.
    std::ofstream csv(c.out + "/robot_curve.csv");
    csv << "robot_minutes,success,success_last_10\n";
    nlohmann::json minutes_to_90 = nullptr;
    int ok = 0;
    for (size_t i = 0; i < view.robot_evals.size(); ++i) {
      ok += view.robot_evals[i].second ? 1 : 0;
      if (i >= 10) ok -= view.robot_evals[i - 10].second ? 1 : 0;
      const double rolling = static_cast<double>(ok) / static_cast<double>(std::min<size_t>(i + 1, 10));
      csv << view.robot_evals[i].first << "," << (view.robot_evals[i].second ? 1 : 0) << "," << rolling << "\n";
      if (minutes_to_90.is_null() && i + 1 >= 10 && rolling >= 0.9) minutes_to_90 = view.robot_evals[i].first;
    }
    const double final_success = view.RobotSuccess(10);
    extra["robot"] = {{"actors", ro.actors}, {"driver_backend", ro.driver_backend},
                      {"env_steps", view.RobotSteps()}, {"sim_env_steps", view.EnvSteps()},
                      {"minutes", result.wall_s / 60.0}, {"episodes", view.robot_episodes},
                      {"successes", view.robot_successes}, {"eval_episodes", view.robot_evals.size()},
                      {"robot_minutes_to_90", minutes_to_90},
                      {"final_success", final_success < 0 ? nlohmann::json(nullptr) : nlohmann::json(final_success)},
                      {"gate_faults", gate_faults}, {"auto_clears", auto_clears}};
    result.env_steps = view.RobotSteps() + view.EnvSteps();
  }
  WriteRunOutputs(c, result, extra);
  return result;
}

}  // namespace ddpgfd::train
