# Helpers every component uses: one library per component with a ddpgfd:: alias,
# thin executables, and one way to add a test.

set(DDPGFD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual -Wconversion -Wsign-conversion)

function(ddpgfd_target_options target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${DDPGFD_WARNINGS}>)
  if(DDPGFD_WERROR)
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
  endif()
  if(DDPGFD_NATIVE)
    # GCC 12's avx512fintrin.h trips -Wmaybe-uninitialized inside Eigen's
    # AVX-512 sqrt (a false positive in a system header, fatal under -Werror).
    target_compile_options(${target} PRIVATE -march=native -Wno-maybe-uninitialized)
  endif()
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

# ddpgfd_add_library(name SOURCES ... DEPS ...) -> target ddpgfd_<name>, alias ddpgfd::<name>
function(ddpgfd_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(ddpgfd_${name} STATIC ${ARG_SOURCES})
  add_library(ddpgfd::${name} ALIAS ddpgfd_${name})
  ddpgfd_target_options(ddpgfd_${name})
  target_link_libraries(ddpgfd_${name} PUBLIC ${ARG_DEPS})
endfunction()

# ddpgfd_add_executable(name SOURCES ... DEPS ...) -> an installed program called <name>
function(ddpgfd_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  ddpgfd_target_options(${name})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  install(TARGETS ${name} RUNTIME DESTINATION bin)
endfunction()

# ddpgfd_add_test(name SOURCES ... DEPS ... [NETNS] [TIMEOUT s] [LABELS ...])
# NETNS runs the test inside a private network namespace (tests/support/netns_run):
# loopback up, multicast routed to lo, Cyclone DDS loopback-only.
function(ddpgfd_add_test name)
  cmake_parse_arguments(ARG "NETNS" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  ddpgfd_target_options(${name})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
      DDPGFD_BINARY_DIR="${PROJECT_BINARY_DIR}" DDPGFD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(ARG_NETNS)
    add_test(NAME ${name}
             COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run $<TARGET_FILE:${name}>)
    list(APPEND ARG_LABELS netns)
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()
