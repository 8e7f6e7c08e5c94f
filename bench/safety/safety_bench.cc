// bench/run safety: the safety gate and the MuJoCo twin at 1 kHz for
// --seconds under the standard load (a replay server, a learner and two
// peg actors at nice 10 on the same machine), a robot actor jogging the
// wrist through the gate, and cyclictest (rt-tests) at the same priority in
// the same run: the reference for what this kernel allows a FIFO thread.
// The gate runs under the allocation counter (LD_PRELOAD). Its own
// SAFETY_STATUS carries the loop's measurements; the last one is reported.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "common/process/child_process.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_messages.h"
#include "sim/insertion_env.h"
#include "tools/train/task_normalizer.h"

namespace fs = std::filesystem;
using namespace ddpgfd;

namespace {

// cyclictest's histogram (-h): "USEC COUNT" lines; returns the q-quantile.
double HistogramQuantile(const std::map<int64_t, int64_t>& histogram, double q) {
  int64_t total = 0;
  for (const auto& [us, n] : histogram) total += n;
  int64_t seen = 0;
  for (const auto& [us, n] : histogram) {
    seen += n;
    if (static_cast<double>(seen) >= q * static_cast<double>(total)) return static_cast<double>(us);
  }
  return histogram.empty() ? 0.0 : static_cast<double>(histogram.rbegin()->first);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench/run safety: the gate + twin at 1 kHz under load, beside cyclictest"};
  std::string bin = "build";
  double seconds = 120.0;
  int priority = 80;
  bool load = true;
  app.add_option("--bin", bin, "build tree with the ddpgfd-* programs")->capture_default_str();
  app.add_option("--seconds", seconds, "measuring window (>= 100 s covers 10^5 ticks)")->capture_default_str();
  app.add_option("--priority", priority, "SCHED_FIFO priority of the gate's loop and of cyclictest")->capture_default_str();
  app.add_flag("!--no-load", load, "without the two actors and the learner");
  CLI11_PARSE(app, argc, argv);

  const fs::path dir = fs::temp_directory_path() / ("ddpgfd-bench-safety-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string keys = (dir / "robot.keys").string();
  if (Status s = msgs::WriteNewKeyFile(keys); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 2;
  }
  const msgs::Key safety_key = msgs::RoleKey(keys, "safety");
  bus::Bus bus{bus::BusConfig{}};
  Mutex mutex;
  ddpgfd_msgs::safety_status_t last{};
  int64_t statuses = 0;
  auto sub = bus.Subscribe<ddpgfd_msgs::safety_status_t>(bus::kSafetyStatus, [&](const ddpgfd_msgs::safety_status_t& s) {
    if (!msgs::MessageMacMatches(s, bus::kSafetyStatus.name, safety_key)) return;
    MutexLock lock(mutex);
    last = s;
    ++statuses;
  });

  // What the load did during the window (its own telemetry).
  std::map<int32_t, int64_t> actor_steps_first, actor_steps_last;
  int64_t learner_first = -1, learner_last = -1;
  bool window_open = false;
  auto as = bus.Subscribe<ddpgfd_msgs::actor_stats_t>(bus::kActorStats, [&](const ddpgfd_msgs::actor_stats_t& a) {
    MutexLock lock(mutex);
    if (!window_open) return;
    actor_steps_first.emplace(a.actor_id, a.env_steps_total);
    actor_steps_last[a.actor_id] = a.env_steps_total;
  });
  auto ls = bus.Subscribe<ddpgfd_msgs::learner_stats_t>(bus::kLearnerStats, [&](const ddpgfd_msgs::learner_stats_t& l) {
    MutexLock lock(mutex);
    if (!window_open) return;
    if (learner_first < 0) learner_first = l.learner_step;
    learner_last = l.learner_step;
  });
  std::vector<std::unique_ptr<ChildProcess>> procs;
  auto start = [&](const std::vector<std::string>& command, const std::string& log) {
    procs.push_back(std::make_unique<ChildProcess>(command, (dir / log).string()));
  };
  if (load) {
    // The standard load: the learning stack's processes, niced.
    const std::string normalizer = (dir / "peg-normalizer.nn").string();
    train::WriteNormalizer(normalizer, train::TaskNormalizer("peg"));
    const std::string obs = std::to_string(sim::InsertionEnv::kObsDim), act = std::to_string(sim::InsertionEnv::kArmDofs);
    start({"/usr/bin/nice", "-n", "10", bin + "/replay_server/ddpgfd-replay", "--obs_dim", obs, "--act_dim", act,
           "--rate_limiter.replay_ratio", "40", "--rate_limiter.min_size", "500", "--log_level", "warn", "--data_dir",
           (dir / "replay").string()},
          "replay.log");
    start({"/usr/bin/nice", "-n", "10", bin + "/learner/ddpgfd-learner", "--normalizer", normalizer, "--log_level", "warn"},
          "learner.log");
    for (int i = 0; i < 2; ++i) {
      start({"/usr/bin/nice", "-n", "10", bin + "/actor/ddpgfd-actor", "--task", "peg", "--actor_id", std::to_string(i),
             "--log_level", "warn"},
            "actor-" + std::to_string(i) + ".log");
    }
  }
  const std::string counter = bin + "/common/libddpgfd_malloc_counter.so";
  start({bin + "/robot_driver/ddpgfd-driver", "--driver.key_file", keys, "--driver.rt_priority", std::to_string(priority),
         "--log_level", "warn"},
        "driver.log");
  start({"/usr/bin/env", "LD_PRELOAD=" + counter, bin + "/safety/ddpgfd-safety", "--safety.key_file", keys,
         "--safety.rt_priority", std::to_string(priority), "--log_level", "warn"},
        "safety.log");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  start({bin + "/tools/ddpgfd", "robot-jog", "--key-file", keys, "--joint", "6", "--velocity", "0.4", "--flip-s", "3"},
        "jog.log");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  std::fprintf(stderr, "safety: gate + twin%s for %.0f s, cyclictest beside it at FIFO %d\n",
               load ? " under load (replay, learner, 2 actors at nice 10)" : "", seconds, priority);
  const std::string histogram_file = (dir / "cyclictest.txt").string();
  ChildProcess cyclictest({"/usr/bin/cyclictest", "-m", "-q", "-p", std::to_string(priority), "-i", "1000", "-D",
                           std::to_string(static_cast<int>(seconds)), "-h", "20000"},
                          histogram_file);
  const ddpgfd_msgs::safety_status_t first = [&] {
    MutexLock lock(mutex);
    window_open = true;
    return last;
  }();
  const auto rc = cyclictest.Wait(static_cast<int64_t>(seconds * 1000) + 30000);
  int64_t env_steps = 0, updates = 0;
  const ddpgfd_msgs::safety_status_t s = [&] {
    MutexLock lock(mutex);
    window_open = false;
    for (const auto& [id, n] : actor_steps_last) env_steps += n - actor_steps_first[id];
    updates = learner_last - learner_first;
    return last;
  }();
  for (auto& p : procs) p->Signal(SIGTERM);
  for (auto& p : procs) (void)p->Wait(10000);
  if (s.ticks == 0 || rc.value_or(-1) != 0) {
    std::fprintf(stderr, "bench safety: no result (gate ticks %lld, cyclictest exit %d); logs in %s\n",
                 static_cast<long long>(s.ticks), rc.value_or(-1), dir.c_str());
    return 1;
  }

  std::map<int64_t, int64_t> histogram;
  std::ifstream in(histogram_file);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    int64_t us = 0, n = 0;
    if (fields >> us >> n && n > 0) histogram[us] += n;
  }
  const double cyclic_p99 = HistogramQuantile(histogram, 0.99);
  const int64_t ticks = s.ticks, missed = s.missed_ticks;
  nlohmann::json r = {
      {"benchmark", "safety"},
      {"seconds", seconds},
      {"load", load},
      {"priority", priority},
      {"realtime", static_cast<bool>(s.realtime)},
      {"ticks", ticks},
      {"wakeup_p50_us", s.wakeup_p50_us},
      {"wakeup_p99_us", s.wakeup_p99_us},
      {"wakeup_p999_us", s.wakeup_p999_us},
      {"wakeup_max_us", s.wakeup_max_us},
      {"missed_ticks", missed},
      {"missed_ticks_fraction", ticks + missed > 0 ? static_cast<double>(missed) / static_cast<double>(ticks + missed) : 1.0},
      {"loop_compute_p99_us", s.compute_p99_us},
      {"state_to_command_p99_us", s.state_to_command_p99_us},
      {"allocations", s.loop_allocations},
      {"minor_faults", s.loop_minor_faults},
      {"state_gaps", s.state_gaps},
      {"states_missed", s.states_missed},
      {"gate_state", s.state},
      {"fault_code", s.fault_code},
      {"ticks_in_window", ticks - first.ticks},
      {"load_env_steps_per_s", static_cast<double>(env_steps) / seconds},
      {"load_learner_updates_per_s", static_cast<double>(updates) / seconds},
      {"cyclictest_exit", rc.value_or(-1)},
      {"cyclictest_p50_us", HistogramQuantile(histogram, 0.50)},
      {"cyclictest_p99_us", cyclic_p99},
      {"cyclictest_p999_us", HistogramQuantile(histogram, 0.999)},
      {"cyclictest_max_us", histogram.empty() ? 0 : histogram.rbegin()->first},
      {"p99_vs_cyclictest", cyclic_p99 > 0 ? s.wakeup_p99_us / cyclic_p99 : 0.0},
  };
  std::fprintf(stderr,
               "gate: wake-up p50 %.0f / p99 %.0f / p99.9 %.0f / max %.0f us, missed %lld of %lld ticks, compute p99 %.0f "
               "us, state->command p99 %.0f us, %lld allocations, %lld page faults\n"
               "cyclictest: p50 %.0f / p99 %.0f / max %lld us; gate p99 / cyclictest p99 = %.2f\n"
               "load: %.0f env steps/s (2 actors), %.0f learner updates/s\n",
               s.wakeup_p50_us, s.wakeup_p99_us, s.wakeup_p999_us, s.wakeup_max_us, static_cast<long long>(missed),
               static_cast<long long>(ticks), s.compute_p99_us, s.state_to_command_p99_us,
               static_cast<long long>(s.loop_allocations), static_cast<long long>(s.loop_minor_faults),
               HistogramQuantile(histogram, 0.5), cyclic_p99,
               static_cast<long long>(histogram.empty() ? 0 : histogram.rbegin()->first), r["p99_vs_cyclictest"].get<double>(),
               static_cast<double>(env_steps) / seconds, static_cast<double>(updates) / seconds);
  std::printf("%s\n", r.dump().c_str());
  fs::remove_all(dir);
  return 0;
}
