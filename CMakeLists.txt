cmake_minimum_required(VERSION 3.25)
project(ddpgfd VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the learner's speed is the product.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DDPGFD_NATIVE "Tune for this machine's CPU (-march=native)" OFF)
option(DDPGFD_WERROR "Treat warnings as errors" ON)
option(DDPGFD_BUILD_TESTS "Build the tests" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Eigen's products take their blocking buffers (kc x mc and kc x nc floats,
# up to 256 KB each for 256-wide layers) from the stack below this size and
# from the heap above it: 512 KB keeps the learner's update at 256 x 256 free
# of allocations (update_allocations_test). Every translation unit must agree.
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=524288)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DdpgfdHelpers)

find_package(Threads REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_package(CycloneDDS REQUIRED)
# Cyclone's DDS Security plugins (loaded by path at run time; Debian puts
# them in a private directory of libddsc0debian).
find_file(DDPGFD_DDS_SECURITY_AUTH libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
          NO_DEFAULT_PATH)
if(NOT DDPGFD_DDS_SECURITY_AUTH)
  message(FATAL_ERROR "Cyclone DDS Security plugins not found (Debian: libddsc0debian ships libdds_security_auth.so)")
endif()
get_filename_component(DDPGFD_DDS_SECURITY_PLUGIN_DIR "${DDPGFD_DDS_SECURITY_AUTH}" DIRECTORY)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
# sd_notify: readiness and watchdog under systemd units (deploy/systemd)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(Java COMPONENTS Development)
find_program(LCM_GEN lcm-gen REQUIRED)
find_library(LCM_LIBRARY lcm REQUIRED)

if(DDPGFD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(lcmtypes)
add_subdirectory(common)
add_subdirectory(nn)
add_subdirectory(core)
add_subdirectory(msgs)
add_subdirectory(sim)
add_subdirectory(replay_server)
add_subdirectory(learner)
add_subdirectory(actor)
add_subdirectory(safety)
add_subdirectory(robot_driver)
add_subdirectory(tools)
add_subdirectory(bench)
if(DDPGFD_BUILD_TESTS)
  add_subdirectory(tests)
endif()
