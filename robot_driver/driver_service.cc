#include "robot_driver/driver_service.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>
#include <utility>

#include "common/error.h"
#include "common/process/signal_wait.h"
#include "common/process/systemd_notify.h"
#include "common/rt/periodic_ticker.h"
#include "common/time.h"
#include "robot_driver/vendor_backend.h"

namespace ddpgfd::robot_driver {

namespace {

constexpr size_t kLoopStackBytes = size_t{256} * 1024;

// Refused real time: a loud warning, or with require_realtime the end.
void CheckRealtime(const rt::RealtimeReport& report, const char* what, bool require) {
  if (report.problem.empty()) return;
  if (require) throw StartupError(std::string("driver.require_realtime: ") + what + ": " + report.problem);
  spdlog::critical("NOT REAL-TIME ({}): {}. The 1 kHz loop will miss deadlines under load (SCHED_OTHER wakes up "
                   "to ~100 ms late on this host) and the watchdog will hold or fault the arm; run it as a service "
                   "with LimitRTPRIO and LimitMEMLOCK, or set driver.require_realtime=true to refuse to start.",
                   what, report.problem);
}

// Back to the ordinary scheduler: this thread only logs from now on, and a
// FIFO thread that logs could delay the I/O threads behind it. (Lowering
// one's own policy needs no privilege.)
void MakeThisThreadOrdinary() {
  sched_param param{};
  param.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
}

int64_t Load(const std::atomic<int64_t>& c) { return c.load(std::memory_order_relaxed); }

}  // namespace

DriverKeys LoadDriverKeys(const std::string& key_file) {
  DriverKeys k;
  k.driver = msgs::RoleKey(key_file, "driver");
  k.safety = msgs::RoleKey(key_file, "safety");
  k.actor = msgs::RoleKey(key_file, "actor");
  return k;
}

std::unique_ptr<RobotBackend> MakeBackend(const DriverConfig& config) {
  switch (config.backend) {
    case BackendKind::kMujocoTwin: return std::make_unique<MujocoTwin>(config.twin);
    case BackendKind::kVendor: return std::make_unique<VendorBackend>(config.vendor_address);
  }
  throw StartupError("driver.backend: unknown");
}

DriverService::DriverService(bus::Bus& bus, const DriverConfig& config, const DriverKeys& keys,
                             std::unique_ptr<RobotBackend> backend)
    : config_(config),
      // The start time: this run's session id on ROBOT_STATE.
      session_id_(NowUtime()),
      backend_(std::move(backend)),
      inbox_(keys.safety, config.safety_ids),
      publisher_(bus, keys.driver, config.id, session_id_),
      loop_(config.Watchdog(), *backend_, inbox_.mailbox(), publisher_.mailbox(), publisher_.wakeup()) {
  std::future<rt::RealtimeReport> started = loop_started_.get_future();
  const int64_t stop_timeout_ns = std::llround(config_.stop_timeout_s * 1e9);
  loop_thread_ = std::thread([this, stop_timeout_ns] {
    rt::RealtimeReport r = rt::MakeThisThreadFifo(config_.rt_priority);
    rt::PrefaultStack(kLoopStackBytes);
    loop_started_.set_value(std::move(r));
    loop_.Run(stop_, stop_timeout_ns);
  });
  loop_realtime_ = started.get();
  try {
    CheckRealtime(loop_realtime_, "1 kHz loop", config_.require_realtime);
  } catch (...) {
    Stop();
    throw;
  }
  if (backend_->has_scene()) {
    scene_ = std::make_unique<ScenePublisher>(bus, keys.driver, keys.actor, *backend_, config_.id, session_id_);
  }
  // Last: from here on commands reach the loop.
  commands_ = bus.Subscribe<ddpgfd_msgs::robot_command_t>(
      bus::kRobotCommand, [this](const ddpgfd_msgs::robot_command_t& m) {
        (void)inbox_.OnMessage(m, NowUtime(), rt::MonotonicNs());
      });
}

DriverService::~DriverService() { Stop(); }

void DriverService::Stop() {
  if (stopped_) return;
  stopped_ = true;
  stop_.store(true, std::memory_order_release);
  if (loop_thread_.joinable()) loop_thread_.join();
  stopped_at_rest_ = loop_.AtRestNow();
  commands_.reset();
  scene_.reset();
  backend_->Close();
}

std::string DriverService::DescribeCounters() const {
  const msgs::RobotBusCounters& c = inbox_.counters();
  const DriverLoopCounters& l = loop_.counters();
  std::ostringstream s;
  s << ToString(mode()) << "; commands accepted " << Load(c.accepted) << ", rejected: mac " << Load(c.mac)
    << ", source " << Load(c.source) << ", replay " << Load(c.replay) << ", old session " << Load(c.old_session)
    << ", clock skew " << Load(c.clock_skew) << ", non-finite " << Load(c.nan) << ", too many sources "
    << Load(c.too_many_sources) << "; loop: " << Load(l.ticks) << " ticks, " << Load(l.missed_ticks)
    << " missed, wake-up lateness p50 " << loop_.lateness().Quantile(0.5) << " us p99 "
    << loop_.lateness().Quantile(0.99) << " us max " << loop_.lateness().max_us() << " us, "
    << Load(l.commands_taken) << " commands taken, " << Load(l.silence_holds) << " watchdog holds, faults: "
    << Load(l.timeout_faults) << " command timeout " << Load(l.backend_faults) << " backend, "
    << Load(l.fault_resets) << " fault resets (" << Load(l.backend_reset_refusals)
    << " refused by the backend), " << Load(l.read_failures) << " ticks without a reading, "
    << (Load(l.loop_allocations) < 0 ? std::string("uncounted (no allocation counter preloaded)")
                                       : std::to_string(Load(l.loop_allocations)))
    << " allocations and " << Load(l.loop_minor_faults) << " page faults in the loop; ROBOT_STATE published " << publisher_.published() << " ("
    << publisher_.publish_errors() << " failed); "
    << (scene_ ? "SCENE_STATE published " + std::to_string(scene_->published()) + ", scene resets accepted " +
                     std::to_string(Load(scene_->request_counters().accepted)) + "; "
               : std::string())
    << backend_->Summary();
  return s.str();
}

void RunDriver(const bus::BusConfig& bus_config, const DriverConfig& config) {
  config.Validate();
  const DriverKeys keys = LoadDriverKeys(config.key_file);
  std::unique_ptr<RobotBackend> backend = MakeBackend(config);
  backend->Open();
  const std::string backend_name = backend->name();
  // After the secrets and the model are read: every page present and locked.
  CheckRealtime(rt::LockMemory(kLoopStackBytes), "mlockall", config.require_realtime);
  // Before the bus exists: its transport threads (and the publisher
  // thread) inherit this policy; the loop raises itself to rt_priority.
  CheckRealtime(rt::MakeThisThreadFifo(config.io_priority), "I/O threads", config.require_realtime);

  bus::Bus bus(bus_config);
  DriverService service(bus, config, keys, std::move(backend));
  MakeThisThreadOrdinary();
  std::string ids;
  for (const int32_t id : config.safety_ids) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
  spdlog::info("driving: backend {}, source id {}, session {}, commands from safety ids [{}], loop SCHED_FIFO {}",
               backend_name, config.id, service.session_id(), ids,
               service.loop_realtime().fifo ? std::to_string(service.loop_realtime().priority) : "refused");

  const auto every_ms = std::max<int64_t>(1, std::llround(config.stats_every_s * 1000.0));
  {
    // Ready once the loop drives; the watchdog vouches while its ticks count up.
    const ServiceNotifier notifier("driving (" + backend_name + ")",
                                   CounterAdvances([&] { return service.loop_counters().ticks.load(); }));
    while (!TerminationSignalWithin(every_ms)) spdlog::info("{}", service.DescribeCounters());
  }
  spdlog::info("stopping: holding the arm to rest");
  service.Stop();
  spdlog::info("stopped {}: {}", service.stopped_at_rest() ? "at rest" : "NOT at rest (driver.stop_timeout_s passed)",
               service.DescribeCounters());
}

}  // namespace ddpgfd::robot_driver
