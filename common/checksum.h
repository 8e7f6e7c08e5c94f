#pragma once

#include <cstddef>
#include <cstdint>

namespace ddpgfd {

// FNV-1a 64 of n bytes: the checksum at the end of the project's binary files.
inline uint64_t Fnv1a64(const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

}  // namespace ddpgfd
