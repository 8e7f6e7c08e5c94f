#include "common/config/config_checks.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "common/error.h"

namespace ddpgfd {

namespace fs = std::filesystem;

void RequireSeconds(const std::string& key, double seconds, double max_s) {
  if (!(std::isfinite(seconds) && seconds > 0.0 && seconds <= max_s)) {
    std::ostringstream s;
    s << key << ": " << seconds << " s is not in (0, " << max_s << "] s";
    throw StartupError(s.str());
  }
}

void RequireWritableDirectory(const std::string& key, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) {
    throw StartupError(key + ": " + dir + " is not a directory and cannot be made one" +
                       (ec ? " (" + ec.message() + ")" : std::string()));
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) throw StartupError(key + ": cannot write in " + dir);
}

void RequireWritableFileDirectory(const std::string& key, const std::string& file) {
  const fs::path parent = fs::path(file).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  if (fs::is_directory(file)) throw StartupError(key + ": " + file + " is a directory");
  if (!fs::is_directory(dir)) throw StartupError(key + ": the directory " + dir + " does not exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0) throw StartupError(key + ": cannot write in " + dir);
}

}  // namespace ddpgfd
