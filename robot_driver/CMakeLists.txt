# The robot driver: the pure watchdog, the backends (the MuJoCo twin, the
# vendor skeleton), the 1 kHz loop and its I/O threads; a thin main.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
ddpgfd_add_library(robot_driver
  SOURCES driver_watchdog.cc mujoco_twin.cc vendor_backend.cc driver_loop.cc command_inbox.cc state_publisher.cc scene_publisher.cc
          driver_config.cc driver_service.cc
  DEPS ddpgfd::msgs ddpgfd::bus ddpgfd::sim ddpgfd::common Eigen3::Eigen)
ddpgfd_add_executable(ddpgfd-driver SOURCES main.cc DEPS ddpgfd::robot_driver)
