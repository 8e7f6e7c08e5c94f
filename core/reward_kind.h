#pragma once

#include <limits>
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

// The sparse reward of reaching the goal (the paper's +10; every other step pays 0).
inline constexpr float kSparseGoalReward = 10.0f;

// The discounted returns a run can see under a reward, the bounds of any true
// Q(s, a): sparse, a single +10 that ends the episode, else 0, so [0, 10]
// whatever gamma; shaped, at most 1 a step and never terminal, so
// [0, 1 / (1 - gamma)] (infinite at gamma 1). Clipping the critic's targets to
// them (learner.target_clip) keeps an over-estimating bootstrap from feeding
// on itself.
struct ReturnBounds {
  float lo = 0.0f, hi = 0.0f;
};
inline ReturnBounds PossibleReturns(RewardKind kind, float gamma) {
  if (kind == RewardKind::kSparse) return {0.0f, kSparseGoalReward};
  return {0.0f, gamma < 1.0f ? 1.0f / (1.0f - gamma) : std::numeric_limits<float>::infinity()};
}

// The training reward of one step.
inline float TrainingReward(RewardKind kind, float sparse, float shaped) {
  return kind == RewardKind::kSparse ? sparse : shaped;
}

}  // namespace ddpgfd::core
