#pragma once

#include <stdexcept>
#include <string>

namespace ddpgfd {

// The one exception type thrown at start-up (bad config, a bus that cannot be
// opened, a missing file). Running code returns Status values instead.
class StartupError : public std::runtime_error {
 public:
  explicit StartupError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace ddpgfd
