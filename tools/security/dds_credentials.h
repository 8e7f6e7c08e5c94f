#pragma once

// Makes a DDS Security credentials directory with the openssl command (the
// layout is in common/bus/dds_security.h): a project CA, one EC P-256
// identity certificate per role, and the governance and permissions
// documents signed by the CA. Used by `ddpgfd security init DIR` and, with a
// temporary directory, by the one-host launcher.

#include <string>

namespace ddpgfd::security {

struct CredentialsOptions {
  int days = 3650;  // how long certificates and grants are valid
  std::string openssl;  // the openssl program; empty: found on PATH
};

// Writes the credentials into `dir`, which must not exist or be empty; it is
// made mode 0700 and every private key 0600. Throws StartupError naming the
// cause (a non-empty directory, openssl missing or failing with its message).
void MakeDdsCredentials(const std::string& dir, const CredentialsOptions& options = {});

// A fresh credentials directory under $TMPDIR (or /tmp), removed with the object.
class TemporaryCredentials {
 public:
  TemporaryCredentials();  // throws StartupError
  ~TemporaryCredentials();
  TemporaryCredentials(const TemporaryCredentials&) = delete;
  TemporaryCredentials& operator=(const TemporaryCredentials&) = delete;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

}  // namespace ddpgfd::security
