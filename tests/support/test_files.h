#pragma once

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace ddpgfd::testing {

// The whole of a (log) file; "" when it cannot be read.
inline std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The largest |qd_j| of a robot_state_t's joint velocities.
inline double MaxSpeed(const double (&qd)[7]) {
  double m = 0;
  for (double v : qd) m = std::max(m, std::abs(v));
  return m;
}

}  // namespace ddpgfd::testing
