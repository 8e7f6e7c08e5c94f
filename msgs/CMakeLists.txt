# Every conversion between the core types and the LCM messages, and the
# demonstration log format (an LCM event log).
ddpgfd_add_library(msgs SOURCES transition_message.cc episode_message.cc sample_message.cc policy_weights.cc demo_log.cc
                   DEPS ddpgfd::core ddpgfd::lcmtypes ddpgfd::common)
