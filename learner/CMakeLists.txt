# The DDPGfD update: pure math over nn/ and core/ (no config registry, no bus).
ddpgfd_add_library(learner SOURCES ddpgfd_update.cc DEPS ddpgfd::core ddpgfd::nn ddpgfd::common)
# The learner as a process: config keys, bus, checkpoints, weights publication.
find_package(nlohmann_json REQUIRED)
ddpgfd_add_library(learner_service SOURCES ddpgfd_config.cc learner_service.cc checkpoint.cc replay_sizes.cc
                   DEPS ddpgfd::learner ddpgfd::msgs ddpgfd::bus nlohmann_json::nlohmann_json)
# No simulator: sizes come from the replay server, the normaliser from a file.
ddpgfd_add_executable(ddpgfd-learner SOURCES main.cc DEPS ddpgfd::learner_service)
