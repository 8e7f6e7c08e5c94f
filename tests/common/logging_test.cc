// Log lines: under systemd (stderr is the stream JOURNAL_STREAM names) plain
// lines with a syslog priority prefix and no timestamp; elsewhere the
// timestamped form; never colour codes in a file.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "common/error.h"
#include "common/logging.h"

namespace ddpgfd {
namespace {

// Runs `log` with stderr redirected to a fresh file; returns what it wrote.
template <typename F>
std::string StderrOf(const std::string& journal_stream, F log, bool journal_names_the_file) {
  const std::string path = ::testing::TempDir() + "/ddpgfd_logging_test.txt";
  std::remove(path.c_str());
  std::FILE* file = std::fopen(path.c_str(), "w");
  const int saved = dup(STDERR_FILENO);
  dup2(fileno(file), STDERR_FILENO);
  std::string stream = journal_stream;
  if (journal_names_the_file) {
    struct stat st {};
    fstat(STDERR_FILENO, &st);
    stream = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  }
  if (stream.empty()) {
    unsetenv("JOURNAL_STREAM");
  } else {
    setenv("JOURNAL_STREAM", stream.c_str(), 1);
  }
  log();
  spdlog::default_logger()->flush();
  dup2(saved, STDERR_FILENO);
  close(saved);
  std::fclose(file);
  unsetenv("JOURNAL_STREAM");
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Logging, ToTheJournalPlainLinesWithPriorityPrefixes) {
  const std::string out = StderrOf(
      "",
      [] {
        EXPECT_TRUE(StderrIsJournal());
        SetupLogging("replay", "info");
        spdlog::info("serving");
        spdlog::warn("slow disk");
        spdlog::error("sync failed");
        spdlog::critical("bad config");
      },
      true);
  const std::string pid = std::to_string(getpid());
  EXPECT_EQ(out, "<6>info [replay " + pid + "] serving\n<4>warning [replay " + pid + "] slow disk\n<3>error [replay " +
                     pid + "] sync failed\n<2>critical [replay " + pid + "] bad config\n");
}

TEST(Logging, ElsewhereTimestampedAndNoColourInAFile) {
  // JOURNAL_STREAM inherited by a child whose stderr went elsewhere: not the journal.
  const std::string out = StderrOf(
      "1:2",
      [] {
        EXPECT_FALSE(StderrIsJournal());
        SetupLogging("learner", "info");
        spdlog::warn("slow");
      },
      false);
  EXPECT_EQ(out.find('\x1b'), std::string::npos) << out;
  EXPECT_EQ(out.rfind("<", 0), std::string::npos) << out;
  // 2026-12-17T10:42:27.636 warning [learner PID] slow
  ASSERT_GE(out.size(), 24u) << out;
  EXPECT_EQ(out[4], '-');
  EXPECT_EQ(out[10], 'T');
  EXPECT_EQ(out[19], '.');
  EXPECT_NE(out.find(" warning [learner " + std::to_string(getpid()) + "] slow\n"), std::string::npos) << out;
  StderrOf("garbage", [] { EXPECT_FALSE(StderrIsJournal()); }, false);
}

TEST(Logging, UnknownLevelFailsNamingIt) {
  try {
    SetupLogging("x", "loud");
    FAIL() << "no error";
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown level 'loud'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ddpgfd
