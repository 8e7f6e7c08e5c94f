#pragma once

#include <cstdint>
#include <functional>

namespace ddpgfd {

// Blocks SIGINT and SIGTERM in the calling thread and every thread it starts
// afterwards. Call it first in main, before the bus starts its threads: then
// the signals wait for the calls below instead of killing the process at once.
void BlockTerminationSignals();

// Blocks until SIGINT or SIGTERM arrives (consumed here), so a main can shut
// down cleanly. Blocks the signals itself if BlockTerminationSignals was not called.
void WaitForTerminationSignal();

// Like WaitForTerminationSignal, for at most timeout_ms: true when one came.
bool TerminationSignalWithin(int64_t timeout_ms);

// Runs `run` on this thread; SIGINT or SIGTERM calls `stop` (from a watcher
// thread), after which `run` must return. Returns when `run` does, whether it
// was stopped or ended by itself.
void RunUntilTerminationSignal(const std::function<void()>& run, const std::function<void()>& stop);

}  // namespace ddpgfd
