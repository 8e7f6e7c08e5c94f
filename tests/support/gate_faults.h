#pragma once

#include <cstdint>

namespace ddpgfd::testing {

// The gate's faults a scheduling stall of this host causes
// (safety/gate_supervisor.h FaultCode): FAULT_STATE_STALE, FAULT_DRIVER_FAULT
// (the driver's own command watchdog), FAULT_LOOP_STALL. An operator clears
// them with `ddpgfd safety clear`; every other fault fails a test.
inline bool IsTimingFault(int32_t code) { return code == 1 || code == 5 || code == 7; }

}  // namespace ddpgfd::testing
