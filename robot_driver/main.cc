// ddpgfd-driver: the robot driver, the only process that talks to the arm
// (robot_driver/README.md).
#include "common/bus/bus_config.h"
#include "common/process/run_service.h"
#include "robot_driver/driver_config.h"
#include "robot_driver/driver_service.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  bus::BusConfig bus_config;
  robot_driver::DriverConfig config;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  robot_driver::RegisterDriverConfig(registry, config);
  const ServiceSpec spec{"ddpgfd-driver",
                         "The robot driver: a 1 kHz loop that publishes signed ROBOT_STATE and applies ROBOT_COMMAND "
                         "from the safety gate (safety key only), with its own watchdog (no command 5 ms: hold, "
                         "20 ms: fault). Backends: the MuJoCo digital twin, or a vendor SDK's arm.",
                         [] { return "driver"; }};
  return RunService(argc, argv, spec, registry, [&] { robot_driver::RunDriver(bus_config, config); });
}
