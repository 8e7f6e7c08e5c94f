# Tasks: the built-in "slot" (no MuJoCo) and the MuJoCo insertion tasks, whose
# MJCF files (models/) are read at run time and installed.
find_package(mujoco REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
ddpgfd_add_library(sim SOURCES environment.cc slot_env.cc mujoco_model.cc insertion_task.cc insertion_env.cc
                   inverse_kinematics.cc trajectory_follower.cc insertion_demonstrator.cc observation_samples.cc
                   DEPS ddpgfd::common mujoco::mujoco Eigen3::Eigen)
target_compile_definitions(ddpgfd_sim PRIVATE DDPGFD_SOURCE_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")
install(DIRECTORY models/ DESTINATION share/ddpgfd/models FILES_MATCHING PATTERN "*.xml")
