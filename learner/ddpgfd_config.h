#pragma once

#include "common/config/config_registry.h"
#include "learner/ddpgfd_update.h"

namespace ddpgfd::learner {

// Declares the settings the paper leaves open as learner.* keys (flags and
// TOML). Apart from the update itself, so that the DDPGfD math includes
// neither the config registry nor CLI11.
void RegisterDdpgfdConfig(ConfigRegistry& registry, DdpgfdConfig& config);

}  // namespace ddpgfd::learner
