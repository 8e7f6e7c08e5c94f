#pragma once

#include <string>

#include "core/observation_normalizer.h"

namespace ddpgfd::train {

// A task's observation normaliser: fitted to 20 episodes of uniform random
// actions from fixed seeds (sim::RandomActionObservations), so it is the same
// for every method, run seed and process. The in-process trainer uses it
// directly; the stack's learner reads it from the file WriteNormalizer
// writes (`ddpgfd normalizer`), so that it needs no simulator.
core::ObservationNormalizer TaskNormalizer(const std::string& task);

// A network file with one network, "normalizer" (nn/param_file format; the
// learner's --normalizer reads it, as it reads a policy.nn).
void WriteNormalizer(const std::string& path, const core::ObservationNormalizer& normalizer);

}  // namespace ddpgfd::train
