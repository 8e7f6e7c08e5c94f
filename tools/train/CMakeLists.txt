find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(train SOURCES train_config.cc task_defaults.cc task_normalizer.cc in_process_trainer.cc takeover.cc train_outputs.cc distributed_trainer.cc
  DEPS ddpgfd::bus ddpgfd::learner_service ddpgfd::robot_tools ddpgfd::security_tools ddpgfd::msgs ddpgfd::core ddpgfd::demos ddpgfd::sim ddpgfd::replay ddpgfd::nn ddpgfd::common nlohmann_json::nlohmann_json)
