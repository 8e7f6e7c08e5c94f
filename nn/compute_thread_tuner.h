#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

namespace ddpgfd::nn {

// `--threads N` (N > 1) means "up to N": which thread count is fastest is a
// property of the moment, not of the configuration. On this 2-core machine
// the training configuration (64x64, batch 64) ran 2,708 updates/s on two
// threads against 5,990 on one (OpenMP's fork/join per product costs more
// than the product), and with anything busy on the other core two threads
// fell to 4.4 updates/s against 61 (a waiting worker is descheduled at every
// barrier). 256x256 at batch 256 on a quiet machine is the case where two win.
// So the learner measures: it times each unit of work (an update), tries each
// candidate count (1, 2, 4, ..., N) for a short window (the first unit after
// a switch is not counted: it starts the thread pool), keeps the one with the
// smallest median time per unit, and tries again later, since a neighbour
// may have started or stopped. Cheap by construction, since each probe is
// time not spent at the best count:
// - a candidate is given up after three timed units (one may be a stall)
//   when their median is over
//   `give_up_factor` times the best one's so far, and never costs more than
//   `probe_seconds` (two threads beside a CPU hog were 7x slower: a full probe
//   of them cost ~15% of a 2 s window);
// - while running, the chosen count's units are watched in windows of
//   `probe_units`: a median over `slow_factor` times the probe's starts a new
//   probe at once (the neighbour arrived);
// - the wait between probes starts at `run_seconds` and doubles, up to
//   `max_run_seconds`, each time a probe confirms the same count (what a
//   watch cannot see is a neighbour leaving, so the wait stays bounded).
//
// Numbers: with more than one thread Eigen blocks the products differently,
// so a run with N > 1 is not bit-reproducible (N = 1, the default, is).
//
// The decisions are pure (Observe takes the durations and the time), so tests
// drive them with made-up timings; Run() is the clock and SetComputeThreads
// around them. Not thread-safe: one per learning thread.
class ComputeThreadTuner {
 public:
  struct Options {
    int probe_units = 20;        // units timed per candidate (after the warm-up unit)
    double probe_seconds = 0.25; // or fewer, once a candidate has taken this long
    double run_seconds = 10.0;   // between probes, at first and after a change
    double max_run_seconds = 80.0;  // between probes that keep confirming the same count
    double give_up_factor = 2.0;    // a candidate this much slower than the best is dropped early
    double slow_factor = 1.5;       // the chosen count this much slower than probed: probe again
  };

  explicit ComputeThreadTuner(int max_threads) : ComputeThreadTuner(max_threads, Options{}) {}
  ComputeThreadTuner(int max_threads, Options options);

  // The thread count the next unit should run with.
  int threads() const { return threads_; }
  // One unit took `seconds`, ending at `now_s` (any monotonic origin); returns
  // threads() for the next unit.
  int Observe(double seconds, double now_s);
  // Runs `work` timed: SetComputeThreads to threads() when it changed, then
  // Observe. With max_threads 1 it only calls `work`.
  template <class Work>
  void Run(Work&& work) {
    if (candidates_.size() < 2) {
      work();
      return;
    }
    Apply();
    const auto start = std::chrono::steady_clock::now();
    work();
    const auto end = std::chrono::steady_clock::now();
    Observe(std::chrono::duration<double>(end - start).count(), std::chrono::duration<double>(end.time_since_epoch()).count());
  }

  const std::vector<int>& candidates() const { return candidates_; }
  int64_t probes() const { return probes_; }  // completed probe rounds
  double wait_seconds() const { return wait_s_; }  // before the next probe, as of the last one
  // Seconds per unit of each candidate (candidates() order) in the last
  // completed probe, as it decided; empty before the first (bench/run learner
  // reports them: why the tuner chose what it chose).
  const std::vector<double>& last_probe_medians() const { return last_medians_; }

 private:
  void Apply();
  void StartProbe();

  Options options_;
  std::vector<int> candidates_;  // 1, 2, 4, ..., max_threads
  int threads_ = 1;
  int applied_ = -1;             // what SetComputeThreads was last given by Run
  bool probing_ = false;
  size_t probe_index_ = 0;       // candidate being timed
  bool warm_up_ = true;          // the next unit is the first at this count
  std::vector<double> samples_;  // of the candidate being timed, or (running) of the watch window
  std::vector<double> medians_;  // per candidate, this round
  std::vector<double> last_medians_;  // of the last completed round
  double chosen_median_ = 0.0;   // the running count's, from its probe
  int last_chosen_ = 0;
  double wait_s_ = 0.0;
  double run_until_s_ = 0.0;
  bool started_ = false;
  int64_t probes_ = 0;
};

}  // namespace ddpgfd::nn
