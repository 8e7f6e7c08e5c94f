#include "replay_server/priority_snapshot.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "common/checksum.h"

namespace ddpgfd::replay {

namespace {

constexpr char kMagic[8] = {'D', 'D', 'P', 'G', 'F', 'D', 'P', 'S'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeader = sizeof(kMagic) + sizeof(uint32_t) + sizeof(uint64_t);
constexpr size_t kItem = 2 * sizeof(int64_t) + sizeof(double);

template <typename T>
void Put(std::vector<char>& out, const T& v) {
  const auto* p = reinterpret_cast<const char*>(&v);  // little-endian hosts (x86-64, aarch64)
  out.insert(out.end(), p, p + sizeof(T));
}

template <typename T>
T Get(const std::vector<char>& in, size_t& pos) {
  T v;
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

}  // namespace

void SavePrioritySnapshot(const std::string& path, const std::vector<PrioritizedReplay::SlotPriority>& items) {
  std::vector<char> bytes(kMagic, kMagic + sizeof(kMagic));
  bytes.reserve(kHeader + items.size() * kItem + 8);
  Put(bytes, kVersion);
  Put(bytes, static_cast<uint64_t>(items.size()));
  for (const auto& item : items) {
    Put(bytes, item.key.slot);
    Put(bytes, item.key.generation);
    Put(bytes, item.priority);
  }
  Put(bytes, Fnv1a64(bytes.data(), bytes.size()));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("priority snapshot: cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

std::optional<std::vector<PrioritizedReplay::SlotPriority>> LoadPrioritySnapshot(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < kHeader + 8 || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error(path + ": not a priority snapshot");
  }
  size_t pos = sizeof(kMagic);
  if (Get<uint32_t>(bytes, pos) != kVersion) throw std::runtime_error(path + ": unknown snapshot version");
  const auto count = Get<uint64_t>(bytes, pos);
  if (count > (bytes.size() - kHeader - 8) / kItem || kHeader + count * kItem + 8 != bytes.size()) {
    throw std::runtime_error(path + ": truncated or oversized snapshot");
  }
  size_t end = bytes.size() - 8;
  if (Get<uint64_t>(bytes, end) != Fnv1a64(bytes.data(), bytes.size() - 8)) {
    throw std::runtime_error(path + ": checksum mismatch");
  }
  std::vector<PrioritizedReplay::SlotPriority> items(count);
  for (auto& item : items) {
    item.key.slot = Get<int64_t>(bytes, pos);
    item.key.generation = Get<int64_t>(bytes, pos);
    item.priority = Get<double>(bytes, pos);
  }
  return items;
}

}  // namespace ddpgfd::replay
