// bench/run sim: environment steps per second of each insertion task against
// raw mj_step on the same model, the same number of physics steps, one
// thread. overhead = 1 - env_rate / raw_rate, where both rates are counted
// in physics steps (an env step is kPhysicsPerControl of them plus gravity
// compensation, observation and rewards). The last line of stdout is one
// JSON object.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <random>

#include "bench/support/collecting_reporter.h"
#include "sim/insertion_env.h"

using namespace ddpgfd;

int main(int argc, char** argv) {
  CLI::App app{"bench/run sim: insertion-task env steps/s against raw mj_step"};
  double min_time = 2.0;
  std::vector<std::string> tasks{"peg", "drive", "clip", "cable"};
  app.add_option("--min-time", min_time, "seconds per measurement");
  app.add_option("--tasks", tasks, "tasks to measure");
  CLI11_PARSE(app, argc, argv);

  for (const std::string& task : tasks) {
    benchmark::RegisterBenchmark(("env/" + task).c_str(), [task](benchmark::State& state) {
      sim::InsertionEnv env(sim::GetInsertionTask(task));
      std::mt19937_64 rng(1);
      std::uniform_real_distribution<float> u(-0.3f, 0.3f);
      std::vector<float> action(7);
      env.Reset(1);
      uint64_t episode = 1;
      for (auto _ : state) {
        for (auto& a : action) a = u(rng);
        const auto r = env.Step(action);
        if (r.terminated || r.truncated) {
          state.PauseTiming();
          env.Reset(++episode);
          state.ResumeTiming();
        }
      }
      state.counters["physics_steps"] = static_cast<double>(env.physics_per_control());
    })->MinTime(min_time)->UseRealTime();
    benchmark::RegisterBenchmark(("raw/" + task).c_str(), [task](benchmark::State& state) {
      // The same model and state, advanced by bare mj_step with the same
      // kind of control; no observation, no rewards. The arm's bias forces of
      // the previous step are applied (a 7-number copy) so that it does not
      // sag onto the table, which would make the two loops simulate
      // different contacts.
      sim::InsertionEnv env(sim::GetInsertionTask(task));
      env.Reset(1);
      const mjModel* m = env.model();
      mjData* d = env.mutable_data();
      const int n = env.physics_per_control();
      std::mt19937_64 rng(1);
      std::uniform_real_distribution<double> u(-0.09, 0.09);
      int steps = 0;
      for (auto _ : state) {
        for (int j = 0; j < 7; ++j) d->ctrl[j] = u(rng);
        for (int k = 0; k < n; ++k) {
          mj_step(m, d);
          for (int j = 0; j < 7; ++j) d->qfrc_applied[j] = d->qfrc_bias[j];
        }
        if (++steps % sim::InsertionEnv::kMaxSteps == 0) {
          state.PauseTiming();
          env.Reset(static_cast<uint64_t>(steps));
          state.ResumeTiming();
        }
      }
    })->MinTime(min_time)->UseRealTime();
  }
  bench::CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  nlohmann::json out;
  out["benchmark"] = "sim";
  std::fprintf(stderr, "\n%-6s %12s %16s %16s %9s\n", "task", "env steps/s", "physics steps/s", "raw mj_step/s", "overhead");
  for (const std::string& task : tasks) {
    const auto& env = reporter.at("env/" + task);
    const double per_env = env.counters.at("physics_steps");
    const double env_physics_rate = per_env / env.seconds_per_iteration;
    const double raw_physics_rate = per_env / reporter.at("raw/" + task).seconds_per_iteration;
    const double overhead = 1.0 - env_physics_rate / raw_physics_rate;
    std::fprintf(stderr, "%-6s %12.0f %16.0f %16.0f %8.1f%%\n", task.c_str(), 1.0 / env.seconds_per_iteration,
                 env_physics_rate, raw_physics_rate, 100.0 * overhead);
    out["env_steps_per_s_" + task] = 1.0 / env.seconds_per_iteration;
    out["physics_steps_per_s_" + task] = env_physics_rate;
    out["raw_mj_steps_per_s_" + task] = raw_physics_rate;
    out["overhead_" + task] = overhead;
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
