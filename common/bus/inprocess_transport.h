#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/bus/transport.h"

namespace ddpgfd::bus {

// Delivers payloads synchronously on the publishing thread to the subscribers
// in this process (unit tests, single-process runs). Transient-local channels
// keep their last payload for late subscribers, as DDS does.
// A handler must not destroy its own subscription.
class InProcessTransport final : public Transport {
 public:
  std::unique_ptr<RawWriter> CreateWriter(const ChannelSpec& spec) override;
  std::unique_ptr<RawSubscription> Subscribe(const ChannelSpec& spec, RawHandler handler) override;

  struct Subscriber;
  struct ChannelState;

 private:
  std::shared_ptr<ChannelState> StateFor(const std::string& name);

  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<ChannelState>> channels_;
};

}  // namespace ddpgfd::bus
