#pragma once

#include <string>

namespace ddpgfd {

// The one logging set-up call of every process: spdlog to stderr, lines tagged
// with the process name. `level` is trace|debug|info|warn|error|critical|off;
// anything else throws StartupError naming "log-level".
void SetupLogging(const std::string& process_name, const std::string& level);

}  // namespace ddpgfd
