ddpgfd_add_library(actor SOURCES nstep.cc episode_message.cc transition_message.cc policy_weights.cc
                   DEPS ddpgfd::learner ddpgfd::replay ddpgfd::lcmtypes ddpgfd::common)
# The actor as a process: a simulated environment on the bus.
ddpgfd_add_library(actor_service SOURCES actor_service.cc DEPS ddpgfd::actor ddpgfd::sim ddpgfd::bus)
ddpgfd_add_executable(ddpgfd-actor SOURCES main.cc DEPS ddpgfd::actor_service ddpgfd::tools)
