# `ddpgfd status`: the fleet on the buses, from each process's telemetry.
find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(status_tools SOURCES fleet_view.cc status_command.cc
                   DEPS ddpgfd::bus ddpgfd::safety_math ddpgfd::common nlohmann_json::nlohmann_json)
