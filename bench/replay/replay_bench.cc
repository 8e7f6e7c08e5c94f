// bench/run replay: prioritized replay at 1 M capacity (obs 42, act 7):
// inserts/s, sampled items/s at batch 256 (stratified, with IS weights and the
// copy into the learner's batch), and priority updates/s, one thread each.
// The last line of stdout is one JSON object.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "bench/support/collecting_reporter.h"
#include "replay_server/prioritized_replay.h"
#include "replay_server/sum_tree.h"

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

// Cheap random numbers for the timed loops (the key choice must not cost more
// than the operation timed): xorshift64*.
struct FastRandom {
  uint64_t state;
  uint64_t Next() {
    state ^= state >> 12, state ^= state << 25, state ^= state >> 27;
    return state * 2685821657736338717ull;
  }
  int64_t Below(int64_t n) { return static_cast<int64_t>((Next() >> 11) % static_cast<uint64_t>(n)); }
};

// Seconds per call of `op` over at least `min_time` seconds.
template <class Op>
double SecondsPerCall(double min_time, Op&& op) {
  int64_t calls = 0, batch = 64;
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0.0;
  while (elapsed < min_time) {
    for (int64_t i = 0; i < batch; ++i) op();
    calls += batch;
    batch *= 2;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return elapsed / static_cast<double>(calls);
}

// The CPU's data caches as glibc reads them from cpuid (sysconf), for the
// plot's marks. (On this VM L3 reads 508 MiB: what the hypervisor passes
// through, not what one guest gets.)
// The insertion tasks' shapes: obs 42, act 7.
replay::ReplayConfig BenchConfig(int64_t capacity, int64_t demo_capacity) {
  replay::ReplayConfig config;
  config.obs_dim = 42;
  config.act_dim = 7;
  config.capacity = capacity;
  config.demo_capacity = demo_capacity;
  return config;
}

nlohmann::json CacheSizes() {
  nlohmann::json caches = nlohmann::json::object();
  const std::pair<const char*, int> levels[] = {
      {"L1d", _SC_LEVEL1_DCACHE_SIZE}, {"L2", _SC_LEVEL2_CACHE_SIZE}, {"L3", _SC_LEVEL3_CACHE_SIZE}};
  for (const auto& [name, key] : levels) {
    const long bytes = sysconf(key);
    if (bytes > 0) caches[name] = bytes;
  }
  return caches;
}

// Cost against the number of items, 1e4 .. 1e7: the sum tree alone (a
// stratified batch of 256 descents; one leaf update) and the replay as the
// server runs it (a batch of 256 with IS weights and the copy of the items;
// a priority update), priorities exponentially distributed, keys uniformly
// random over all items (not a cache-hot few). Each size is filled fresh.
nlohmann::json Scaling(const std::vector<int64_t>& sizes, int batch, double min_time) {
  nlohmann::json out;
  out["benchmark"] = "replay_scaling";
  out["batch"] = batch;
  out["obs"] = 42;
  out["act"] = 7;
  out["caches_bytes"] = CacheSizes();
  std::exponential_distribution<double> priority(1.0);
  std::mt19937_64 rng(3);
  std::vector<core::Transition> pool;
  for (int i = 0; i < 1024; ++i) pool.push_back(RandomTransition(42, 7, rng));
  for (const int64_t n : sizes) {
    nlohmann::json row;
    row["items"] = n;
    {
      replay::SumTree tree(n);
      for (int64_t i = 0; i < n; ++i) tree.Set(i, std::pow(priority(rng), 0.3));  // p^alpha, as the replay stores
      row["tree_bytes"] = static_cast<double>(2 * n) * sizeof(double);  // ~: the next power of two, times 2
      FastRandom fast{0x9e3779b97f4a7c15ull};
      std::vector<double> targets(static_cast<size_t>(batch));
      std::vector<int64_t> found(static_cast<size_t>(batch));
      const double total = tree.Total();
      const double tree_sample = SecondsPerCall(min_time, [&] {
        for (int i = 0; i < batch; ++i) {  // stratified, as Sample() draws
          const double u = static_cast<double>(fast.Next() >> 11) * 0x1.0p-53;
          targets[static_cast<size_t>(i)] = (i + u) * total / batch;
        }
        tree.FindBatch(targets.data(), batch, found.data());
        benchmark::DoNotOptimize(found.data());
      });
      const double tree_update = SecondsPerCall(min_time, [&] {
        tree.Set(fast.Below(n), 0.5 + static_cast<double>(fast.Next() >> 11) * 0x1.0p-53);
      });
      row["tree_sample_ns_per_item"] = tree_sample / batch * 1e9;
      row["tree_update_ns"] = tree_update * 1e9;
    }
    {
      const replay::ReplayConfig config = BenchConfig(n, 1);
      replay::PrioritizedReplay replay(config);
      std::vector<replay::ReplayKey> keys;
      keys.reserve(static_cast<size_t>(n));
      for (int64_t i = 0; i < n; ++i) keys.push_back(replay.Add(pool[static_cast<size_t>(i % 1024)]));
      for (int64_t i = 0; i < n; ++i) replay.UpdatePriority(keys[static_cast<size_t>(i)], priority(rng));
      FastRandom fast{0x2545f4914f6cdd1dull};
      replay::ReplaySample sample;
      std::mt19937_64 sample_rng(5);
      const double replay_sample = SecondsPerCall(min_time, [&] { benchmark::DoNotOptimize(replay.Sample(batch, 1.0, sample_rng, sample)); });
      const double replay_update = SecondsPerCall(min_time, [&] {
        benchmark::DoNotOptimize(replay.UpdatePriority(keys[static_cast<size_t>(fast.Below(n))],
                                                       0.5 + static_cast<double>(fast.Next() >> 11) * 0x1.0p-53));
      });
      row["replay_sample_ns_per_item"] = replay_sample / batch * 1e9;
      row["replay_priority_update_ns"] = replay_update * 1e9;
      row["replay_bytes_per_item"] = static_cast<double>((3 * 42 + 7) * sizeof(float));
    }
    std::fprintf(stderr, "%10ld items: tree sample %6.1f ns/item, tree update %6.1f ns; replay sample %6.1f ns/item, "
                 "priority update %6.1f ns\n", static_cast<long>(n), row["tree_sample_ns_per_item"].get<double>(),
                 row["tree_update_ns"].get<double>(), row["replay_sample_ns_per_item"].get<double>(),
                 row["replay_priority_update_ns"].get<double>());
    out["rows"].push_back(row);
  }
  return out;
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
  std::vector<int64_t> scaling;
  app.add_option("--scaling", scaling,
                 "instead: cost against the number of items, e.g. --scaling 10000 100000 1000000 10000000 (sum tree and "
                 "replay, exponential priorities, random keys; JSON 'replay_scaling')");
  CLI11_PARSE(app, argc, argv);
  if (!scaling.empty()) {
    std::printf("%s\n", Scaling(scaling, batch, std::min(min_time, 1.0)).dump().c_str());
    return 0;
  }

  const replay::ReplayConfig config = BenchConfig(capacity, 1000);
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

  // Sampling and priority updates first, while the priorities are the
  // exponential ones just set: the insert benchmark overwrites slots at the
  // maximum priority (millions of times over), which would leave a uniform
  // tree behind. Priority updates go to random keys over all 1 M items, not a
  // cache-hot few.
  benchmark::RegisterBenchmark("sample", [&](benchmark::State& state) {
    replay::ReplaySample sample;
    std::mt19937_64 sample_rng(5);
    for (auto _ : state) benchmark::DoNotOptimize(replay.Sample(batch, 1.0, sample_rng, sample));
    state.counters["items_per_s"] = benchmark::Counter(batch, benchmark::Counter::kIsIterationInvariantRate);
  })->MinTime(min_time)->UseRealTime();
  benchmark::RegisterBenchmark("priority_update", [&](benchmark::State& state) {
    FastRandom fast{0x2545f4914f6cdd1dull};
    for (auto _ : state) {
      benchmark::DoNotOptimize(replay.UpdatePriority(keys[static_cast<size_t>(fast.Below(capacity))],
                                                     0.5 + static_cast<double>(fast.Next() >> 11) * 0x1.0p-53));
    }
    state.counters["items_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  })->MinTime(min_time)->UseRealTime();
  benchmark::RegisterBenchmark("insert", [&](benchmark::State& state) {
    size_t i = 0;
    for (auto _ : state) benchmark::DoNotOptimize(replay.Add(pool[i++ % pool.size()]));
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
