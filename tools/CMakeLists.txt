add_subdirectory(demos)
add_subdirectory(security)
add_subdirectory(train)
add_subdirectory(robot)
add_subdirectory(render)
add_subdirectory(eval)
add_subdirectory(status)

ddpgfd_add_executable(ddpgfd SOURCES ddpgfd_main.cc DEPS ddpgfd::train ddpgfd::robot_tools ddpgfd::security_tools ddpgfd::eval_tools ddpgfd::status_tools)
ddpgfd_add_executable(ddpgfd-mirror SOURCES mirror_main.cc DEPS ddpgfd::bus)
# `ddpgfd train --distributed` starts these.
add_dependencies(ddpgfd ddpgfd-replay ddpgfd-learner ddpgfd-actor ddpgfd-mirror ddpgfd-driver ddpgfd-safety)

install(PROGRAMS lcm-spy DESTINATION bin RENAME ddpgfd-lcm-spy)
