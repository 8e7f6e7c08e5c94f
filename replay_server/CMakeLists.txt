# The prioritized replay: pure C++/Eigen, no LCM or MuJoCo.
ddpgfd_add_library(replay SOURCES sum_tree.cc transition.cc prioritized_replay.cc DEPS ddpgfd::nn ddpgfd::common)
