#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/bus/channels.h"
#include "common/bus/dds_security.h"
#include "common/config/config_registry.h"

namespace ddpgfd::bus {

enum class TransportKind { kNetwork, kInProcess };
const std::vector<std::pair<std::string_view, TransportKind>>& TransportNames();  // "network", "in_process"

struct BusConfig {
  // kNetwork: LCM and Cyclone DDS as the channel table says. kInProcess: every
  // channel inside this process (unit tests, single-process runs).
  TransportKind transport = TransportKind::kNetwork;
  // Robot and training traffic on different groups/ports, so the 1 kHz loop
  // never decodes bulk data. ttl=0 keeps traffic on this host; recv_buf_size is
  // capped by net.core.rmem_max (deploy/sysctl).
  std::string lcm_robot_url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
  std::string lcm_training_url = "udpm://239.255.76.68:7668?ttl=0&recv_buf_size=4194304";
  int32_t dds_domain_id = 0;
  // Cyclone DDS configuration: XML text or file://path. Empty: CYCLONEDDS_URI
  // from the environment, or Cyclone's defaults.
  std::string dds_config;
  // DDS Security: a credentials directory (`ddpgfd security init DIR`) and
  // the role whose certificate this process presents. Empty: none, which is
  // allowed only when Cyclone is configured host-local; "off": none anyway.
  std::string dds_security;
  std::string dds_role;  // each program sets its own (replay, learner, actor, ...)
  std::string dds_security_plugins = DefaultDdsSecurityPluginDir();
  ChannelTable channels = ChannelTable::Default();

  // Throws StartupError naming the bad field.
  void Validate() const;
};

// Cyclone DDS on this host only: the loopback interface, no multicast,
// unicast discovery to 127.0.0.1 (deploy/cyclonedds/loopback.xml, as one
// line of XML for bus.dds_config). One-host stacks use it, so they never
// join a lab network's DDS domain.
std::string HostLocalDdsConfig();

// What Cyclone DDS is configured with: bus.dds_config (or CYCLONEDDS_URI when
// empty), plus the DDS Security fragment when bus.dds_security is set. Empty:
// Cyclone reads CYCLONEDDS_URI itself. Throws StartupError (DdsSecurityConfig;
// no bus.dds_security while the configuration reaches beyond this host).
std::string EffectiveDdsConfig(const BusConfig& config);

// True when the configuration (XML fragments and file:// URIs, comma-
// separated) keeps Cyclone on the loopback interface without multicast.
bool IsHostLocalDdsConfig(const std::string& config);

// Declares the bus fields ([bus] in files, --bus.* flags, [channels.NAME] overrides).
void RegisterBusConfig(ConfigRegistry& registry, BusConfig& config);

}  // namespace ddpgfd::bus
