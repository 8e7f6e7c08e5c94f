// bench/run stack: the distributed stack as processes on this host.
//  1. Learner updates/s inside the stack (replay + learner + a peg actor at
//     the paper's 40 updates per env step: the actor waits for the learner, as
//     sim actors do; the replay persisting what it ingests) against the same
//     learner's work in one process (sample, update, priorities, same sizes)
//     just before and just after; --repeats times; medians. Each repeat runs
//     the stack twice, without and with DDS Security (credentials made for
//     the run, every process presenting its role's certificate).
//  2. Replay ingest (agent transitions stored per second) and sampled items
//     per second with 1, 4 and 16 slot actors and a learner, no rate limit,
//     the server persisting (acks after fdatasync, group commit); without and
//     with DDS Security, and without durable acks.
//  3. Sampled items per second, and the median time from an actor sending a
//     transition to its first sampling (REPLAY_STATS).
// The last line of stdout is one JSON object.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

#include "common/bus/bus.h"
#include "common/process/child_process.h"
#include "common/time.h"
#include "tools/security/dds_credentials.h"
#include "learner/ddpgfd_update.h"
#include "replay_server/prioritized_replay.h"
#include "sim/insertion_env.h"
#include "tools/train/task_normalizer.h"

using namespace ddpgfd;
namespace fs = std::filesystem;

namespace {

struct Watch {
  std::mutex mutex;
  std::vector<ddpgfd_msgs::learner_stats_t> learner;
  std::vector<ddpgfd_msgs::replay_stats_t> replay;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void StopAll(std::vector<std::unique_ptr<ChildProcess>>& children) {
  for (auto& c : children) c->Signal(SIGTERM);
  for (auto& c : children) {
    if (!c->Wait(30000)) c->Signal(SIGKILL);
  }
  children.clear();
}

// The in-process trainer's learner loop on the same sizes: sample, update, priorities.
double InProcessUpdatesPerSecond(int obs, int act, int batch, double seconds) {
  learner::DdpgfdConfig c;
  c.obs_dim = obs;
  c.act_dim = act;
  learner::DdpgfdLearner learner(c);
  replay::ReplayConfig rc;
  rc.obs_dim = obs;
  rc.act_dim = act;
  rc.capacity = 100'000;
  rc.demo_capacity = 1;
  replay::PrioritizedReplay replay(rc);
  std::mt19937_64 rng(1);
  std::normal_distribution<float> g;
  for (int i = 0; i < 20'000; ++i) {
    core::Transition t;
    for (auto* v : {&t.s, &t.s_next, &t.s_n}) {
      v->resize(static_cast<size_t>(obs));
      for (auto& x : *v) x = g(rng);
    }
    t.a.resize(static_cast<size_t>(act));
    for (auto& x : t.a) x = std::clamp(g(rng), -1.0f, 1.0f);
    t.gamma_n = 0.9f;
    replay.Add(t);
  }
  replay::ReplaySample sample;
  std::vector<double> priorities;
  const int64_t end = MonotonicNs() + static_cast<int64_t>(seconds * 1e9);
  const int64_t start = MonotonicNs();
  int64_t updates = 0;
  while (MonotonicNs() < end) {
    replay.Sample(batch, 1.0, rng, sample);
    learner.Update(sample.batch, &priorities);
    for (size_t i = 0; i < sample.keys.size(); ++i) replay.UpdatePriority(sample.keys[i], priorities[i]);
    ++updates;
  }
  return static_cast<double>(updates) / (static_cast<double>(MonotonicNs() - start) * 1e-9);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench/run stack: learner updates/s in the stack vs in one process; replay ingest with 1/4/16 actors"};
  std::string bin = "build";
  double seconds = 20.0;
  std::vector<int> actor_counts{1, 4, 16};
  int batches_per_request = 32;  // the learner's default
  int repeats = 3;
  app.add_option("--bin", bin, "build tree with the ddpgfd-* programs")->capture_default_str();
  app.add_option("--seconds", seconds, "measuring window per phase")->capture_default_str();
  app.add_option("--actors", actor_counts, "actor counts of the ingest phase")->capture_default_str();
  app.add_option("--repeats", repeats, "back-to-back stack / one-process measurements (medians reported)")
      ->capture_default_str();
  app.add_option("--batches-per-request", batches_per_request, "the learner's minibatches per sample request")
      ->capture_default_str();
  bool ingest_only = false;
  app.add_flag("--ingest-only", ingest_only, "only the ingest phase (bench/run scaling)");
  CLI11_PARSE(app, argc, argv);
  if (ingest_only) repeats = 0;
  const fs::path dir = fs::temp_directory_path() / ("ddpgfd-bench-stack-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string replay_bin = bin + "/replay_server/ddpgfd-replay", learner_bin = bin + "/learner/ddpgfd-learner",
                    actor_bin = bin + "/actor/ddpgfd-actor";
  // The learner links no simulator: each task's normaliser reaches it as a file.
  const std::string peg_normalizer = (dir / "peg-normalizer.nn").string(), slot_normalizer = (dir / "slot-normalizer.nn").string();
  train::WriteNormalizer(peg_normalizer, train::TaskNormalizer("peg"));
  train::WriteNormalizer(slot_normalizer, train::TaskNormalizer("slot"));
  bus::Bus bus{bus::BusConfig{}};
  Watch watch;
  auto ls = bus.Subscribe<ddpgfd_msgs::learner_stats_t>(bus::kLearnerStats, [&](const auto& s) {
    std::lock_guard lock(watch.mutex);
    watch.learner.push_back(s);
  });
  auto rs = bus.Subscribe<ddpgfd_msgs::replay_stats_t>(bus::kReplayStats, [&](const auto& s) {
    std::lock_guard lock(watch.mutex);
    watch.replay.push_back(s);
  });
  auto window = [&](double warmup) {
    std::this_thread::sleep_for(std::chrono::duration<double>(warmup));
    std::lock_guard lock(watch.mutex);
    watch.learner.clear();
    watch.replay.clear();
  };
  nlohmann::json result = {{"benchmark", "stack"}, {"seconds", seconds}, {"batches_per_request", batches_per_request}};

  // 1. The learner inside the stack, on peg sizes, 64x64, batch 64.
  constexpr int kObs = sim::InsertionEnv::kObsDim, kAct = sim::InsertionEnv::kArmDofs, kBatch = 64;
  // The VM's speed drifts by 10-20% over minutes: each stack window sits
  // between two one-process windows and is compared with their mean; the
  // medians over the repeats are reported.
  const double inprocess_seconds = std::min(seconds, 10.0);
  // Credentials for the secure runs; `secure(argv, role)` adds a role's flags.
  const security::TemporaryCredentials credentials;
  auto secure = [&](std::vector<std::string> args, bool on, const std::string& role) {
    if (on) args.insert(args.end(), {"--bus.dds_security", credentials.dir(), "--bus.dds_role", role});
    return args;
  };
  std::map<bool, std::vector<double>> ratios, stack_runs, inprocess_runs, latencies;  // by security on
  double inprocess_before = repeats > 0 ? InProcessUpdatesPerSecond(kObs, kAct, kBatch, inprocess_seconds) : 0.0;
  for (int rep = 0; rep < repeats; ++rep) {
   for (const bool on : {false, true}) {
    std::vector<std::unique_ptr<ChildProcess>> procs;
    procs.push_back(std::make_unique<ChildProcess>(
        secure({replay_bin, "--obs_dim", std::to_string(kObs), "--act_dim", std::to_string(kAct),
                "--rate_limiter.replay_ratio", "40", "--rate_limiter.min_size", "1000", "--log_level", "warn",
                "--data_dir", (dir / ("replay-" + std::to_string(rep) + (on ? "-secure" : ""))).string()},
               on, "replay"),
        (dir / "replay.log").string()));
    procs.push_back(std::make_unique<ChildProcess>(
        secure({learner_bin, "--normalizer", peg_normalizer, "--pretrain_updates", "0", "--batch", std::to_string(kBatch),
                "--batches_per_request", std::to_string(batches_per_request), "--log_level", "warn"},
               on, "learner"),
        (dir / "learner.log").string()));
    procs.push_back(std::make_unique<ChildProcess>(
        secure({actor_bin, "--task", "peg", "--actor_id", "0", "--log_level", "warn"}, on, "actor"),
        (dir / "actor-0.log").string()));
    window(10.0);
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    std::vector<ddpgfd_msgs::learner_stats_t> l;
    std::vector<ddpgfd_msgs::replay_stats_t> r;
    {
      std::lock_guard lock(watch.mutex);
      l = watch.learner;
      r = watch.replay;
    }
    StopAll(procs);
    double stack_ups = 0;
    if (l.size() >= 2) {
      stack_ups = static_cast<double>(l.back().learner_step - l.front().learner_step) /
                  (static_cast<double>(l.back().utime - l.front().utime) * 1e-6);
    }
    std::vector<double> lat;
    for (const auto& m : r) {
      if (m.first_sample_latency_ms >= 0) lat.push_back(m.first_sample_latency_ms);
    }
    const double latency = lat.empty() ? -1.0 : Median(lat);
    const double inprocess_after = InProcessUpdatesPerSecond(kObs, kAct, kBatch, inprocess_seconds);
    const double inprocess_ups = 0.5 * (inprocess_before + inprocess_after);
    inprocess_before = inprocess_after;
    stack_runs[on].push_back(stack_ups);
    inprocess_runs[on].push_back(inprocess_ups);
    ratios[on].push_back(inprocess_ups > 0 ? stack_ups / inprocess_ups : 0.0);
    latencies[on].push_back(latency);
    std::fprintf(stderr, "learner%s: %.0f updates/s in the stack, %.0f in one process (%.2f); first sampling %.1f ms after sending\n",
                 on ? " (DDS Security)" : "", stack_ups, inprocess_ups, ratios[on].back(), latency);
   }
  }
  for (const bool on : {false, true}) {
    if (repeats == 0) break;  // --ingest-only
    const std::string prefix = on ? "secure_" : "";
    result[prefix + "stack_updates_per_s"] = Median(stack_runs[on]);
    result[prefix + "inprocess_updates_per_s"] = Median(inprocess_runs[on]);
    result[prefix + "stack_vs_inprocess"] = Median(ratios[on]);
    result[prefix + "stack_vs_inprocess_runs"] = ratios[on];
    result[prefix + "sampled_items_per_s"] = Median(stack_runs[on]) * kBatch;
    result[prefix + "first_sample_latency_ms_p50"] = Median(latencies[on]);
  }

  // 2. Ingest and sampling with 1, 4 and 16 slot actors, a learner, no rate limit.
  // Variants side by side: without / with DDS Security (durable acks, the
  // default), and without durable acks (no fdatasync before an ack).
  struct Variant {
    bool on;
    bool durable;
    std::string prefix;
  };
  const std::vector<Variant> variants{{false, true, ""}, {true, true, "secure_"}, {false, false, "nondurable_"}};
  for (int n : actor_counts) {
   for (const Variant& v : variants) {
    const bool on = v.on;
    std::vector<std::unique_ptr<ChildProcess>> procs;
    procs.push_back(std::make_unique<ChildProcess>(
        secure({replay_bin, "--obs_dim", "2", "--act_dim", "2", "--rate_limiter.replay_ratio", "0",
                "--rate_limiter.min_size", "1000", "--log_level", "warn", "--durable_acks", v.durable ? "true" : "false",
                "--data_dir", (dir / ("replay-ingest-" + v.prefix + std::to_string(n))).string()},
               on, "replay"),
        (dir / "replay-ingest.log").string()));
    procs.push_back(std::make_unique<ChildProcess>(
        secure({learner_bin, "--normalizer", slot_normalizer, "--pretrain_updates", "0", "--log_level", "warn"}, on,
               "learner"),
        (dir / "learner-ingest.log").string()));
    for (int i = 0; i < n; ++i) {
      procs.push_back(std::make_unique<ChildProcess>(
          secure({actor_bin, "--task", "slot", "--actor_id", std::to_string(i), "--max_unacked", "32", "--log_level",
                  "warn"},
                 on, "actor"),
          (dir / "actor-ingest.log").string()));
    }
    window(8.0);
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds / 2));
    std::vector<ddpgfd_msgs::replay_stats_t> r;
    {
      std::lock_guard lock(watch.mutex);
      r = watch.replay;
    }
    StopAll(procs);
    double ingest = 0, sampled = 0;
    if (r.size() >= 2) {
      const double dt = static_cast<double>(r.back().utime - r.front().utime) * 1e-6;
      ingest = static_cast<double>(r.back().inserted_total - r.front().inserted_total) / dt;
      sampled = static_cast<double>(r.back().sampled_total - r.front().sampled_total) / dt;
    }
    result[v.prefix + "ingest_transitions_per_s_" + std::to_string(n)] = ingest;
    result[v.prefix + "sampled_items_per_s_" + std::to_string(n)] = sampled;
    std::fprintf(stderr, "%2d actor(s)%s: %.0f transitions/s stored, %.0f items/s sampled\n", n,
                 on ? " (DDS Security)" : v.durable ? "" : " (no fdatasync before acks)", ingest, sampled);
   }
  }
  fs::remove_all(dir);
  std::printf("%s\n", result.dump().c_str());
  return 0;
}
