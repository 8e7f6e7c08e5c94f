#include "common/bus/bus_config.h"

#include <cstdlib>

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

std::string EffectiveDdsConfig(const BusConfig& config) {
  if (config.dds_security.empty()) return config.dds_config;
  std::string base = config.dds_config;
  if (base.empty()) {
    // Read once at start-up, before threads that could set the environment.
    const char* env = std::getenv("CYCLONEDDS_URI");  // NOLINT(concurrency-mt-unsafe)
    base = env ? env : "";
  }
  const std::string security = DdsSecurityConfig(config.dds_security, config.dds_role, config.dds_security_plugins);
  // Cyclone merges a comma-separated list of files and XML fragments in order.
  return base.empty() ? security : base + "," + security;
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
  if (!dds_security.empty()) (void)DdsRole(dds_role);
  channels.Validate();
}

void RegisterBusConfig(ConfigRegistry& registry, BusConfig& config) {
  registry.AddEnum("bus.transport", &config.transport, TransportNames(), "the buses");
  registry.Add("bus.lcm_robot_url", &config.lcm_robot_url, "LCM URL of robot traffic");
  registry.Add("bus.lcm_training_url", &config.lcm_training_url, "LCM URL of training traffic");
  registry.Add("bus.dds_domain_id", &config.dds_domain_id, "Cyclone DDS domain id");
  registry.Add("bus.dds_config", &config.dds_config, "Cyclone DDS XML or file://path");
  registry.Add("bus.dds_security", &config.dds_security,
               "DDS Security credentials directory (ddpgfd security init DIR); empty: no security");
  registry.Add("bus.dds_role", &config.dds_role, "the role whose certificate this process presents");
  registry.Add("bus.dds_security_plugins", &config.dds_security_plugins,
               "directory of Cyclone's libdds_security_{auth,ac,crypto}.so");
  registry.AddTable(
      "channels",
      [&config](const std::string& subkey, const ConfigValue& value) {
        config.channels.ApplyOverride(subkey, value);
      },
      "per-channel override NAME.field=value");
}

}  // namespace ddpgfd::bus
