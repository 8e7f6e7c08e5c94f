// bench/run learner: DDPGfD updates per second at batch 256, hidden 256x256,
// obs 42, act 7, on 1 and 2 threads; the FLOPs one update performs and how
// close it comes to this machine's float GEMM rate at the same shapes
// (measured in the same run); and the same update in PyTorch
// (bench/baselines/ddpgfd_update_torch.py). The last line of stdout is one
// JSON object.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <csignal>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <thread>
#include <utility>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/support/collecting_reporter.h"
#include "learner/ddpgfd_update.h"
#include "nn/compute_runtime.h"
#include "nn/compute_thread_tuner.h"
#include "nn/isa_kernels.h"

using namespace ddpgfd;

namespace {

struct Shape {
  int obs = 42, act = 7, batch = 256;
  std::vector<int> hidden{256, 256};
  bool layer_norm = false;  // in the critic
};

// The configuration the trainers use (ddpgfd train's defaults with a task's:
// 64x64, batch 64, layer norm in the critic).
Shape TrainingShape() {
  Shape s;
  s.batch = 64;
  s.hidden = {64, 64};
  s.layer_norm = true;
  return s;
}

// The machine's peak float rate on `threads` cores at the kernels' level: the
// register-resident multiply-add loop (nn/isa_kernels.h) on every thread at
// once, best of 3 runs of ~`seconds`.
double PeakGflops(int threads, double seconds) {
  const nn::IsaKernels& kernels = nn::Kernels();
  int64_t iterations = 1 << 16;
  auto run = [&](int64_t n) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::thread> workers;
    workers.reserve(static_cast<size_t>(threads));
    std::vector<double> flops(static_cast<size_t>(threads));
    for (int t = 0; t < threads; ++t) {
      workers.emplace_back([&, t] { flops[static_cast<size_t>(t)] = kernels.peak_flops_loop(n); });
    }
    for (auto& w : workers) w.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    double total = 0;
    for (double f : flops) total += f;
    return std::make_pair(total, s);
  };
  while (run(iterations).second < seconds / 4) iterations *= 2;
  double best = 0;
  for (int r = 0; r < 3; ++r) {
    const auto [total, s] = run(iterations * 4);
    best = std::max(best, total / s * 1e-9);
  }
  return best;
}

learner::DdpgfdConfig LearnerConfig(const Shape& shape) {
  learner::DdpgfdConfig c;
  c.obs_dim = shape.obs;
  c.act_dim = shape.act;
  c.actor_hidden = shape.hidden;
  c.critic_hidden = shape.hidden;
  c.critic_layer_norm = shape.layer_norm;
  return c;
}

// A fixed random minibatch: a quarter demonstrations, some terminal.
core::TransitionBatch RandomBatch(const Shape& shape, uint64_t seed) {
  core::TransitionBatch b;
  b.Resize(shape.obs, shape.act, shape.batch);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  auto fill = [&](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  };
  fill(b.s), fill(b.a), fill(b.s_next), fill(b.s_n), fill(b.r), fill(b.n_step_return);
  for (int i = 0; i < shape.batch; ++i) {
    b.gamma_n[i] = 0.74f;
    b.done[i] = i % 17 == 0 ? 1.0f : 0.0f;
    b.n_step_done[i] = i % 5 == 0 ? 1.0f : 0.0f;
    b.is_demo[i] = i % 4 == 0 ? 1.0f : 0.0f;
    b.weight[i] = 0.5f + 0.5f * std::abs(u(rng));
  }
  return b;
}

// One matrix product of the update, in the storage order the MLP uses:
// forward     pre(o x B)  = W(o x i, row-major) * X(i x B)
// weight grad dW(o x i)  += D(o x B) * X(i x B)^T
// input grad  dX(i x B)   = W^T * D(o x B)
struct Gemm {
  enum Kind { kForward, kWeightGrad, kInputGrad } kind;
  int out, in, batch;
  [[nodiscard]] double Flops() const { return 2.0 * out * in * batch; }
};

// The products of DdpgfdLearner::Update (learner/ddpgfd_update.cc), pass by pass.
std::vector<Gemm> UpdateGemms(const Shape& shape) {
  auto layers = [&](int in, int out) {
    std::vector<std::pair<int, int>> l;  // (out, in) per layer
    int prev = in;
    for (int h : shape.hidden) l.emplace_back(h, prev), prev = h;
    l.emplace_back(out, prev);
    return l;
  };
  const auto actor = layers(shape.obs, shape.act);
  const auto critic = layers(shape.obs + shape.act, 1);
  std::vector<Gemm> g;
  const int B = shape.batch;
  auto forward = [&](const auto& net) {
    for (auto [o, i] : net) g.push_back({Gemm::kForward, o, i, B});
  };
  auto backward = [&](const auto& net, bool params, bool input_grad) {
    for (size_t l = 0; l < net.size(); ++l) {
      if (params) g.push_back({Gemm::kWeightGrad, net[l].first, net[l].second, B});
      if (l > 0 || input_grad) g.push_back({Gemm::kInputGrad, net[l].first, net[l].second, B});
    }
  };
  forward(actor), forward(critic);  // 1-step target: pi'(s'), Q'(s', .)
  forward(actor), forward(critic);  // n-step target: pi'(s_n), Q'(s_n, .)
  forward(critic), backward(critic, true, false);  // critic loss and its parameter gradient
  backward(critic, false, true);                   // priorities: grad_a Q(s, a) at the stored action
  forward(actor), forward(critic);                 // actor loss: Q(s, pi(s))
  backward(critic, false, true);                   // grad_a Q through the critic's input
  backward(actor, true, false);                    // actor parameter gradient
  return g;
}

// Preallocated operands for every product, run back to back: the pure GEMM
// time of one update at the same shapes.
class GemmSet {
 public:
  explicit GemmSet(std::vector<Gemm> gemms) : gemms_(std::move(gemms)) {
    for (const Gemm& g : gemms_) {
      w_.emplace_back(RowMajor::Random(g.out, g.in));
      d_.emplace_back(nn::Matrix::Random(g.out, g.batch));
      x_.emplace_back(nn::Matrix::Random(g.in, g.batch));
    }
  }
  // Through the kernels the update uses (nn/isa_kernels.h: the CPU's widest level).
  void Run() {
    const nn::IsaKernels& kernels = nn::Kernels();
    for (size_t k = 0; k < gemms_.size(); ++k) {
      const Gemm& g = gemms_[k];
      switch (g.kind) {
        case Gemm::kForward: kernels.forward(w_[k].data(), x_[k].data(), d_[k].data(), g.out, g.in, g.batch); break;
        case Gemm::kWeightGrad: kernels.weight_grad(d_[k].data(), x_[k].data(), w_[k].data(), g.out, g.in, g.batch); break;
        case Gemm::kInputGrad: kernels.input_grad(w_[k].data(), d_[k].data(), x_[k].data(), g.out, g.in, g.batch); break;
      }
    }
  }
  [[nodiscard]] double Flops() const {
    double f = 0;
    for (const Gemm& g : gemms_) f += g.Flops();
    return f;
  }

 private:
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<Gemm> gemms_;
  std::vector<RowMajor> w_;
  std::vector<nn::Matrix> d_, x_;
};

// Runs the PyTorch reference; its last stdout line is JSON with updates_per_s.
// Returns < 0 (with the reason on stderr) when it cannot run.
double TorchUpdatesPerSecond(const std::string& python, const std::string& script, const Shape& shape,
                             int threads, double seconds) {
  std::ostringstream cmd;
  cmd << python << " " << script << " --threads " << threads << " --seconds " << seconds << " --batch "
      << shape.batch << " --obs " << shape.obs << " --act " << shape.act << " --hidden " << shape.hidden[0];
  if (shape.layer_norm) cmd << " --layer-norm";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.str().c_str(), "r"), pclose);
  if (!pipe) return -1;
  std::string last, line;
  char buf[4096];
  while (fgets(buf, sizeof buf, pipe.get()) != nullptr) {
    line += buf;
    if (!line.empty() && line.back() == '\n') last = line, line.clear();
  }
  if (!line.empty()) last = line;
  try {
    return nlohmann::json::parse(last).at("updates_per_s").get<double>();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "learner bench: PyTorch reference failed (%s): %s\n", cmd.str().c_str(), e.what());
    return -1;
  }
}

// A learner as a run holds it: the same learner (and, tuned, the same tuner)
// across the loops that measure it.
struct Trainee {
  Trainee(const Shape& shape, int max_threads) : tuner(max_threads), learner(LearnerConfig(shape)), batch(RandomBatch(shape, 7)) {
    learner.Update(batch, &priorities);  // sizes the buffers
  }
  nn::ComputeThreadTuner tuner;
  learner::DdpgfdLearner learner;
  core::TransitionBatch batch;
  std::vector<double> priorities;
};

// Updates/s over `seconds` of a plain loop: at a fixed thread count, or
// through the tuner (nn/compute_thread_tuner.h) allowed up to `threads`, as
// `--threads` runs the learner. A plain loop, not google-benchmark: the tuner
// must see consecutive units.
double LoopUpdatesPerSecond(Trainee& t, int threads, bool tuned, double seconds) {
  nn::SetComputeThreads(tuned ? t.tuner.threads() : threads);  // another loop may have changed it
  const auto start = std::chrono::steady_clock::now();
  int64_t updates = 0;
  double elapsed = 0.0;
  while (elapsed < seconds || updates < 3) {
    if (tuned) {
      t.tuner.Run([&] { t.learner.Update(t.batch, &t.priorities); });
    } else {
      t.learner.Update(t.batch, &t.priorities);
    }
    ++updates;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  nn::SetComputeThreads(1);
  return static_cast<double>(updates) / elapsed;
}

double LoopUpdatesPerSecond(const Shape& shape, int threads, bool tuned, double seconds) {
  nn::SetComputeThreads(1);
  Trainee t(shape, tuned ? threads : 1);
  return LoopUpdatesPerSecond(t, threads, tuned, seconds);
}

// A CPU hog in a child process (the "busy second core" of the issue) while alive.
class CpuHog {
 public:
  CpuHog() : pid_(fork()) {
    if (pid_ == 0) {
      volatile uint64_t x = 0;
      for (;;) x = x + 1;  // until killed
    }
    if (pid_ < 0) throw std::runtime_error("fork failed");
  }
  ~CpuHog() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  CpuHog(const CpuHog&) = delete;
  CpuHog& operator=(const CpuHog&) = delete;

 private:
  pid_t pid_;
};

// 1 thread, `threads` fixed, and the tuner up to `threads`, for both shapes,
// on a quiet machine and beside a CPU hog, each the median of `rounds`
// interleaved loops (this VM's rate drifts 10-30% between loops a few seconds
// apart). The verdict: the tuned rate kept >= 90% of one thread's in every case.
nlohmann::json ThreadChoice(const Shape& shape, const Shape& training, int threads, double seconds, int rounds) {
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  nlohmann::json out;
  bool never_slower = true;
  for (const bool hog : {false, true}) {
    std::unique_ptr<CpuHog> busy = hog ? std::make_unique<CpuHog>() : nullptr;
    for (const auto& [name, s] : {std::pair{"update", shape}, std::pair{"training_config", training}}) {
      // One learner per way of running it, kept across the rounds, as a
      // learner service holds it: the tuner's first probe is paid once (the
      // later ones at its own pace), not in every loop.
      std::vector<double> ones, fixeds, tuneds;
      Trainee at_one(s, 1), at_fixed(s, 1), by_tuner(s, threads);
      for (int r = 0; r < rounds; ++r) {
        ones.push_back(LoopUpdatesPerSecond(at_one, 1, false, seconds));
        fixeds.push_back(LoopUpdatesPerSecond(at_fixed, threads, false, seconds));
        tuneds.push_back(LoopUpdatesPerSecond(by_tuner, threads, true, seconds));
      }
      const double one = median(ones), fixed = median(fixeds), tuned = median(tuneds);
      nlohmann::json r{{"one_thread", one}, {"fixed_threads", fixed}, {"tuned", tuned}, {"tuned_vs_one", tuned / one},
                       {"one_thread_loops", ones}, {"fixed_threads_loops", fixeds}, {"tuned_loops", tuneds}};
      // Why the tuner ran what it ran: its count at the end, its probes, and
      // the last probe's milliseconds per update for each candidate count.
      nlohmann::json probe_ms = nlohmann::json::object();
      for (size_t i = 0; i < by_tuner.tuner.last_probe_medians().size(); ++i) {
        probe_ms[std::to_string(by_tuner.tuner.candidates()[i])] = 1e3 * by_tuner.tuner.last_probe_medians()[i];
      }
      r["tuner"] = {{"threads_at_end", by_tuner.tuner.threads()}, {"probes", by_tuner.tuner.probes()},
                    {"last_probe_ms_per_update", probe_ms}};
      never_slower = never_slower && tuned >= 0.9 * one;
      out[hog ? "with_cpu_hog" : "quiet"][name] = r;
      std::fprintf(stderr, "%-16s %-16s updates/s: 1 thread %8.1f, %d fixed %8.1f, tuned up to %d %8.1f (%.2f of one)\n",
                   hog ? "beside a CPU hog" : "quiet", name, one, threads, fixed, threads, tuned, tuned / one);
    }
  }
  out["threads"] = threads;
  out["rounds"] = rounds;
  out["seconds_per_loop"] = seconds;
  out["tuned_never_slower_than_one"] = never_slower;
  return out;
}

// Updates/s and GFLOP/s on one thread against the networks' width (both
// hidden layers) and the batch, obs 42 / act 7, no layer norm; `seconds` per
// point (at least 3 updates).
nlohmann::json Grid(const std::vector<int>& widths, const std::vector<int>& batches, double seconds) {
  nlohmann::json out;
  out["benchmark"] = "learner_scaling";
  out["threads"] = 1;
  out["kernels"] = nn::Kernels().name;
  const double peak = PeakGflops(1, 0.5);
  out["peak_gflops"] = peak;
  for (const int w : widths) {
    for (const int b : batches) {
      Shape s;
      s.hidden = {w, w};
      s.batch = b;
      const double flops = GemmSet(UpdateGemms(s)).Flops();
      const double per_s = LoopUpdatesPerSecond(s, 1, false, seconds);
      const double gflops = per_s * flops * 1e-9;
      out["rows"].push_back({{"width", w}, {"batch", b}, {"updates_per_s", per_s}, {"flops_per_update", flops},
                             {"gflops", gflops}, {"peak_fraction", gflops / peak}});
      std::fprintf(stderr, "width %4d batch %5d: %9.1f updates/s, %6.1f GF/s (%.2f of peak)\n", w, b, per_s, gflops,
                   gflops / peak);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench/run learner: DDPGfD update throughput, GEMM efficiency, PyTorch ratio"};
  Shape shape;
  std::vector<int> thread_counts{1, 2};
  double min_time = 2.0;
  std::string python = "/usr/bin/python3";
  std::string torch_script = "bench/baselines/ddpgfd_update_torch.py";
  app.add_option("--batch", shape.batch, "minibatch size");
  app.add_option("--hidden", shape.hidden, "hidden layer sizes of both networks");
  app.add_option("--threads", thread_counts, "thread counts to measure");
  app.add_option("--min-time", min_time, "seconds per measurement");
  std::string kernels = "auto";
  app.add_option("--kernels", kernels, "x86-64 level of the network kernels (auto | x86-64 | x86-64-v2 | x86-64-v3 | x86-64-v4)");
  app.add_option("--python", python, "Python with torch for the reference ('' to skip)");
  app.add_option("--torch-script", torch_script, "the PyTorch reference script");
  double choice_seconds = 2.0;
  int choice_rounds = 5;
  app.add_option("--thread-choice-rounds", choice_rounds, "interleaved loops per mode of the thread-choice measurement");
  app.add_option("--thread-choice-seconds", choice_seconds,
                 "seconds per loop of the thread-choice measurement (1 / fixed / tuned, quiet and beside a CPU hog; "
                 "0 skips it)");
  std::vector<int> grid_widths, grid_batches{32, 64, 128, 256, 512, 1024};
  app.add_option("--grid", grid_widths,
                 "instead: updates/s on one thread against width, e.g. --grid 32 64 128 256 512 (JSON 'learner_scaling')");
  app.add_option("--grid-batches", grid_batches, "the batches of --grid")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (const std::string problem = nn::KernelsChoiceProblem(kernels); !problem.empty()) {
    std::fprintf(stderr, "--kernels: %s\n", problem.c_str());
    return 2;
  }
  nn::SelectKernels(kernels);
  if (!grid_widths.empty()) {
    std::printf("%s\n", Grid(grid_widths, grid_batches, std::min(min_time, 1.0)).dump().c_str());
    return 0;
  }

  const double flops = GemmSet(UpdateGemms(shape)).Flops();
  const Shape training = TrainingShape();
  const double training_flops = GemmSet(UpdateGemms(training)).Flops();
  for (int threads : thread_counts) {
    const std::string t = std::to_string(threads);
    benchmark::RegisterBenchmark(("update/threads:" + t).c_str(), [&shape, threads](benchmark::State& state) {
      nn::SetComputeThreads(threads);
      learner::DdpgfdLearner learner(LearnerConfig(shape));
      const auto batch = RandomBatch(shape, 7);
      std::vector<double> priorities;
      for (auto _ : state) {
        learner.Update(batch, &priorities);
        benchmark::DoNotOptimize(priorities.data());
      }
      state.counters["updates_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
    })->MinTime(min_time)->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("training_update/threads:" + t).c_str(), [&training, threads](benchmark::State& state) {
      nn::SetComputeThreads(threads);
      learner::DdpgfdLearner learner(LearnerConfig(training));
      const auto batch = RandomBatch(training, 7);
      std::vector<double> priorities;
      for (auto _ : state) {
        learner.Update(batch, &priorities);
        benchmark::DoNotOptimize(priorities.data());
      }
    })->MinTime(min_time)->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("gemms/threads:" + t).c_str(), [&shape, threads](benchmark::State& state) {
      nn::SetComputeThreads(threads);
      GemmSet gemms(UpdateGemms(shape));
      for (auto _ : state) gemms.Run();
    })->MinTime(min_time)->UseRealTime()->Unit(benchmark::kMillisecond);
  }
  bench::CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  nlohmann::json out;
  out["benchmark"] = "learner";
  out["batch"] = shape.batch;
  out["hidden"] = shape.hidden;
  out["obs"] = shape.obs;
  out["act"] = shape.act;
  out["flops_per_update"] = flops;
  std::fprintf(stderr, "\n%8s %12s %13s %13s %10s %14s %10s\n", "threads", "updates/s", "update GF/s", "GEMM GF/s",
               "GEMM eff.", "torch upd/s", "vs torch");
  for (int threads : thread_counts) {
    const std::string t = std::to_string(threads);
    const double update_s = reporter.at("update/threads:" + t).seconds_per_iteration;
    const double gemm_s = reporter.at("gemms/threads:" + t).seconds_per_iteration;
    const double torch = python.empty() ? -1 : TorchUpdatesPerSecond(python, torch_script, shape, threads, min_time);
    nlohmann::json r;
    r["updates_per_s"] = 1.0 / update_s;
    r["update_gflops"] = flops / update_s * 1e-9;
    r["gemm_gflops"] = flops / gemm_s * 1e-9;
    r["gemm_efficiency"] = gemm_s / update_s;  // achieved FLOP rate / GEMM FLOP rate
    r["torch_updates_per_s"] = torch > 0 ? nlohmann::json(torch) : nlohmann::json(nullptr);
    r["torch_ratio"] = torch > 0 ? nlohmann::json(1.0 / update_s / torch) : nlohmann::json(nullptr);
    // Against the machine: the update's GFLOP/s / the multiply-add loop's on as many cores.
    const double peak = PeakGflops(threads, std::min(1.0, min_time));
    const double training_s = reporter.at("training_update/threads:" + t).seconds_per_iteration;
    const double torch_training =
        python.empty() ? -1 : TorchUpdatesPerSecond(python, torch_script, training, threads, min_time);
    r["peak_gflops"] = peak;
    r["peak_fraction"] = flops / update_s * 1e-9 / peak;
    r["training_config_updates_per_s"] = 1.0 / training_s;
    r["training_config_peak_fraction"] = training_flops / training_s * 1e-9 / peak;
    r["training_config_torch_updates_per_s"] = torch_training > 0 ? nlohmann::json(torch_training) : nlohmann::json(nullptr);
    r["training_config_torch_ratio"] =
        torch_training > 0 ? nlohmann::json(1.0 / training_s / torch_training) : nlohmann::json(nullptr);
    std::fprintf(stderr, "%8d peak %.1f GF/s: peak_fraction %.3f; training config (64x64, batch 64, layer norm) %.0f upd/s, "
                 "peak_fraction %.3f\n", threads, peak, flops / update_s * 1e-9 / peak, 1.0 / training_s,
                 training_flops / training_s * 1e-9 / peak);
    std::fprintf(stderr, "%8d %12.1f %13.2f %13.2f %10.3f %14.1f %10.2f\n", threads, 1.0 / update_s,
                 flops / update_s * 1e-9, flops / gemm_s * 1e-9, gemm_s / update_s, torch,
                 torch > 0 ? 1.0 / update_s / torch : 0.0);
    out["threads_" + t] = r;
    if (threads == thread_counts.front()) {
      out["updates_per_s"] = r["updates_per_s"];
      out["gemm_efficiency"] = r["gemm_efficiency"];
      out["torch_ratio"] = r["torch_ratio"];
      out["peak_fraction"] = r["peak_fraction"];
      out["training_config_peak_fraction"] = r["training_config_peak_fraction"];
      out["training_config_torch_ratio"] = r["training_config_torch_ratio"];
    }
  }
  const int most = *std::max_element(thread_counts.begin(), thread_counts.end());
  if (choice_seconds > 0 && most > 1) out["thread_choice"] = ThreadChoice(shape, training, most, choice_seconds, std::max(1, choice_rounds));
  out["kernels"] = nn::Kernels().name;
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
