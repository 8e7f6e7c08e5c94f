#pragma once

#include <atomic>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "common/bus/bus.h"
#include "common/rt/realtime.h"
#include "msgs/robot_bus_auth.h"
#include "robot_driver/command_inbox.h"
#include "robot_driver/driver_config.h"
#include "robot_driver/driver_loop.h"
#include "robot_driver/robot_backend.h"
#include "robot_driver/scene_publisher.h"
#include "robot_driver/state_publisher.h"

namespace ddpgfd::robot_driver {

// The two robot-bus keys the driver uses: it signs with its own and checks
// commands with the gate's. Throws StartupError naming the file (and role).
struct DriverKeys {
  msgs::Key driver{}, safety{}, actor{};  // actor: scene reset requests
};
DriverKeys LoadDriverKeys(const std::string& key_file);

// The backend `config.backend` names (not opened yet).
std::unique_ptr<RobotBackend> MakeBackend(const DriverConfig& config);

// The running driver on a bus: the command inbox (subscribed to
// ROBOT_COMMAND), the state publisher thread (ROBOT_STATE), the scene
// publisher (SCENE_STATE / SCENE_RESET, a backend with a scene) and the 1 kHz
// loop on its own thread at SCHED_FIFO rt_priority, over an opened backend.
// Usable in-process (tests, one-process stacks) as well as by RunDriver.
class DriverService {
 public:
  // `backend` must be open. Throws StartupError when require_realtime is set
  // and the loop's SCHED_FIFO is refused (otherwise a loud warning).
  DriverService(bus::Bus& bus, const DriverConfig& config, const DriverKeys& keys,
                std::unique_ptr<RobotBackend> backend);
  ~DriverService();  // Stop()
  DriverService(const DriverService&) = delete;
  DriverService& operator=(const DriverService&) = delete;

  // Holds the arm to rest (at most driver.stop_timeout_s), stops the loop
  // and the I/O, closes the backend. Idempotent.
  void Stop();

  DriverMode mode() const { return loop_.published_mode(); }
  int64_t session_id() const { return session_id_; }
  const rt::RealtimeReport& loop_realtime() const { return loop_realtime_; }
  bool stopped_at_rest() const { return stopped_at_rest_; }
  // Every counter on one line, for the log (any thread).
  std::string DescribeCounters() const;
  const DriverLoopCounters& loop_counters() const { return loop_.counters(); }
  const msgs::RobotBusCounters& command_counters() const { return inbox_.counters(); }

 private:
  DriverConfig config_;
  int64_t session_id_;
  std::unique_ptr<RobotBackend> backend_;
  CommandInbox inbox_;
  StatePublisher publisher_;
  DriverLoop loop_;
  bus::Subscription commands_;
  std::unique_ptr<ScenePublisher> scene_;  // a backend with a scene (the twin)
  std::atomic<bool> stop_{false};
  // A member, not a local: the loop thread may still be inside set_value when get() returns.
  std::promise<rt::RealtimeReport> loop_started_;
  rt::RealtimeReport loop_realtime_;
  bool stopped_ = false, stopped_at_rest_ = false;
  std::thread loop_thread_;
};

// The ddpgfd-driver process (main calls it inside RunService): validates the
// config, reads both keys, opens the backend, locks memory, puts this thread
// under SCHED_FIFO io_priority before the bus exists (so the transport's
// threads inherit it), starts a DriverService, then -- back under
// SCHED_OTHER -- logs the counters every stats_every_s until SIGINT /
// SIGTERM; then holds the arm to rest, closes the backend and logs the
// counters once more. A refused SCHED_FIFO or mlockall is a loud warning, or
// with require_realtime a StartupError.
void RunDriver(const bus::BusConfig& bus_config, const DriverConfig& config);

}  // namespace ddpgfd::robot_driver
