#include "common/bus/dds_security.h"

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>

#include "common/error.h"

#ifndef DDPGFD_DDS_SECURITY_PLUGIN_DIR
#define DDPGFD_DDS_SECURITY_PLUGIN_DIR ""
#endif

namespace ddpgfd::bus {

namespace fs = std::filesystem;

namespace {

// The six training topics, for the roles that only watch.
std::vector<std::string_view> TrainingTopics() {
  return {"TRANSITIONS", "TRANSITION_ACK", "SAMPLE_REQUEST", "SAMPLE_RESPONSE", "PRIORITY_UPDATE", "POLICY_WEIGHTS"};
}

std::string TopicList(const std::vector<std::string_view>& topics) {
  std::string xml = "<topics>";
  for (std::string_view t : topics) xml += "<topic>" + std::string(t) + "</topic>";
  return xml + "</topics>";
}

void RequireFile(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw StartupError("bus.dds_security: " + what + " " + path.string() + " is missing (make one with `ddpgfd security init DIR`)");
  }
}

}  // namespace

const std::vector<RolePermissions>& DdsRoles() {
  static const std::vector<RolePermissions> roles{
      // The replay server acknowledges what it stored and answers sample requests.
      {"replay", {"TRANSITION_ACK", "SAMPLE_RESPONSE"}, {"TRANSITIONS", "SAMPLE_REQUEST", "PRIORITY_UPDATE"}},
      // Only the learner says what the policy is and what to sample.
      {"learner", {"POLICY_WEIGHTS", "SAMPLE_REQUEST", "PRIORITY_UPDATE"}, {"SAMPLE_RESPONSE"}},
      // Actors send transitions and hear acks and weights.
      {"actor", {"TRANSITIONS"}, {"TRANSITION_ACK", "POLICY_WEIGHTS"}},
      // An evaluator inserts nothing: it only needs the weights.
      {"evaluator", {}, {"POLICY_WEIGHTS"}},
      // The mirror copies DDS traffic onto LCM for lcm-spy and lcm-logger.
      {"mirror", {}, TrainingTopics()},
      // Inspection and the bus benchmark: read everything, write only the benchmark's topic.
      {"tools", {"BENCH_DDS"}, [] {
         auto t = TrainingTopics();
         t.emplace_back("BENCH_DDS");
         return t;
       }()},
  };
  return roles;
}

const RolePermissions& DdsRole(std::string_view role) {
  const auto& roles = DdsRoles();
  const auto it = std::find_if(roles.begin(), roles.end(), [&](const RolePermissions& r) { return r.role == role; });
  if (it == roles.end()) {
    std::string known;
    for (const auto& r : roles) known += (known.empty() ? "" : ", ") + std::string(r.role);
    throw StartupError("bus.dds_role: '" + std::string(role) + "' is not a role (" + known + ")");
  }
  return *it;
}

std::string DdsSubjectName(std::string_view role) { return "CN=ddpgfd-" + std::string(role) + ",O=ddpgfd"; }

std::string GovernanceXml() {
  // Element order is the OMG schema's (omg_shared_ca_governance.xsd).
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>SIGN</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN_WITH_ORIGIN_AUTHENTICATION</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string PermissionsXml(const std::string& not_before, const std::string& not_after) {
  std::string xml = R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
)";
  for (const RolePermissions& r : DdsRoles()) {
    xml += "    <grant name=\"ddpgfd_" + std::string(r.role) + "\">\n";
    xml += "      <subject_name>" + DdsSubjectName(r.role) + "</subject_name>\n";
    xml += "      <validity><not_before>";
    xml += not_before;
    xml += "</not_before><not_after>";
    xml += not_after;
    xml += "</not_after></validity>\n";
    xml += "      <allow_rule>\n        <domains><id_range><min>0</min><max>230</max></id_range></domains>\n";
    if (!r.publish.empty()) xml += "        <publish>" + TopicList(r.publish) + "</publish>\n";
    if (!r.subscribe.empty()) xml += "        <subscribe>" + TopicList(r.subscribe) + "</subscribe>\n";
    xml += "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n";
  }
  return xml + "  </permissions>\n</dds>\n";
}

std::string DdsSecurityConfig(const std::string& dir, const std::string& role, const std::string& plugin_dir) {
  (void)DdsRole(role);
  std::error_code ec;
  const fs::path base = fs::absolute(dir, ec);
  if (ec || !fs::is_directory(base, ec)) {
    throw StartupError("bus.dds_security: " + dir + " is not a directory (make one with `ddpgfd security init DIR`)");
  }
  // The paths go into XML and into Cyclone's comma-separated configuration list.
  if (base.string().find_first_of(",<>&\"'") != std::string::npos) {
    throw StartupError("bus.dds_security: " + base.string() + ": the path may not contain , < > & \" or '");
  }
  const fs::path ca = base / "ca.pem", governance = base / "governance.p7s", permissions = base / "permissions.p7s";
  const fs::path cert = base / role / "cert.pem", key = base / role / "key.pem";
  RequireFile(ca, "the CA certificate");
  RequireFile(governance, "the signed governance document");
  RequireFile(permissions, "the signed permissions document");
  RequireFile(cert, "the " + role + " certificate");
  RequireFile(key, "the " + role + " private key");
  struct stat st {};
  if (::stat(key.c_str(), &st) == 0 && (st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    throw StartupError("bus.dds_security: " + key.string() + " is readable by others (chmod 600 it)");
  }
  for (std::string_view plugin : {"auth", "ac", "crypto"}) {
    RequireFile(fs::path(plugin_dir) / ("libdds_security_" + std::string(plugin) + ".so"),
                "the Cyclone DDS Security plugin (bus.dds_security_plugins)");
  }
  auto library = [&](const std::string& name, const std::string& init, const std::string& fini) {
    return R"(<Library path=")" + (fs::path(plugin_dir) / ("libdds_security_" + name + ".so")).string() +
           R"(" initFunction=")" + init + R"(" finalizeFunction=")" + fini + R"("/>)";
  };
  auto file = [](const fs::path& p) { return "file:" + p.string(); };
  return R"(<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any"><Security><Authentication>)" +
         library("auth", "init_authentication", "finalize_authentication") + "<IdentityCertificate>" + file(cert) +
         "</IdentityCertificate><IdentityCA>" + file(ca) + "</IdentityCA><PrivateKey>" + file(key) +
         "</PrivateKey></Authentication><AccessControl>" +
         library("ac", "init_access_control", "finalize_access_control") + "<PermissionsCA>" + file(ca) +
         "</PermissionsCA><Governance>" + file(governance) + "</Governance><Permissions>" + file(permissions) +
         "</Permissions></AccessControl><Cryptographic>" + library("crypto", "init_crypto", "finalize_crypto") +
         "</Cryptographic></Security></Domain></CycloneDDS>";
}

std::string DefaultDdsSecurityPluginDir() { return DDPGFD_DDS_SECURITY_PLUGIN_DIR; }

}  // namespace ddpgfd::bus
