ddpgfd_add_library(learner SOURCES ddpgfd_update.cc observation_normalizer.cc DEPS ddpgfd::nn ddpgfd::replay ddpgfd::common)
# The learner as a process: bus, checkpoints, weights publication.
find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(learner_service SOURCES learner_service.cc checkpoint.cc
                   DEPS ddpgfd::learner ddpgfd::actor ddpgfd::bus nlohmann_json::nlohmann_json)
ddpgfd_add_executable(ddpgfd-learner SOURCES main.cc DEPS ddpgfd::learner_service ddpgfd::sim ddpgfd::tools)
