#pragma once

// DDS Security on the training domain (DESIGN.md "Trust on the training
// bus"): who may publish and subscribe which DDS topic, the governance and
// permissions documents that say so, and the Cyclone DDS configuration that
// loads Cyclone's own authentication, access-control and crypto plugins with
// one role's certificate.
//
// A credentials directory (made by `ddpgfd security init DIR`) holds:
//   ca.pem                 the project CA (identity and permissions CA)
//   governance.p7s         governance.xml signed by the CA (S/MIME)
//   permissions.p7s        permissions.xml (one grant per role) signed by the CA
//   ROLE/cert.pem          the role's identity certificate, subject CN=ddpgfd-ROLE,O=ddpgfd
//   ROLE/key.pem           its private key (mode 0600)
// ca.key, the CA's private key, signs new certificates; it belongs on the
// host that runs `security init` only (docs/OPERATIONS.md).

#include <string>
#include <string_view>
#include <vector>

namespace ddpgfd::bus {

struct RolePermissions {
  std::string_view role;
  std::vector<std::string_view> publish;    // DDS topics (channel names)
  std::vector<std::string_view> subscribe;
};

// Every role of the training domain with its topics (the table and its
// reasons are in dds_security.cc).
const std::vector<RolePermissions>& DdsRoles();
// The role's entry; throws StartupError naming the known roles.
const RolePermissions& DdsRole(std::string_view role);

// The certificate subject of a role, as the permissions grant names it.
std::string DdsSubjectName(std::string_view role);

// governance.xml: no unauthenticated participant joins domains 0..230; every
// topic has read and write access control; discovery, liveliness and every
// submessage are signed with origin authentication (a reader of a topic
// cannot forge its writer's messages to other readers). Payloads are not
// encrypted: training data is not secret, and signing costs less.
std::string GovernanceXml();
// permissions.xml: one grant per role of DdsRoles(), valid from `not_before`
// to `not_after` (UTC, "YYYY-MM-DDThh:mm:ss"); anything not granted is denied.
std::string PermissionsXml(const std::string& not_before, const std::string& not_after);

// The Cyclone DDS configuration fragment (<CycloneDDS>...</CycloneDDS>) that
// turns DDS Security on for `role` with the credentials in `dir`.
// `plugin_dir` holds libdds_security_{auth,ac,crypto}.so. Throws StartupError
// naming a missing file, an unknown role, or a private key others can read.
std::string DdsSecurityConfig(const std::string& dir, const std::string& role, const std::string& plugin_dir);

// Where Debian's libddsc0debian puts the plugins (found at build time).
std::string DefaultDdsSecurityPluginDir();

}  // namespace ddpgfd::bus
