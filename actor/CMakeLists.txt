ddpgfd_add_library(actor SOURCES nstep.cc DEPS ddpgfd::replay)
