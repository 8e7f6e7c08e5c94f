#include "common/bus/lcm_transport.h"

#include <lcm/lcm.h>
#include <spdlog/spdlog.h>

#include "common/error.h"

namespace ddpgfd::bus {

struct LcmTransport::Subscriber {
  RawHandler handler;
  lcm_subscription_t* subscription = nullptr;
  std::mutex running;  // held while the handler runs
  bool active = true;
};

namespace {

void OnLcmMessage(const lcm_recv_buf_t* rbuf, const char* /*channel*/, void* user) {
  auto* subscriber = static_cast<LcmTransport::Subscriber*>(user);
  std::lock_guard lock(subscriber->running);
  if (!subscriber->active) return;
  subscriber->handler(std::span<const uint8_t>(static_cast<const uint8_t*>(rbuf->data), rbuf->data_size));
}

class LcmWriter final : public RawWriter {
 public:
  LcmWriter(lcm_t* lcm, std::mutex* mutex, std::string channel)
      : lcm_(lcm), mutex_(mutex), channel_(std::move(channel)) {}

  Status Write(std::span<const uint8_t> payload) override {
    std::lock_guard lock(*mutex_);
    if (lcm_publish(lcm_, channel_.c_str(), payload.data(), static_cast<unsigned int>(payload.size())) != 0) {
      return Status::Error(Status::Code::kTransportError, "lcm_publish failed on " + channel_);
    }
    return Status::Ok();
  }

 private:
  lcm_t* lcm_;
  std::mutex* mutex_;
  std::string channel_;
};

class LcmSubscription final : public RawSubscription {
 public:
  LcmSubscription(lcm_t* lcm, std::shared_ptr<LcmTransport::Subscriber> subscriber)
      : lcm_(lcm), subscriber_(std::move(subscriber)) {}
  ~LcmSubscription() override {
    {
      // Not held across lcm_unsubscribe: the dispatch thread takes LCM's lock
      // before ours.
      std::lock_guard lock(subscriber_->running);
      subscriber_->active = false;
    }
    lcm_unsubscribe(lcm_, subscriber_->subscription);
  }

 private:
  lcm_t* lcm_;
  std::shared_ptr<LcmTransport::Subscriber> subscriber_;
};

}  // namespace

LcmTransport::LcmTransport(const std::string& url) : url_(url) {
  lcm_ = lcm_create(url.c_str());
  if (lcm_ == nullptr) {
    throw StartupError("LCM: cannot open '" + url +
                       "' (no multicast route? see docs/OPERATIONS.md: ip route add 224.0.0.0/4 dev lo)");
  }
  dispatch_thread_ = std::thread([this] { DispatchLoop(); });
}

LcmTransport::~LcmTransport() {
  stop_ = true;
  if (dispatch_thread_.joinable()) dispatch_thread_.join();
  lcm_destroy(lcm_);
}

void LcmTransport::DispatchLoop() {
  while (!stop_) {
    if (lcm_handle_timeout(lcm_, 50) < 0) {
      spdlog::error("LCM {}: lcm_handle failed; receiving stopped", url_);
      return;
    }
  }
}

std::unique_ptr<RawWriter> LcmTransport::CreateWriter(const ChannelSpec& spec) {
  return std::make_unique<LcmWriter>(lcm_, &publish_mutex_, spec.name);
}

std::unique_ptr<RawSubscription> LcmTransport::Subscribe(const ChannelSpec& spec, RawHandler handler) {
  auto subscriber = std::make_shared<Subscriber>();
  subscriber->handler = std::move(handler);
  // LCM subscribes by regex; channel names are [A-Z0-9_] (ChannelTable::Validate),
  // so the name matches only itself.
  subscriber->subscription = lcm_subscribe(lcm_, spec.name.c_str(), &OnLcmMessage, subscriber.get());
  if (subscriber->subscription == nullptr) throw StartupError("LCM: cannot subscribe to " + spec.name);
  lcm_subscription_set_queue_capacity(subscriber->subscription, spec.qos.depth);
  {
    std::lock_guard lock(subscribers_mutex_);
    subscribers_.push_back(subscriber);
  }
  return std::make_unique<LcmSubscription>(lcm_, std::move(subscriber));
}

}  // namespace ddpgfd::bus
