ddpgfd_add_library(learner SOURCES ddpgfd_update.cc observation_normalizer.cc DEPS ddpgfd::nn ddpgfd::replay ddpgfd::common)
