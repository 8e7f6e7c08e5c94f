#pragma once

#include <string_view>
#include <utility>
#include <vector>

namespace ddpgfd::core {

// The reward a run trains on (DESIGN.md "Simulation"): the paper's sparse
// reward, or the shaped one. Parsed once from config (ConfigRegistry::AddEnum).
enum class RewardKind { kSparse, kShaped };

inline const std::vector<std::pair<std::string_view, RewardKind>>& RewardKindNames() {
  static const std::vector<std::pair<std::string_view, RewardKind>> names{{"sparse", RewardKind::kSparse},
                                                                          {"shaped", RewardKind::kShaped}};
  return names;
}

inline std::string_view Name(RewardKind kind) { return kind == RewardKind::kSparse ? "sparse" : "shaped"; }

// Whether reaching the goal is a terminal state (sim::EndOfEpisode): under the
// sparse reward it is; under the shaped reward it is not, or succeeding would
// be worth less than hovering near the goal (docs/SIMULATION.md).
inline bool EndsOnSuccess(RewardKind kind) { return kind == RewardKind::kSparse; }

// The training reward of one step.
inline float TrainingReward(RewardKind kind, float sparse, float shaped) {
  return kind == RewardKind::kSparse ? sparse : shaped;
}

}  // namespace ddpgfd::core
