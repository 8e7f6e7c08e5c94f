#include "nn/param_file.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "common/checksum.h"

namespace ddpgfd::nn {

namespace {

constexpr char kMagic[8] = {'D', 'D', 'P', 'G', 'F', 'D', 'N', 'N'};
constexpr uint32_t kVersion = 2;  // 2 added the hidden layer-norm byte; 1 is still read

uint64_t Fnv1a(const std::vector<char>& bytes, size_t n) { return Fnv1a64(bytes.data(), n); }

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);  // the host is little-endian (x86-64, aarch64)
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void PutFloats(const Vector& v) {
    const auto* p = reinterpret_cast<const char*>(v.data());
    bytes.insert(bytes.end(), p, p + sizeof(float) * static_cast<size_t>(v.size()));
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  Reader(const std::vector<char>& b, size_t end, std::string path) : bytes_(b), end_(end), path_(std::move(path)) {}
  template <typename T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void GetFloats(Vector& v, uint64_t n) {
    Need(n * sizeof(float));
    v.resize(static_cast<Eigen::Index>(n));
    std::memcpy(v.data(), bytes_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
  }
  std::string GetString(uint32_t n) {
    Need(n);
    std::string s(bytes_.data() + pos_, n);
    pos_ += n;
    return s;
  }
  bool AtEnd() const { return pos_ == end_; }

 private:
  void Need(uint64_t n) const {
    if (n > end_ - pos_) throw std::runtime_error(path_ + ": network file is truncated or inconsistent");
  }
  const std::vector<char>& bytes_;
  size_t end_;
  size_t pos_ = 0;
  std::string path_;
};

}  // namespace

void SaveNetworks(const std::string& path, const std::vector<NamedNetwork>& networks) {
  Writer w;
  w.bytes.insert(w.bytes.end(), std::begin(kMagic), std::end(kMagic));
  w.Put(kVersion);
  w.Put(static_cast<uint32_t>(networks.size()));
  for (const auto& n : networks) {
    w.Put(static_cast<uint32_t>(n.name.size()));
    w.bytes.insert(w.bytes.end(), n.name.begin(), n.name.end());
    const MlpSpec& spec = n.network->spec();
    w.Put(static_cast<uint32_t>(spec.sizes.size()));
    for (int s : spec.sizes) w.Put(static_cast<int32_t>(s));
    w.Put(static_cast<int8_t>(spec.output));
    w.Put(static_cast<uint8_t>(spec.hidden_layer_norm));
    w.Put(static_cast<uint64_t>(n.network->params().size()));
    w.PutFloats(n.network->params());
    w.Put(static_cast<uint8_t>(n.optimizer != nullptr));
    if (n.optimizer != nullptr) {
      auto& adam = const_cast<Adam&>(*n.optimizer);
      w.Put(static_cast<int64_t>(adam.steps()));
      w.PutFloats(adam.m());
      w.PutFloats(adam.v());
    }
  }
  w.Put(Fnv1a(w.bytes, w.bytes.size()));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(w.bytes.data(), static_cast<std::streamsize>(w.bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error(path + ": cannot write network file");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot rename " + tmp);
}

std::vector<LoadedNetwork> LoadNetworks(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open network file");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < sizeof(kMagic) + 8 + 8 || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error(path + ": not a ddpgfd network file (bad magic)");
  }
  uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (stored != Fnv1a(bytes, bytes.size() - 8)) {
    throw std::runtime_error(path + ": checksum mismatch (corrupted network file)");
  }
  Reader r(bytes, bytes.size() - 8, path);
  r.GetString(sizeof(kMagic));
  const auto version = r.Get<uint32_t>();
  if (version != kVersion && version != 1) {
    throw std::runtime_error(path + ": network file version " + std::to_string(version) + ", this build reads " +
                             std::to_string(kVersion));
  }
  std::vector<LoadedNetwork> out;
  const auto count = r.Get<uint32_t>();
  for (uint32_t k = 0; k < count; ++k) {
    LoadedNetwork n;
    n.name = r.GetString(r.Get<uint32_t>());
    MlpSpec spec;
    const auto num_sizes = r.Get<uint32_t>();
    if (num_sizes < 2 || num_sizes > 64) throw std::runtime_error(path + ": bad layer count in " + n.name);
    for (uint32_t i = 0; i < num_sizes; ++i) spec.sizes.push_back(r.Get<int32_t>());
    const auto act = r.Get<int8_t>();
    if (act < 0 || act > 2) throw std::runtime_error(path + ": bad activation in " + n.name);
    spec.output = static_cast<Activation>(act);
    if (version >= 2) {
      const auto norm = r.Get<uint8_t>();
      if (norm > 1) throw std::runtime_error(path + ": bad hidden normalisation in " + n.name);
      spec.hidden_layer_norm = norm == 1;
    }
    for (int s : spec.sizes) {
      if (s <= 0 || s > (1 << 20)) throw std::runtime_error(path + ": bad layer size in " + n.name);
    }
    n.network = Mlp(spec, 0);
    const auto num_params = r.Get<uint64_t>();
    if (num_params != static_cast<uint64_t>(spec.num_params())) {
      throw std::runtime_error(path + ": parameter count of " + n.name + " does not match its layer sizes");
    }
    r.GetFloats(n.network.params(), num_params);
    n.has_optimizer = r.Get<uint8_t>() != 0;
    if (n.has_optimizer) {
      n.adam_steps = r.Get<int64_t>();
      r.GetFloats(n.adam_m, num_params);
      r.GetFloats(n.adam_v, num_params);
    }
    out.push_back(std::move(n));
  }
  if (!r.AtEnd()) throw std::runtime_error(path + ": trailing bytes in network file");
  return out;
}

Mlp LoadNetwork(const std::string& path, const std::string& name, const MlpSpec& expected) {
  for (auto& n : LoadNetworks(path)) {
    if (n.name != name) continue;
    if (!(n.network.spec() == expected)) {
      throw std::runtime_error(path + ": network '" + name + "' has a different shape than this run expects");
    }
    return std::move(n.network);
  }
  throw std::runtime_error(path + ": no network named '" + name + "'");
}

}  // namespace ddpgfd::nn
