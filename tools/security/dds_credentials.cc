#include "tools/security/dds_credentials.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "common/atomic_file.h"
#include "common/bus/dds_security.h"
#include "common/error.h"
#include "common/process/child_process.h"

namespace ddpgfd::security {

namespace fs = std::filesystem;

namespace {

std::string FindOpenssl(const std::string& configured) {
  if (!configured.empty()) return configured;
  const char* path = std::getenv("PATH");  // NOLINT(concurrency-mt-unsafe): nothing here sets the environment
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path candidate = fs::path(d.empty() ? "." : d) / "openssl";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  throw StartupError("security init: the openssl command is not installed (Debian package openssl)");
}

std::string LastLine(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

// Runs openssl with `args`; its output goes to `log`, whose last line names a failure.
void Openssl(const std::string& openssl, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{openssl};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess child(argv, log.string());
  const auto status = child.Wait(60'000);
  if (!status || *status != 0) {
    throw StartupError("security init: openssl " + args.front() + " failed: " + LastLine(log));
  }
}

std::string UtcTime(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  return text;
}

void MakePrivateDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw StartupError("security init: cannot create " + dir.string() + ": " + ec.message());
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::replace, ec);
  if (ec) throw StartupError("security init: cannot make " + dir.string() + " private: " + ec.message());
}

void MakeKey(const std::string& openssl, const fs::path& key, const fs::path& log) {
  Openssl(openssl, {"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out", key.string()}, log);
  if (::chmod(key.c_str(), S_IRUSR | S_IWUSR) != 0) throw StartupError("security init: cannot chmod 600 " + key.string());
}

void WriteText(const fs::path& file, const std::string& text) {
  try {
    WriteFileAtomically(file.string(), text);
  } catch (const std::runtime_error& e) {
    throw StartupError(std::string("security init: ") + e.what());
  }
}

}  // namespace

void MakeDdsCredentials(const std::string& dir_name, const CredentialsOptions& options) {
  if (options.days < 1 || options.days > 36500) throw StartupError("security init: --days must be in [1, 36500]");
  const std::string openssl = FindOpenssl(options.openssl);
  std::error_code ec;
  const fs::path dir = fs::absolute(dir_name, ec);
  if (fs::exists(dir, ec) && (!fs::is_directory(dir, ec) || !fs::is_empty(dir, ec))) {
    throw StartupError("security init: " + dir.string() + " exists and is not an empty directory (credentials are never overwritten)");
  }
  MakePrivateDir(dir);
  const fs::path log = dir / "openssl.log";
  const std::string days = std::to_string(options.days);
  std::random_device random;
  auto serial = [&] { return std::to_string((static_cast<uint64_t>(random()) << 31) ^ random()); };

  // The CA: identity CA and permissions CA in one.
  const fs::path ca_key = dir / "ca.key", ca = dir / "ca.pem";
  MakeKey(openssl, ca_key, log);
  Openssl(openssl, {"req", "-x509", "-new", "-key", ca_key.string(), "-subj", "/O=ddpgfd/CN=ddpgfd CA", "-days", days,
                    "-set_serial", serial(), "-addext", "basicConstraints=critical,CA:TRUE",
                    "-addext", "keyUsage=critical,keyCertSign,cRLSign,digitalSignature", "-out", ca.string()},
          log);
  // One identity per role; the subject is what the permissions grant names.
  for (const bus::RolePermissions& role : bus::DdsRoles()) {
    const fs::path role_dir = dir / std::string(role.role);
    MakePrivateDir(role_dir);
    const fs::path key = role_dir / "key.pem", csr = role_dir / "cert.csr", cert = role_dir / "cert.pem";
    MakeKey(openssl, key, log);
    Openssl(openssl, {"req", "-new", "-key", key.string(), "-subj", "/O=ddpgfd/CN=ddpgfd-" + std::string(role.role),
                      "-out", csr.string()},
            log);
    Openssl(openssl, {"x509", "-req", "-in", csr.string(), "-CA", ca.string(), "-CAkey", ca_key.string(), "-set_serial",
                      serial(), "-days", days, "-out", cert.string()},
            log);
    fs::remove(csr, ec);
  }
  // The documents, signed by the CA (S/MIME, as DDS Security reads them).
  const std::time_t now = std::time(nullptr);
  WriteText(dir / "governance.xml", bus::GovernanceXml());
  // A day's grace before now: hosts' clocks differ.
  WriteText(dir / "permissions.xml", bus::PermissionsXml(UtcTime(now - 86400), UtcTime(now + 86400L * options.days)));
  for (const char* doc : {"governance", "permissions"}) {
    Openssl(openssl, {"smime", "-sign", "-text", "-in", (dir / (std::string(doc) + ".xml")).string(), "-out",
                      (dir / (std::string(doc) + ".p7s")).string(), "-signer", ca.string(), "-inkey", ca_key.string()},
            log);
  }
  fs::remove(log, ec);
}

TemporaryCredentials::TemporaryCredentials() {
  const char* tmp = std::getenv("TMPDIR");  // NOLINT(concurrency-mt-unsafe): nothing here sets the environment
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/ddpgfd-security-XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr) throw StartupError("security: cannot make a directory under " + pattern);
  dir_ = pattern;
  try {
    CredentialsOptions options;
    options.days = 30;
    MakeDdsCredentials(dir_, options);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
    throw;
  }
}

TemporaryCredentials::~TemporaryCredentials() {
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

}  // namespace ddpgfd::security
