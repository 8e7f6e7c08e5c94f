#pragma once

#include <string>
#include <vector>

#include "common/config/config_registry.h"

namespace ddpgfd::train {

// The settings a task trains with unless the user says otherwise: what was
// measured to work (docs/RESULTS.md "Per-task defaults"), so that
// `ddpgfd train --task peg` alone runs the configuration behind the reported
// result. A flag or config file always wins (ConfigRegistry::IsSetByUser).
struct TaskDefault {
  std::string key;  // a `ddpgfd train` config key
  ConfigValue value;
};
const std::vector<TaskDefault>& TaskDefaults(const std::string& task);

// Applies `task`'s defaults to the keys the user did not set; returns the
// "key = value" of those applied (for the start-up log and summary.json).
std::vector<std::string> ApplyTaskDefaults(ConfigRegistry& registry, const std::string& task);

}  // namespace ddpgfd::train
