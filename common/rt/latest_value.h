#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace ddpgfd::rt {

// The newest value from one writer thread to one reader thread, wait-free on
// both sides (a triple buffer): the writer never waits for the reader and
// the reader never waits for the writer, and neither takes a lock, allocates
// or makes a system call, so the 1 kHz loop can read what the I/O threads
// decoded (DESIGN.md "Safety"). A value is never torn: the reader sees whole
// values only, the newest one published when it looks. Values the reader
// never looked at are overwritten (latest-value semantics: a command or state
// superseded before its tick is of no use).
//
// Three slots: the writer fills its back slot and swaps it with the middle
// one; the reader, when the middle one is newer than its front slot, swaps
// it with the front. The index exchange is the only shared write, with
// acquire-release ordering, so a slot's contents are only ever touched by
// the one thread that owns it at the time.
template <typename T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "fixed-size, trivially copyable values only (no allocation)");

 public:
  // Writer thread only.
  void Publish(const T& value) {
    slots_[back_] = value;
    const uint8_t previous = middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = previous & kIndex;
  }

  // Reader thread only. True when a value newer than the last one read was
  // published (it is then in `out`); false leaves `out` unchanged.
  bool TakeNewest(T* out) {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = previous & kIndex;
    *out = slots_[front_];
    return true;
  }

 private:
  static constexpr uint8_t kIndex = 0x3, kFresh = 0x4;
  std::array<T, 3> slots_{};
  // Each owner's index lives on its own cache line (no false sharing).
  alignas(64) uint8_t back_ = 0;             // the writer's
  alignas(64) std::atomic<uint8_t> middle_{1};  // shared: index | kFresh
  alignas(64) uint8_t front_ = 2;            // the reader's
};

}  // namespace ddpgfd::rt
