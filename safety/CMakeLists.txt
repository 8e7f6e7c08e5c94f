# The gate's pure math: limit tables and the command pipeline (no LCM, DDS or
# MuJoCo: scripts/check_layers holds it). The process comes with its issue.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
ddpgfd_add_library(safety_math SOURCES limits.cc kinematics.cc pipeline.cc DEPS ddpgfd::common Eigen3::Eigen)
