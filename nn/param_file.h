#pragma once

#include <string>
#include <vector>

#include "nn/adam.h"
#include "nn/mlp.h"

namespace ddpgfd::nn {

// Network files: a documented, versioned binary format with a checksum.
//
//   offset  size  field
//   0       8     magic "DDPGFDNN"
//   8       4     format version (uint32, little-endian) = 2 (version 1 files, without
//                 the layer-norm byte, are still read)
//   12      4     number of networks K (uint32)
//   then K times:
//           4     name length L (uint32), L bytes of name (UTF-8)
//           4     number of sizes S (uint32), S x int32 layer sizes
//           1     output activation (0 linear, 1 relu, 2 tanh)
//           1     hidden layer norm (0 none, 1 per-sample layer norm before each hidden ReLU)
//           8     parameter count P (uint64), P x float32 parameters (layout: Mlp)
//           1     has Adam state (0/1); if 1: int64 step, P x float32 m, P x float32 v
//   end-8   8     FNV-1a 64 of every byte before it
//
// Files are written to PATH.tmp and renamed, so a crash never leaves half a file.
struct NamedNetwork {
  std::string name;
  const Mlp* network = nullptr;
  const Adam* optimizer = nullptr;  // optional
};

// Throws std::runtime_error when the file cannot be written.
void SaveNetworks(const std::string& path, const std::vector<NamedNetwork>& networks);

struct LoadedNetwork {
  std::string name;
  Mlp network;
  bool has_optimizer = false;
  int64_t adam_steps = 0;
  Vector adam_m, adam_v;
};

// Throws std::runtime_error naming the problem (missing, truncated, bad magic,
// unknown version, checksum mismatch, inconsistent sizes).
std::vector<LoadedNetwork> LoadNetworks(const std::string& path);

// Loads the network called `name` and checks it has `expected` shape.
Mlp LoadNetwork(const std::string& path, const std::string& name, const MlpSpec& expected);

}  // namespace ddpgfd::nn
