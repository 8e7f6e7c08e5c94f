// bench/run replay: prioritized replay at 1 M capacity (obs 42, act 7):
// inserts/s, sampled items/s at batch 256 (stratified, with IS weights and the
// copy into the learner's batch), and priority updates/s, one thread each.
// The last line of stdout is one JSON object.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <random>
#include <vector>

#include "bench/support/collecting_reporter.h"
#include "replay_server/prioritized_replay.h"

using namespace ddpgfd;

namespace {

core::Transition RandomTransition(int obs, int act, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  core::Transition t;
  auto fill = [&](std::vector<float>& v, int n) {
    v.resize(static_cast<size_t>(n));
    for (float& x : v) x = u(rng);
  };
  fill(t.s, obs), fill(t.s_next, obs), fill(t.s_n, obs), fill(t.a, act);
  t.r = u(rng);
  t.n = 10;
  t.n_step_return = u(rng);
  t.gamma_n = 0.74f;
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench/run replay: prioritized replay inserts, sampling and priority updates at 1 M"};
  int64_t capacity = 1'000'000;
  int batch = 256;
  double min_time = 2.0;
  app.add_option("--capacity", capacity, "agent-region capacity");
  app.add_option("--batch", batch, "sample batch size");
  app.add_option("--min-time", min_time, "seconds per measurement");
  CLI11_PARSE(app, argc, argv);

  replay::ReplayConfig config;
  config.obs_dim = 42;
  config.act_dim = 7;
  config.capacity = capacity;
  config.demo_capacity = 1000;
  replay::PrioritizedReplay replay(config);
  std::mt19937_64 rng(3);
  // A pool of distinct transitions, inserted round-robin.
  std::vector<core::Transition> pool;
  for (int i = 0; i < 1024; ++i) pool.push_back(RandomTransition(config.obs_dim, config.act_dim, rng));
  for (int i = 0; i < 1000; ++i) replay.AddDemo(pool[static_cast<size_t>(i)]);
  // Fill to capacity, with spread-out priorities so the tree is not uniform.
  std::vector<replay::ReplayKey> keys;
  keys.reserve(static_cast<size_t>(capacity));
  std::exponential_distribution<double> priority(1.0);
  for (int64_t i = 0; i < capacity; ++i) {
    keys.push_back(replay.Add(pool[static_cast<size_t>(i % 1024)]));
    replay.UpdatePriority(keys.back(), priority(rng));
  }

  benchmark::RegisterBenchmark("insert", [&](benchmark::State& state) {
    size_t i = 0;
    for (auto _ : state) benchmark::DoNotOptimize(replay.Add(pool[i++ % pool.size()]));
    state.counters["items_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  })->MinTime(min_time)->UseRealTime();
  benchmark::RegisterBenchmark("sample", [&](benchmark::State& state) {
    replay::ReplaySample sample;
    std::mt19937_64 sample_rng(5);
    for (auto _ : state) benchmark::DoNotOptimize(replay.Sample(batch, 1.0, sample_rng, sample));
    state.counters["items_per_s"] = benchmark::Counter(batch, benchmark::Counter::kIsIterationInvariantRate);
  })->MinTime(min_time)->UseRealTime();
  benchmark::RegisterBenchmark("priority_update", [&](benchmark::State& state) {
    // Keys as a sampler would return them: random slots of the current generation.
    replay::ReplaySample sample;
    std::mt19937_64 sample_rng(6);
    replay.Sample(batch, 1.0, sample_rng, sample);
    std::vector<double> values(sample.keys.size());
    for (double& v : values) v = priority(sample_rng);
    size_t i = 0;
    for (auto _ : state) {
      benchmark::DoNotOptimize(replay.UpdatePriority(sample.keys[i % sample.keys.size()], values[i % values.size()]));
      ++i;
    }
    state.counters["items_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  })->MinTime(min_time)->UseRealTime();

  bench::CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  nlohmann::json out;
  out["benchmark"] = "replay";
  out["capacity"] = capacity;
  out["batch"] = batch;
  out["inserts_per_s"] = 1.0 / reporter.at("insert").seconds_per_iteration;
  out["sampled_items_per_s"] = batch / reporter.at("sample").seconds_per_iteration;
  out["priority_updates_per_s"] = 1.0 / reporter.at("priority_update").seconds_per_iteration;
  out["stale_updates"] = replay.counters().stale_updates;
  std::fprintf(stderr, "\ninserts/s %.0f   sampled items/s %.0f (batch %d)   priority updates/s %.0f\n",
               out["inserts_per_s"].get<double>(), out["sampled_items_per_s"].get<double>(), batch,
               out["priority_updates_per_s"].get<double>());
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
