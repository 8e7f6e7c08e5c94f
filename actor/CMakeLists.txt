# The actor as a process: a simulated environment on the bus.
ddpgfd_add_library(actor_service SOURCES actor_service.cc DEPS ddpgfd::msgs ddpgfd::core ddpgfd::sim ddpgfd::bus)
ddpgfd_add_executable(ddpgfd-actor SOURCES main.cc DEPS ddpgfd::actor_service)
