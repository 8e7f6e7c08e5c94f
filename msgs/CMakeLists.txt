# Every conversion between the core types and the LCM messages, and the
# demonstration log format (an LCM event log); robot-bus authentication (HMAC-SHA256, libcrypto).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
ddpgfd_add_library(msgs SOURCES transition_message.cc episode_message.cc sample_message.cc policy_weights.cc demo_log.cc
                   robot_bus_auth.cc robot_bus_watch.cc
                   DEPS ddpgfd::core ddpgfd::lcmtypes ddpgfd::common ddpgfd::bus OpenSSL::Crypto)
