#pragma once

#include <benchmark/benchmark.h>

#include <iostream>
#include <map>
#include <string>

namespace ddpgfd::bench {

// Google Benchmark's console table on stderr (stdout's last line is the
// benchmark's JSON), keeping each run's real time per iteration and counters
// so the program can compute ratios from them afterwards.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Result {
    double seconds_per_iteration = 0;
    benchmark::UserCounters counters;
  };

  CollectingReporter() : ConsoleReporter(OO_Tabular) {
    SetOutputStream(&std::cerr);
    SetErrorStream(&std::cerr);
  }

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.error_occurred || run.run_type != Run::RT_Iteration) continue;
      Result& r = results_[run.run_name.function_name];
      r.seconds_per_iteration =
          run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      r.counters = run.counters;
    }
    ConsoleReporter::ReportRuns(runs);
  }

  // By registered name; throws std::out_of_range when it did not run (or failed).
  const Result& at(const std::string& name) const { return results_.at(name); }

 private:
  std::map<std::string, Result> results_;
};

}  // namespace ddpgfd::bench
