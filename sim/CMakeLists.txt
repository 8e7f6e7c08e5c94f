# Tasks. The built-in "slot" task needs no MuJoCo.
ddpgfd_add_library(sim SOURCES slot_env.cc DEPS ddpgfd::common)
