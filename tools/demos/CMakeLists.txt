# Demonstration logs (no simulator: the replay server reads them too) and the
# scripted demonstrator's recorder.
ddpgfd_add_library(demo_log SOURCES demo_log.cc DEPS ddpgfd::actor ddpgfd::common ddpgfd::lcmtypes)
ddpgfd_add_library(demos SOURCES demo_recorder.cc DEPS ddpgfd::demo_log ddpgfd::sim ddpgfd::actor ddpgfd::common)
