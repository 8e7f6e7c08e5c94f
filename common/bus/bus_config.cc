#include "common/bus/bus_config.h"

#include <cstdlib>
#include <fstream>
#include <iterator>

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

namespace {

// The Cyclone configuration text: XML fragments as they are, file:// URIs read.
std::string ConfigText(const std::string& list) {
  std::string text;
  size_t at = 0;
  while (at <= list.size()) {
    // A fragment may hold commas; a URI does not.
    size_t end;
    if (list.compare(at, 7, "file://") == 0) {
      end = list.find(',', at);
      if (end == std::string::npos) end = list.size();
      std::ifstream in(list.substr(at + 7, end - at - 7));
      text += std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    } else {
      end = list.find("</CycloneDDS>", at);
      end = end == std::string::npos ? list.size() : end + 13;
      text += list.substr(at, end - at);
    }
    at = end + 1;
  }
  return text;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

bool IsHostLocalDdsConfig(const std::string& config) {
  const std::string text = ConfigText(config);
  const size_t interfaces = Count(text, "<NetworkInterface ");
  return interfaces > 0 && Count(text, "<NetworkInterface name=\"lo\"") == interfaces &&
         text.find("<AllowMulticast>false</AllowMulticast>") != std::string::npos;
}

std::string EffectiveDdsConfig(const BusConfig& config) {
  if (config.dds_security == "off") return config.dds_config;
  std::string base = config.dds_config;
  if (base.empty()) {
    // Read once at start-up, before threads that could set the environment.
    const char* env = std::getenv("CYCLONEDDS_URI");  // NOLINT(concurrency-mt-unsafe)
    base = env ? env : "";
  }
  if (config.dds_security.empty()) {
    // On by default beyond this host: an unauthenticated participant on a
    // lab network would let anyone there steer training.
    if (!IsHostLocalDdsConfig(base)) {
      throw StartupError(
          "bus.dds_security: Cyclone DDS is not configured for this host only (loopback), so training traffic would "
          "be open to every host on the network: make credentials with `ddpgfd security init DIR` and set "
          "bus.dds_security = DIR, or set bus.dds_security = \"off\"");
    }
    return config.dds_config;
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
  // A role given is checked here; none is needed by a process that opens no DDS
  // participant (the gate, the driver), and one that does fails when it opens it.
  if (!dds_security.empty() && dds_security != "off" && !dds_role.empty()) (void)DdsRole(dds_role);
  channels.Validate();
}

void RegisterBusConfig(ConfigRegistry& registry, BusConfig& config) {
  registry.AddEnum("bus.transport", &config.transport, TransportNames(), "the buses");
  registry.Add("bus.lcm_robot_url", &config.lcm_robot_url, "LCM URL of robot traffic");
  registry.Add("bus.lcm_training_url", &config.lcm_training_url, "LCM URL of training traffic");
  registry.Add("bus.dds_domain_id", &config.dds_domain_id, "Cyclone DDS domain id");
  registry.Add("bus.dds_config", &config.dds_config, "Cyclone DDS XML or file://path");
  registry.Add("bus.dds_security", &config.dds_security,
               "DDS Security credentials directory (ddpgfd security init DIR); \"\": required unless DDS is host-local; "
               "\"off\": none");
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
