#include "common/bus/bus.h"

#include "common/bus/dds_transport.h"
#include "common/bus/inprocess_transport.h"
#include "common/bus/lcm_transport.h"
#include "common/error.h"

namespace ddpgfd::bus {

Bus::Bus(BusConfig config) : config_(std::move(config)) {
  config_.Validate();
  for (const auto& spec : config_.channels.specs()) {
    counters_.emplace(spec.name, std::make_unique<ChannelCounters>());
  }
}

Bus::~Bus() = default;

Transport& Bus::TransportFor(BusKind bus) {
  std::lock_guard lock(transports_mutex_);
  if (config_.transport == TransportKind::kInProcess) bus = BusKind::kLcmTraining;  // one transport serves all
  auto& transport = transports_[bus];
  if (!transport) {
    if (config_.transport == TransportKind::kInProcess) {
      transport = std::make_unique<InProcessTransport>();
    } else if (bus == BusKind::kDds) {
      transport = std::make_unique<DdsTransport>(config_.dds_domain_id, EffectiveDdsConfig(config_),
                                                 config_.dds_security.empty() ? "" : config_.dds_role);
    } else {
      transport = std::make_unique<LcmTransport>(bus == BusKind::kLcmRobot ? config_.lcm_robot_url
                                                                          : config_.lcm_training_url);
    }
  }
  return *transport;
}

Subscription Bus::SubscribeRaw(std::string_view channel, RawHandler handler) {
  const ChannelSpec& spec = config_.channels.Get(channel);
  return TransportFor(spec.bus).Subscribe(spec, std::move(handler));
}

std::unique_ptr<RawWriter> Bus::CreateRawWriter(const ChannelSpec& spec) {
  return TransportFor(spec.bus).CreateWriter(spec);
}

ChannelStats Bus::Stats(std::string_view channel) const { return CountersFor(channel).Snapshot(); }

ChannelCounters& Bus::CountersFor(std::string_view channel) const {
  const auto it = counters_.find(channel);
  if (it == counters_.end()) throw StartupError("channel '" + std::string(channel) + "' is not in the channel table");
  return *it->second;
}

const ChannelSpec& Bus::SpecFor(std::string_view channel, std::string_view type_name) const {
  const ChannelSpec& spec = config_.channels.Get(channel);
  if (spec.type_name != type_name) {
    throw StartupError("channel " + spec.name + " carries " + spec.type_name + ", not " + std::string(type_name));
  }
  return spec;
}

}  // namespace ddpgfd::bus
