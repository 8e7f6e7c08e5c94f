# `ddpgfd eval`: a policy file's noise-free episodes in simulation (the
# trainers' own evaluation loop) or, with --robot, the robot path's evaluator
# (ddpgfd-actor --env robot --eval true) through the safety gate.
find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(eval_tools SOURCES policy_eval.cc robot_eval.cc eval_commands.cc
                   DEPS ddpgfd::render_tools ddpgfd::train ddpgfd::bus ddpgfd::sim ddpgfd::core ddpgfd::common nlohmann_json::nlohmann_json)
