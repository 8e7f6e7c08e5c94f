# The scripted demonstrator's recorder (the log format itself is msgs/demo_log).
ddpgfd_add_library(demos SOURCES demo_recorder.cc DEPS ddpgfd::msgs ddpgfd::sim ddpgfd::core ddpgfd::common)
