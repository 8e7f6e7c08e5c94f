# The robot tools of the ddpgfd command: an operator's clear of a gate fault,
# the robot-bus key file, the scripted demonstrator as a robot actor, and a
# joint jog through the gate.
ddpgfd_add_library(robot_tools SOURCES operator_clear.cc robot_demo.cc robot_jog.cc robot_demos.cc scene_tool.cc
                   DEPS ddpgfd::bus ddpgfd::msgs ddpgfd::sim ddpgfd::actor_service)
