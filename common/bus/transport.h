#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "common/bus/channel_spec.h"
#include "common/status.h"

namespace ddpgfd::bus {

// Called on a transport thread with one received payload (an LCM-encoded
// message, not yet checked). The bytes are valid only during the call.
using RawHandler = std::function<void(std::span<const uint8_t> payload)>;

// Publishes the payloads of one channel. Not thread-safe: one per publishing thread.
class RawWriter {
 public:
  virtual ~RawWriter() = default;
  // May block for backpressure (DDS reliable keep-all) up to the QoS's max_blocking_ms.
  virtual Status Write(std::span<const uint8_t> payload) = 0;
  // Waits until at least `count` readers are matched (DDS discovery), so that
  // the first messages of a volatile channel reach them. LCM has no discovery
  // and answers true at once. False on timeout.
  virtual bool WaitForReaders(int32_t /*count*/, int64_t /*timeout_ms*/) { return true; }
};

// Ends a subscription when destroyed; once the destructor returns the handler
// is not running and will not be called again.
class RawSubscription {
 public:
  virtual ~RawSubscription() = default;
};

// Moves opaque payloads for the channels of one bus (LCM multicast, Cyclone
// DDS, or in-process). Checking and decoding happen above, in Bus.
class Transport {
 public:
  virtual ~Transport() = default;
  // Throw StartupError when the channel cannot be opened.
  virtual std::unique_ptr<RawWriter> CreateWriter(const ChannelSpec& spec) = 0;
  virtual std::unique_ptr<RawSubscription> Subscribe(const ChannelSpec& spec, RawHandler handler) = 0;
};

}  // namespace ddpgfd::bus
