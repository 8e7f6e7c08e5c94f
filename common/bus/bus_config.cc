#include "common/bus/bus_config.h"

#include "common/error.h"

namespace ddpgfd::bus {

namespace {

void ValidateLcmUrl(const std::string& url, const std::string& key) {
  const bool known = url.rfind("udpm://", 0) == 0 || url.rfind("memq://", 0) == 0 ||
                     url.rfind("file://", 0) == 0;
  if (!known) throw StartupError(key + ": '" + url + "' is not an LCM URL (udpm://, memq://, file://)");
}

}  // namespace

std::string HostLocalDdsConfig() {
  return "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><General><Interfaces>"
         "<NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast>"
         "<MaxMessageSize>65000B</MaxMessageSize></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>120</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
         "</Discovery></Domain></CycloneDDS>";
}

const std::vector<std::pair<std::string_view, TransportKind>>& TransportNames() {
  static const std::vector<std::pair<std::string_view, TransportKind>> names{{"network", TransportKind::kNetwork},
                                                                         {"in_process", TransportKind::kInProcess}};
  return names;
}

void BusConfig::Validate() const {
  ValidateLcmUrl(lcm_robot_url, "bus.lcm_robot_url");
  ValidateLcmUrl(lcm_training_url, "bus.lcm_training_url");
  if (lcm_robot_url == lcm_training_url) {
    throw StartupError("bus.lcm_training_url: must differ from bus.lcm_robot_url (robot traffic stays apart)");
  }
  if (dds_domain_id < 0 || dds_domain_id > 230) {
    throw StartupError("bus.dds_domain_id: " + std::to_string(dds_domain_id) + " is not in [0, 230]");
  }
  channels.Validate();
}

void RegisterBusConfig(ConfigRegistry& registry, BusConfig& config) {
  registry.AddEnum("bus.transport", &config.transport, TransportNames(), "the buses");
  registry.Add("bus.lcm_robot_url", &config.lcm_robot_url, "LCM URL of robot traffic");
  registry.Add("bus.lcm_training_url", &config.lcm_training_url, "LCM URL of training traffic");
  registry.Add("bus.dds_domain_id", &config.dds_domain_id, "Cyclone DDS domain id");
  registry.Add("bus.dds_config", &config.dds_config, "Cyclone DDS XML or file://path");
  registry.AddTable(
      "channels",
      [&config](const std::string& subkey, const ConfigValue& value) {
        config.channels.ApplyOverride(subkey, value);
      },
      "per-channel override NAME.field=value");
}

}  // namespace ddpgfd::bus
