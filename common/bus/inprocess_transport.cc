#include "common/bus/inprocess_transport.h"

#include <algorithm>
#include <optional>

namespace ddpgfd::bus {

struct InProcessTransport::Subscriber {
  RawHandler handler;
  // Held while the handler runs, so unsubscribing waits for a running call.
  // Recursive: a handler may publish on its own channel.
  std::recursive_mutex running;
  bool active = true;

  void Deliver(std::span<const uint8_t> payload) {
    std::lock_guard lock(running);
    if (active) handler(payload);
  }
};

struct InProcessTransport::ChannelState {
  std::mutex mutex;
  std::vector<std::shared_ptr<Subscriber>> subscribers;
  std::optional<std::vector<uint8_t>> last;  // transient-local channels only
};

namespace {

class InProcessWriter final : public RawWriter {
 public:
  InProcessWriter(std::shared_ptr<InProcessTransport::ChannelState> state, bool keep_last)
      : state_(std::move(state)), keep_last_(keep_last) {}

  Status Write(std::span<const uint8_t> payload) override {
    std::vector<std::shared_ptr<InProcessTransport::Subscriber>> targets;
    {
      std::lock_guard lock(state_->mutex);
      if (keep_last_) state_->last.emplace(payload.begin(), payload.end());
      targets = state_->subscribers;
    }
    for (const auto& subscriber : targets) subscriber->Deliver(payload);
    return Status::Ok();
  }

 private:
  std::shared_ptr<InProcessTransport::ChannelState> state_;
  bool keep_last_;
};

class InProcessSubscription final : public RawSubscription {
 public:
  InProcessSubscription(std::shared_ptr<InProcessTransport::ChannelState> state,
                        std::shared_ptr<InProcessTransport::Subscriber> subscriber)
      : state_(std::move(state)), subscriber_(std::move(subscriber)) {}

  ~InProcessSubscription() override {
    {
      std::lock_guard lock(subscriber_->running);
      subscriber_->active = false;
    }
    std::lock_guard lock(state_->mutex);
    auto& subs = state_->subscribers;
    subs.erase(std::remove(subs.begin(), subs.end(), subscriber_), subs.end());
  }

 private:
  std::shared_ptr<InProcessTransport::ChannelState> state_;
  std::shared_ptr<InProcessTransport::Subscriber> subscriber_;
};

}  // namespace

std::shared_ptr<InProcessTransport::ChannelState> InProcessTransport::StateFor(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto& state = channels_[name];
  if (!state) state = std::make_shared<ChannelState>();
  return state;
}

std::unique_ptr<RawWriter> InProcessTransport::CreateWriter(const ChannelSpec& spec) {
  return std::make_unique<InProcessWriter>(StateFor(spec.name),
                                           spec.qos.durability == Durability::kTransientLocal);
}

std::unique_ptr<RawSubscription> InProcessTransport::Subscribe(const ChannelSpec& spec, RawHandler handler) {
  auto state = StateFor(spec.name);
  auto subscriber = std::make_shared<Subscriber>();
  subscriber->handler = std::move(handler);
  std::optional<std::vector<uint8_t>> last;
  {
    std::lock_guard lock(state->mutex);
    state->subscribers.push_back(subscriber);
    last = state->last;
  }
  if (last) subscriber->Deliver(*last);
  return std::make_unique<InProcessSubscription>(std::move(state), std::move(subscriber));
}

}  // namespace ddpgfd::bus
