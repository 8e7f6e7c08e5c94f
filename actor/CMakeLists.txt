# The actor as a process: a simulated environment, or the robot through the safety gate, on the bus.
find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(actor_service SOURCES actor_service.cc robot_environment.cc
                   DEPS ddpgfd::msgs ddpgfd::core ddpgfd::sim ddpgfd::bus nlohmann_json::nlohmann_json)
ddpgfd_add_executable(ddpgfd-actor SOURCES main.cc DEPS ddpgfd::actor_service)
