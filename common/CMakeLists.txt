ddpgfd_add_library(common
  SOURCES time.cc logging.cc config/config_registry.cc process/child_process.cc
  DEPS spdlog::spdlog CLI11::CLI11 PkgConfig::TOMLPP Threads::Threads)

ddpgfd_add_library(bus
  SOURCES bus/channel_spec.cc bus/channels.cc bus/bus_config.cc bus/bus.cc
          bus/inprocess_transport.cc bus/lcm_transport.cc bus/dds_transport.cc bus/mirror.cc
  DEPS ddpgfd::common ddpgfd::lcmtypes CycloneDDS::ddsc ddpgfd_dds_envelope)
