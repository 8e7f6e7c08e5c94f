#pragma once

#include <string>

namespace ddpgfd {

// Start-up checks shared by the services' config validation. Each throws
// StartupError with one line naming the key and the cause (exit 2).

// A period or timeout in seconds: finite, > 0 and at most max_s (a day by
// default). Beyond that a std::chrono duration built from it overflows
// (1e300 s became a negative period: the loop spun).
void RequireSeconds(const std::string& key, double seconds, double max_s = 86400.0);

// A directory the service writes into: made if missing, then it must be a
// directory this process can write in.
void RequireWritableDirectory(const std::string& key, const std::string& dir);

// A file the service writes later (at shutdown, say): its directory must
// exist and be writable now, not when the file is due.
void RequireWritableFileDirectory(const std::string& key, const std::string& file);

}  // namespace ddpgfd
