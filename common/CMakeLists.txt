ddpgfd_add_library(common
  SOURCES time.cc logging.cc atomic_file.cc config/config_registry.cc config/config_checks.cc process/child_process.cc process/signal_wait.cc
          process/run_service.cc process/systemd_notify.cc process/process_identity.cc lcm_event_log.cc rt/realtime.cc rt/periodic_ticker.cc rt/latency_histogram.cc rt/wakeup.cc
  DEPS spdlog::spdlog CLI11::CLI11 PkgConfig::TOMLPP PkgConfig::SYSTEMD Threads::Threads ${CMAKE_DL_LIBS})

ddpgfd_add_library(bus
  SOURCES bus/channel_spec.cc bus/channels.cc bus/bus_config.cc bus/dds_security.cc bus/bus.cc
          bus/inprocess_transport.cc bus/lcm_transport.cc bus/dds_transport.cc bus/mirror.cc
  DEPS ddpgfd::common ddpgfd::lcmtypes CycloneDDS::ddsc)
# The envelope's C code is compiled once, here; only dds_transport.cc uses it.
target_link_libraries(ddpgfd_bus PRIVATE ddpgfd_dds_envelope)
set_property(SOURCE bus/dds_security.cc APPEND PROPERTY COMPILE_DEFINITIONS
             DDPGFD_DDS_SECURITY_PLUGIN_DIR="${DDPGFD_DDS_SECURITY_PLUGIN_DIR}")

# The allocation counter for the real-time loops' no-allocation checks
# (LD_PRELOAD; common/rt/realtime.h). Shared, and linked into nothing.
add_library(ddpgfd_malloc_counter SHARED rt/malloc_counter.cc)
target_compile_options(ddpgfd_malloc_counter PRIVATE -fno-builtin)
target_link_libraries(ddpgfd_malloc_counter PRIVATE ${CMAKE_DL_LIBS})
