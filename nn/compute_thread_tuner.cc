#include "nn/compute_thread_tuner.h"

#include <algorithm>
#include <stdexcept>

#include "nn/compute_runtime.h"

namespace ddpgfd::nn {

namespace {

// In place (the order of the samples does not matter to anyone): no copy, no allocation.
double Median(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

ComputeThreadTuner::ComputeThreadTuner(int max_threads, Options options) : options_(options) {
  if (max_threads < 1) throw std::invalid_argument("ComputeThreadTuner: max_threads must be >= 1");
  if (options_.probe_units < 1 || options_.probe_seconds <= 0.0 || options_.run_seconds <= 0.0) {
    throw std::invalid_argument("ComputeThreadTuner: probe_units, probe_seconds and run_seconds must be positive");
  }
  if (options_.max_run_seconds < options_.run_seconds || options_.give_up_factor <= 1.0 || options_.slow_factor <= 1.0) {
    throw std::invalid_argument(
        "ComputeThreadTuner: max_run_seconds must be >= run_seconds, give_up_factor and slow_factor > 1");
  }
  wait_s_ = options_.run_seconds;
  for (int t = 1; t < max_threads; t *= 2) candidates_.push_back(t);
  candidates_.push_back(max_threads);
  threads_ = candidates_.front();
  samples_.reserve(static_cast<size_t>(options_.probe_units));
  medians_.reserve(candidates_.size());
  last_medians_.reserve(candidates_.size());  // so that copying a round into it never allocates
}

void ComputeThreadTuner::StartProbe() {
  probing_ = true;
  probe_index_ = 0;
  medians_.clear();
  samples_.clear();
  warm_up_ = threads_ != candidates_[0];  // the unit just timed ran at candidates_[0] already, or not
  threads_ = candidates_[0];
}

int ComputeThreadTuner::Observe(double seconds, double now_s) {
  if (candidates_.size() < 2) return threads_;
  if (!started_) {
    started_ = true;
    StartProbe();
    return threads_;  // this unit (the process's first) is not counted: it started everything
  }
  if (!probing_) {
    if (now_s >= run_until_s_) {
      StartProbe();
      return threads_;
    }
    // The watch: a window of the chosen count's units, compared with its probe.
    samples_.push_back(seconds);
    if (static_cast<int>(samples_.size()) >= options_.probe_units) {
      const bool slower = Median(samples_) > options_.slow_factor * chosen_median_;
      samples_.clear();
      if (slower) {
        wait_s_ = options_.run_seconds;  // something changed: no confirmed count any more
        StartProbe();
      }
    }
    return threads_;
  }
  if (warm_up_) {
    warm_up_ = false;
    return threads_;
  }
  samples_.push_back(seconds);
  double spent = 0.0;
  for (double s : samples_) spent += s;
  const bool hopeless = samples_.size() >= 3 && !medians_.empty() &&
                        Median(samples_) > options_.give_up_factor * *std::min_element(medians_.begin(), medians_.end());
  if (static_cast<int>(samples_.size()) < options_.probe_units && spent < options_.probe_seconds && !hopeless) {
    return threads_;
  }
  medians_.push_back(Median(samples_));
  samples_.clear();
  if (++probe_index_ < candidates_.size()) {
    threads_ = candidates_[probe_index_];
    warm_up_ = true;
    return threads_;
  }
  // Every candidate timed: keep the fastest (the fewest threads on a tie).
  const auto best = std::min_element(medians_.begin(), medians_.end());
  const int chosen = candidates_[static_cast<size_t>(best - medians_.begin())];
  // The same count as last time (and not the first round): wait longer.
  wait_s_ = probes_ > 0 && chosen == last_chosen_ ? std::min(2.0 * wait_s_, options_.max_run_seconds) : options_.run_seconds;
  last_chosen_ = chosen;
  chosen_median_ = *best;
  last_medians_ = medians_;
  probing_ = false;
  ++probes_;
  run_until_s_ = now_s + wait_s_;
  threads_ = chosen;
  return threads_;
}

void ComputeThreadTuner::Apply() {
  if (applied_ == threads_) return;
  SetComputeThreads(threads_);
  applied_ = threads_;
}

}  // namespace ddpgfd::nn
