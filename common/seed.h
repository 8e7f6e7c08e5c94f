#pragma once

#include <cstdint>
#include <string_view>

namespace ddpgfd {

// Every random stream of a run is derived from one base seed, the stream's
// purpose and an index (actor id, episode number, ...), so that streams are
// independent of each other and a run is reproducible from its base seed.
// SplitMix64 (Steele, Lea, Flood 2014) over base, an FNV-1a hash of the
// purpose, and index: changing any of the three gives an unrelated seed.
constexpr uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

constexpr uint64_t HashPurpose(std::string_view purpose) {
  uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64
  for (char c : purpose) {
    h ^= static_cast<uint8_t>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

constexpr uint64_t DeriveSeed(uint64_t base, std::string_view purpose, uint64_t index = 0) {
  return SplitMix64(SplitMix64(SplitMix64(base) ^ HashPurpose(purpose)) ^ index);
}

}  // namespace ddpgfd
