#pragma once

#include <string>

namespace ddpgfd {

// The one logging set-up call of every process: spdlog to stderr, lines tagged
// with the process name; colour only on a terminal; under systemd, when
// stderr is the journal, plain lines with a "<N>" syslog-priority prefix and
// no timestamp (the journal keeps its own). `level` is trace|debug|info|warn|error|critical|off;
// anything else throws StartupError naming "log-level".
void SetupLogging(const std::string& process_name, const std::string& level);

// True when stderr is the stream systemd's JOURNAL_STREAM names.
bool StderrIsJournal();

}  // namespace ddpgfd
