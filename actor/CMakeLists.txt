ddpgfd_add_library(actor SOURCES nstep.cc episode_message.cc DEPS ddpgfd::replay ddpgfd::lcmtypes)
