// ddpgfd-safety: the 1 kHz safety gate, the only process that commands the arm.
#include <spdlog/spdlog.h>

#include "common/bus/bus.h"
#include "common/error.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/process/systemd_notify.h"
#include "common/rt/realtime.h"
#include "safety/gate_config.h"
#include "safety/gate_service.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  bus::BusConfig bus_config;
  safety::GateConfig config;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  safety::RegisterGateConfig(registry, config);
  const ServiceSpec spec{"ddpgfd-safety",
                         "The safety gate between the robot actors and the robot driver: takes authenticated "
                         "AGENT_COMMAND (~6 Hz) and ROBOT_STATE (1 kHz), sends ROBOT_COMMAND at 1 kHz through the "
                         "limit pipeline and watchdogs (SCHED_FIFO, memory locked), and SAFETY_STATUS. A fault is "
                         "cleared only by an operator (ddpgfd safety clear). docs/SAFETY.md.",
                         [] { return "safety"; }};
  return RunService(argc, argv, spec, registry, [&] {
    safety::ValidateGateConfig(config);
    // Secrets first: the key file is read before memory is locked.
    const safety::GateKeys keys = safety::LoadGateKeys(config.key_file);
    rt::RealtimeReport realtime = rt::LockMemory();
    // The I/O threads the bus starts inherit this thread's FIFO priority.
    const rt::RealtimeReport fifo = rt::MakeThisThreadFifo(config.io_priority);
    realtime.fifo = fifo.fifo;
    realtime.priority = fifo.priority;
    if (!fifo.problem.empty()) realtime.problem += (realtime.problem.empty() ? "" : "; ") + fifo.problem;
    if (!realtime.realtime()) {
      if (config.require_realtime) throw StartupError("safety.require_realtime: " + realtime.problem);
      spdlog::critical("NOT REAL-TIME: {}. The gate runs and reports realtime=false; its timing is not "
                       "guaranteed (docs/SAFETY.md). Set safety.require_realtime=true to refuse instead.",
                       realtime.problem);
    }
    bus::Bus bus(bus_config);
    safety::GateService service(bus, config, keys, realtime);
    {
      // The watchdog vouches while the 1 kHz loop's ticks count up.
      const ServiceNotifier notifier(std::string("gating, realtime=") + (realtime.realtime() ? "true" : "false"),
                                     CounterAdvances([&] { return service.LastStatus().ticks; }));
      WaitForTerminationSignal();
    }
    const auto s = service.LastStatus();
    spdlog::info("stopping: {} ticks, {} missed; state {} fault {}; {} commands, {} states accepted; rejected: "
                 "{} mac, {} source, {} replay, {} old session, {} clock skew, {} nan, {} malformed, {} start guard",
                 s.ticks, s.missed_ticks, safety::StateName(static_cast<safety::GateState>(s.state)),
                 safety::FaultName(static_cast<safety::FaultCode>(s.fault_code)), s.commands_accepted,
                 s.states_accepted, s.rejected_mac, s.rejected_source, s.rejected_replay, s.rejected_old_session,
                 s.rejected_clock_skew, s.rejected_nan, s.rejected_malformed, s.rejected_start_guard);
  });
}
