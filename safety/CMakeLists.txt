# The gate's pure math: limit tables and the command pipeline (no LCM, DDS or
# MuJoCo: scripts/check_layers holds it). The process comes with its issue.
ddpgfd_add_library(safety_math SOURCES limits.cc pipeline.cc DEPS ddpgfd::common)
