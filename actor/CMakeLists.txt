ddpgfd_add_library(actor SOURCES nstep.cc episode_message.cc transition_message.cc policy_weights.cc
                   DEPS ddpgfd::learner ddpgfd::replay ddpgfd::lcmtypes ddpgfd::common)
