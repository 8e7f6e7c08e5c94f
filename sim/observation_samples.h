#pragma once

#include <vector>

#include "sim/environment.h"

namespace ddpgfd::sim {

// Observations of 20 episodes of uniform random actions from fixed seeds: what
// the observation normaliser is fitted to. The same for every method, run seed
// and process of a task (the in-process trainer and the learner service).
std::vector<std::vector<float>> RandomActionObservations(Environment& env);

}  // namespace ddpgfd::sim
