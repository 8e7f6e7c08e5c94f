#pragma once

#include <cstdint>
#include <string>

#include "common/bus/bus.h"

namespace ddpgfd::robot_tools {

struct ClearOptions {
  std::string key_file;     // needs the operator's key (and the safety key, to trust the status)
  int32_t operator_id = 1;
  double timeout_s = 5.0;
};

// `ddpgfd safety clear`: waits for the gate's SAFETY_STATUS, sends an
// operator-signed clear for that gate's session, and waits for the answer.
// Prints what happened; returns 0 when the gate is (now) not faulted, 1 when
// it refused (the line says what a clear needs), 2 when no gate answered.
int ClearFault(bus::Bus& bus, const ClearOptions& options);

}  // namespace ddpgfd::robot_tools
