#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/bus/transport.h"

struct _lcm_t;

namespace ddpgfd::bus {

// LCM UDP multicast on one URL. One dispatch thread per transport calls the
// handlers; the subscription queue of each channel holds qos.depth messages
// (a full queue drops the newest, LCM's rule).
class LcmTransport final : public Transport {
 public:
  explicit LcmTransport(const std::string& url);  // throws StartupError
  ~LcmTransport() override;
  LcmTransport(const LcmTransport&) = delete;
  LcmTransport& operator=(const LcmTransport&) = delete;

  std::unique_ptr<RawWriter> CreateWriter(const ChannelSpec& spec) override;
  std::unique_ptr<RawSubscription> Subscribe(const ChannelSpec& spec, RawHandler handler) override;

  const std::string& url() const { return url_; }

  struct Subscriber;

 private:
  void DispatchLoop();

  std::string url_;
  _lcm_t* lcm_ = nullptr;
  std::mutex publish_mutex_;
  std::mutex subscribers_mutex_;
  // Kept until the transport goes: LCM may still hold the pointer briefly
  // after lcm_unsubscribe.
  std::vector<std::shared_ptr<Subscriber>> subscribers_;
  std::atomic<bool> stop_{false};
  std::thread dispatch_thread_;
};

}  // namespace ddpgfd::bus
