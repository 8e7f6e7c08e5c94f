#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "common/bus/transport.h"

namespace ddpgfd::bus {

// Cyclone DDS: one participant per transport, one topic per channel (topic name
// = channel name) of the one envelope type whose payload is the LCM-encoded
// message. Each subscription has its own reader thread (a waitset, not a
// middleware listener), which calls the handler.
class DdsTransport final : public Transport {
 public:
  // `config`: Cyclone XML or file:// URIs, comma-separated (EffectiveDdsConfig);
  // empty: CYCLONEDDS_URI / defaults; `security_role`: the
  // DDS Security role it presents, empty without security (for messages).
  DdsTransport(int32_t domain_id, const std::string& config, std::string security_role = "");  // throws StartupError
  ~DdsTransport() override;
  DdsTransport(const DdsTransport&) = delete;
  DdsTransport& operator=(const DdsTransport&) = delete;

  std::unique_ptr<RawWriter> CreateWriter(const ChannelSpec& spec) override;
  std::unique_ptr<RawSubscription> Subscribe(const ChannelSpec& spec, RawHandler handler) override;

 private:
  int32_t TopicFor(const std::string& name, const char* use);  // use: "publish" | "subscribe to" (messages)

  std::string security_role_;
  int32_t domain_id_ = 0;
  bool owns_domain_ = false;  // holds a reference to the domain it configured (dds_transport.cc)
  int32_t participant_ = 0;
  std::mutex topics_mutex_;
  std::map<std::string, int32_t> topics_;
};

}  // namespace ddpgfd::bus
