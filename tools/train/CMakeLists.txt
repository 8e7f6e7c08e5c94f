find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(train SOURCES train_config.cc in_process_trainer.cc train_outputs.cc distributed_trainer.cc
  DEPS ddpgfd::bus ddpgfd::learner ddpgfd::actor ddpgfd::demos ddpgfd::sim ddpgfd::replay ddpgfd::nn ddpgfd::common nlohmann_json::nlohmann_json)
