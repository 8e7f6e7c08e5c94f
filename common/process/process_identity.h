#pragma once

#include <cstdint>
#include <string>

namespace ddpgfd {

// Who this process is, for the identity fields of its telemetry (host, pid,
// start_utime of the *_stats_t messages): what `ddpgfd status` shows per row.
struct ProcessIdentity {
  std::string host;         // gethostname(), at most 64 bytes
  int32_t pid = 0;
  int64_t start_utime = 0;  // when the process first asked (at start-up)
};

// Read once, on the first call (call it at start-up); the same afterwards.
const ProcessIdentity& ThisProcess();

}  // namespace ddpgfd
