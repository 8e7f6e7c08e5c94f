# DDS Security credentials for the training domain (`ddpgfd security init`, the one-host launcher).
ddpgfd_add_library(security_tools SOURCES dds_credentials.cc DEPS ddpgfd::bus ddpgfd::common)
