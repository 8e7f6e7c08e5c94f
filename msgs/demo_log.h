#pragma once

#include <string>

#include "core/demo_set.h"

namespace ddpgfd::msgs {

// A demonstration log is an LCM event log (readable with lcm-logplayer and
// lcm-spy) holding, per demonstration, an EPISODE_REPORT event
// (episode_report_t: task, steps, both returns, success) followed by a
// TRANSITIONS event (transition_batch_t: the whole episode, is_demo set,
// r = the sparse reward, shaped_r alongside, n-step fields for `n`, `gamma`).
// Written to PATH.tmp and renamed, so a reader never sees half a file.
void WriteDemoLog(const std::string& path, const core::DemoSet& demos, int n, float gamma);

// Reads a log WriteDemoLog wrote. Throws StartupError naming the file and
// what is wrong: missing, not an LCM log, truncated, junk between events, a
// channel or message type that does not belong, a malformed or inconsistent
// episode, demonstrations of another task than `expected_task` (unless empty),
// or no demonstrations at all.
core::DemoSet ReadDemoLog(const std::string& path, const std::string& expected_task = "");

}  // namespace ddpgfd::msgs
