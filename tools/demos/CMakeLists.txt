# Demonstrations: recording them with the scripted demonstrators and reading
# and writing demonstration logs (LCM event logs).
ddpgfd_add_library(demos SOURCES demo_recorder.cc demo_log.cc DEPS ddpgfd::sim ddpgfd::actor ddpgfd::common ddpgfd::lcmtypes)
