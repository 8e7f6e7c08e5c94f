// The services speak systemd's notify protocol (sd_notify(3)); this test is
// the manager's side: an AF_UNIX datagram socket named by NOTIFY_SOCKET, with
// WATCHDOG_USEC set, as a Type=notify unit with WatchdogSec= gives them.
// - READY=1 comes only once the service serves: a learner waiting for the
//   replay server's sizes is not ready; it is once the replay answers.
// - WATCHDOG=1 keeps coming (every half WATCHDOG_USEC) and stops while the
//   process is stalled (SIGSTOP), then resumes (SIGCONT).
// - STOPPING=1 on SIGTERM, then exit 0.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/process/child_process.h"
#include "common/process/heartbeat.h"
#include "common/process/systemd_notify.h"

namespace ddpgfd {
namespace {

const std::string kBin = DDPGFD_BINARY_DIR;
using Clock = std::chrono::steady_clock;

// The manager's end of NOTIFY_SOCKET: one datagram per sd_notify call. Read
// all the time by a thread of its own, as systemd does: a sender blocks once
// the socket's queue (10 datagrams) is full.
class NotifySocket {
 public:
  explicit NotifySocket(std::string path) : path_(std::move(path)) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    path_.copy(addr.sun_path, sizeof(addr.sun_path) - 1);
    std::filesystem::remove(path_);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) throw std::runtime_error("bind " + path_);
    timeval tv{0, 100'000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    reader_ = std::thread([this] {
      char buffer[4096];
      while (!stop_) {
        const ssize_t n = recv(fd_, buffer, sizeof(buffer), 0);
        if (n <= 0) continue;
        std::lock_guard<std::mutex> lock(mutex_);
        received_.emplace_back(std::string(buffer, static_cast<size_t>(n)));
        arrived_.notify_all();
      }
    });
  }
  ~NotifySocket() {
    stop_ = true;
    reader_.join();
    close(fd_);
    std::filesystem::remove(path_);
  }
  const std::string& path() const { return path_; }

  // The next datagram not yet taken, within timeout_ms, or nullopt.
  std::optional<std::string> Next(int64_t timeout_ms) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!arrived_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return taken_ < received_.size(); })) {
      return std::nullopt;
    }
    return received_[taken_++];
  }
  // Datagrams arriving within the next `ms` (those not yet taken dropped first).
  std::vector<std::string> During(int64_t ms) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      taken_ = received_.size();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> got(received_.begin() + static_cast<std::ptrdiff_t>(taken_), received_.end());
    taken_ = received_.size();
    return got;
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<std::string> received_;
  size_t taken_ = 0;
  std::thread reader_;
};

int Count(const std::vector<std::string>& messages, const std::string& what) {
  int n = 0;
  for (const auto& m : messages) n += m.find(what) != std::string::npos ? 1 : 0;
  return n;
}

class SystemdNotify : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ddpgfd-notify-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (HasFailure()) {
      for (const char* log : {"learner.log", "replay.log"}) {
        std::ifstream in(Path(log));
        std::printf("---- %s\n%s\n", log, std::string(std::istreambuf_iterator<char>(in), {}).c_str());
      }
    }
    std::filesystem::remove_all(dir_);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Starts `argv` as if systemd did: NOTIFY_SOCKET and WATCHDOG_USEC in its
  // environment (a 1 s watchdog: a ping every 500 ms).
  std::unique_ptr<ChildProcess> StartUnder(const NotifySocket& socket, const std::vector<std::string>& argv,
                                           const std::string& log) {
    setenv("NOTIFY_SOCKET", socket.path().c_str(), 1);
    setenv("WATCHDOG_USEC", "1000000", 1);
    auto child = std::make_unique<ChildProcess>(argv, Path(log));
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    return child;
  }

  std::filesystem::path dir_;
};

TEST_F(SystemdNotify, ReadyOnlyWhenServingWatchdogWhileRunningStoppingAtTheEnd) {
  NotifySocket learner_socket(Path("learner.sock")), replay_socket(Path("replay.sock"));
  auto learner = StartUnder(learner_socket,
                            {kBin + "/learner/ddpgfd-learner", "--checkpoint_dir", Path("checkpoints"), "--hidden", "16",
                             "16", "--bus.dds_security", "off"},
                            "learner.log");
  // No replay server yet: the learner waits for the sizes and is not ready,
  // nor does it ping a watchdog it is not serving under.
  const auto before = learner_socket.During(3000);
  EXPECT_TRUE(before.empty()) << "the learner notified before serving: " << before.front();
  ASSERT_FALSE(learner->Wait(0).has_value()) << "the learner ended while waiting for the replay server";

  auto replay = StartUnder(replay_socket,
                           {kBin + "/replay_server/ddpgfd-replay", "--obs_dim", "5", "--act_dim", "2", "--data_dir",
                            Path("replay"), "--bus.dds_security", "off"},
                           "replay.log");
  const auto replay_ready = replay_socket.Next(20000);
  ASSERT_TRUE(replay_ready) << "no READY=1 from the replay server";
  EXPECT_NE(replay_ready->find("READY=1"), std::string::npos) << *replay_ready;
  EXPECT_NE(replay_ready->find("STATUS=serving"), std::string::npos) << *replay_ready;

  const auto learner_ready = learner_socket.Next(30000);
  ASSERT_TRUE(learner_ready) << "no READY=1 from the learner once the replay server served";
  EXPECT_NE(learner_ready->find("READY=1"), std::string::npos) << *learner_ready;

  // Pings every ~500 ms: 3 s hold at least 4 (and not a flood).
  const auto running = learner_socket.During(3000);
  EXPECT_GE(Count(running, "WATCHDOG=1"), 4);
  EXPECT_LE(Count(running, "WATCHDOG=1"), 8);
  EXPECT_GE(Count(replay_socket.During(1500), "WATCHDOG=1"), 2);

  // Stalled: no ping at all for 2 s (systemd would act after WatchdogSec).
  learner->Signal(SIGSTOP);
  learner_socket.During(100);  // one sent just before the stop may be in flight
  EXPECT_EQ(Count(learner_socket.During(2000), "WATCHDOG=1"), 0);
  learner->Signal(SIGCONT);
  EXPECT_GE(Count(learner_socket.During(2000), "WATCHDOG=1"), 2) << "pings did not resume after SIGCONT";

  learner->Signal(SIGTERM);
  // Next, not During: During drops what arrived before it starts, and the
  // learner may stop and say so (within ~3 ms) before this thread gets there.
  bool stopping = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!stopping && std::chrono::steady_clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    const auto m = learner_socket.Next(std::max<int64_t>(left.count(), 1));
    if (!m) break;
    stopping = m->find("STOPPING=1") != std::string::npos;
  }
  EXPECT_TRUE(stopping) << "no STOPPING=1 at SIGTERM";
  EXPECT_EQ(learner->Wait(20000), 0);
  replay->Signal(SIGTERM);
  EXPECT_EQ(replay->Wait(20000), 0);
}

// In-process: the pings depend on the main loop's heartbeat, not only on the
// process being alive -- a loop that stops beating gets no more pings.
TEST_F(SystemdNotify, PingsOnlyWhileTheLoopBeats) {
  NotifySocket socket(Path("self.sock"));
  setenv("NOTIFY_SOCKET", socket.path().c_str(), 1);
  setenv("WATCHDOG_USEC", "400000", 1);  // a ping every 200 ms
  Heartbeat heartbeat;
  std::atomic<bool> looping{true}, done{false};
  std::thread loop([&] {
    while (!done) {
      if (looping) heartbeat.Beat();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  {
    const ServiceNotifier notifier("testing", [&](int64_t max_age_us) { return heartbeat.age_us() < max_age_us; });
    EXPECT_EQ(notifier.ping_interval_us(), 200000);
    const auto ready = socket.Next(2000);
    ASSERT_TRUE(ready);
    EXPECT_EQ(*ready, "READY=1\nSTATUS=testing");
    EXPECT_GE(Count(socket.During(1000), "WATCHDOG=1"), 4);
    looping = false;  // the loop hangs; the process does not
    socket.During(450);  // the last beat ages past one interval
    EXPECT_EQ(Count(socket.During(1000), "WATCHDOG=1"), 0);
    looping = true;
    EXPECT_GE(Count(socket.During(1000), "WATCHDOG=1"), 3);
  }
  EXPECT_EQ(socket.Next(1000).value_or(""), "STOPPING=1");
  done = true;
  loop.join();
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
}

// Outside systemd: nothing is sent and no thread runs.
TEST_F(SystemdNotify, WithoutNotifySocketItIsSilent) {
  unsetenv("NOTIFY_SOCKET");
  setenv("WATCHDOG_USEC", "400000", 1);
  const ServiceNotifier notifier("testing", [](int64_t) { return true; });
  EXPECT_EQ(notifier.ping_interval_us(), 0);
  unsetenv("WATCHDOG_USEC");
}

}  // namespace
}  // namespace ddpgfd
