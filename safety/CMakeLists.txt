# The safety gate: its pure math (limit tables, the command pipeline, the
# supervisor's states and watchdogs: no LCM, DDS or MuJoCo, scripts/check_layers
# holds it), the loop and its service, and the ddpgfd-safety process.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
ddpgfd_add_library(safety_math SOURCES limits.cc kinematics.cc pipeline.cc gate_supervisor.cc
                   DEPS ddpgfd::common Eigen3::Eigen)
ddpgfd_add_library(safety SOURCES gate_config.cc gate_loop.cc gate_service.cc
                   DEPS ddpgfd::safety_math ddpgfd::bus ddpgfd::msgs)
ddpgfd_add_executable(ddpgfd-safety SOURCES main.cc DEPS ddpgfd::safety)
