#pragma once

#include <optional>
#include <string>
#include <vector>

#include "replay_server/prioritized_replay.h"

namespace ddpgfd::replay {

// Periodic snapshots of the replay's priorities, next to its transition log:
// after a restart the log rebuilds the items (same slots, same generations)
// and the snapshot gives them back their learned priorities. Binary: magic
// "DDPGFDPS", version 1, count, then (slot int64, generation int64, priority
// double) per item, FNV-1a 64 of all before it; written to PATH.tmp and renamed.
void SavePrioritySnapshot(const std::string& path, const std::vector<PrioritizedReplay::SlotPriority>& items);

// nullopt when there is no snapshot; throws std::runtime_error naming what is
// wrong with a damaged one.
std::optional<std::vector<PrioritizedReplay::SlotPriority>> LoadPrioritySnapshot(const std::string& path);

}  // namespace ddpgfd::replay
