# The scripted demonstrator's recorder and the conversion of recorded robot logs (the log format itself is msgs/demo_log).
ddpgfd_add_library(demos SOURCES demo_recorder.cc robot_log_demos.cc DEPS ddpgfd::msgs ddpgfd::sim ddpgfd::core ddpgfd::common)
