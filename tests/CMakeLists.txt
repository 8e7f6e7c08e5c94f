add_executable(bus_peer support/bus_peer.cc)
ddpgfd_target_options(bus_peer)
target_link_libraries(bus_peer PRIVATE ddpgfd::bus)

# Unit tests (in-process; those that open LCM/DDS sockets run in a namespace).
ddpgfd_add_test(message_checks_test SOURCES common/message_checks_test.cc DEPS ddpgfd::lcmtypes)
ddpgfd_add_test(lcm_event_log_test SOURCES common/lcm_event_log_test.cc DEPS ddpgfd::common ddpgfd::lcmtypes)
ddpgfd_add_test(config_test SOURCES common/config_test.cc DEPS ddpgfd::bus)
ddpgfd_add_test(config_types_test SOURCES common/config_types_test.cc DEPS ddpgfd::common)
ddpgfd_add_test(logging_test SOURCES common/logging_test.cc DEPS ddpgfd::common)
ddpgfd_add_test(latest_value_test SOURCES common/latest_value_test.cc DEPS ddpgfd::common)
add_test(NAME latest_value_tsan_test COMMAND ${PROJECT_SOURCE_DIR}/tests/common/latest_value_tsan_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(latest_value_tsan_test PROPERTIES LABELS static TIMEOUT 300)
ddpgfd_add_test(channel_table_test SOURCES common/channel_table_test.cc DEPS ddpgfd::bus)
ddpgfd_add_test(bus_roundtrip_test SOURCES common/bus_roundtrip_test.cc DEPS ddpgfd::bus NETNS)
ddpgfd_add_test(bus_decode_errors_test SOURCES common/bus_decode_errors_test.cc DEPS ddpgfd::bus NETNS)
ddpgfd_add_test(mirror_test SOURCES common/mirror_test.cc DEPS ddpgfd::bus NETNS)

# Multi-process tests, each in its own network namespace.
foreach(t lcm_two_process_test dds_reliable_test dds_transient_local_test)
  ddpgfd_add_test(${t} SOURCES integration/${t}.cc DEPS ddpgfd::bus NETNS
                  TIMEOUT 400 LABELS integration)
  add_dependencies(${t} bus_peer)
endforeach()

# DDS Security: credentials, per-topic permissions, strangers refused (processes in a namespace).
ddpgfd_add_test(dds_security_test SOURCES integration/dds_security_test.cc DEPS ddpgfd::bus ddpgfd::security_tools NETNS
                TIMEOUT 300 LABELS integration)
add_dependencies(dds_security_test bus_peer ddpgfd-mirror)

# systemd's notify protocol from the manager's side: READY=1, WATCHDOG=1, STOPPING=1.
ddpgfd_add_test(systemd_notify_test SOURCES integration/systemd_notify_test.cc DEPS ddpgfd::common NETNS
                TIMEOUT 180 LABELS integration)
add_dependencies(systemd_notify_test ddpgfd-learner ddpgfd-replay)

# The distributed stack as processes: one ctest (and network namespace) per case.
find_package(nlohmann_json REQUIRED)
add_executable(stack_test integration/stack_test.cc)
ddpgfd_target_options(stack_test)
target_link_libraries(stack_test PRIVATE ddpgfd::bus nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(stack_test PRIVATE DDPGFD_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(stack_test ddpgfd ddpgfd-replay ddpgfd-learner ddpgfd-actor)
foreach(case StackLaunch.TwoActorsLearnSlot Stack.ReplayRatioStaysWithinTolerance
        Stack.ReplayKilledAndRestartedLosesNothing Stack.NeverWaitActorStartedWhileTheServerIsDownLosesNothing
        Stack.NeverWaitActorStoppedRightAfterTheServerComesUpSendsWhatItHoldsAtOnce
        Stack.LearnerKilledResumesAndVersionsNeverGoBack
        Stack.LateActorGetsTheWeightsWithinASecond Stack.MalformedMessagesAreDroppedAndCounted
        Stack.SeveralMinibatchesPerRequest StackLaunch.AnActorKilledEndsTheRunWithAnErrorNamingIt
        StackLaunch.ASilentActorEndsTheRunWithAnErrorNamingIt StackLaunch.TheEvaluatorKilledEndsTheRunWithAnErrorNamingIt)
  add_test(NAME stack_test.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run $<TARGET_FILE:stack_test> --gtest_filter=${case})
  set_tests_properties(stack_test.${case} PROPERTIES TIMEOUT 420 LABELS "integration;netns")
endforeach()

# The safety gate and the driver against the MuJoCo twin: one ctest (and
# network namespace) per case.
add_executable(safety_twin_test integration/safety_twin_test.cc)
ddpgfd_target_options(safety_twin_test)
target_link_libraries(safety_twin_test PRIVATE ddpgfd::bus ddpgfd::msgs GTest::gtest GTest::gtest_main)
target_compile_definitions(safety_twin_test PRIVATE DDPGFD_BINARY_DIR="${PROJECT_BINARY_DIR}" DDPGFD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(safety_twin_test ddpgfd ddpgfd-safety ddpgfd-driver)
foreach(case ActorKilledTheArmDeceleratesWithin302msAndRestsWithin500ms DriverStoppedTheGateFaultsWithin11ms
        GateKilledTheDriverDeceleratesWithin6msAndRestsWithin100ms GateStalledLikeABuildStallsItTurnsTheStallIntoAFault
        A40NewtonPushFaultsWithin7msAndTheFaultClearsOnlyAsTheRulesSay
        EarlyAndHostileCommandsAreDroppedAndCounted
        TheScriptedDemonstratorInsertsThePegThroughTheGate)
  # rt_attempts: a failed run during which the host itself stalled is void and runs again (up to 5).
  add_test(NAME safety_twin_test.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run ${PROJECT_SOURCE_DIR}/tests/support/rt_attempts 5
                   $<TARGET_FILE:safety_twin_test> --gtest_filter=SafetyTwin.${case})
  # Alone: their bounds are a few ms (a FIFO loop still shares two cores).
  set_tests_properties(safety_twin_test.${case} PROPERTIES TIMEOUT 600 LABELS "integration;netns;safety" RUN_SERIAL TRUE)
endforeach()

# The robot path as processes (driver twin + gate + robot actor), each case in a namespace.
add_executable(robot_path_test integration/robot_path_test.cc)
ddpgfd_target_options(robot_path_test)
target_link_libraries(robot_path_test PRIVATE ddpgfd::bus ddpgfd::msgs ddpgfd::sim nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(robot_path_test PRIVATE DDPGFD_BINARY_DIR="${PROJECT_BINARY_DIR}" DDPGFD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(robot_path_test ddpgfd ddpgfd-safety ddpgfd-driver ddpgfd-actor ddpgfd-replay ddpgfd-learner)
foreach(case SimTrainedPolicyInsertsThroughGateAndTwin RobotActorKilledTheArmRestsAndARestartResumes
        LearnerAndReplayKilledTheRobotActsOnAndEveryTransitionArrivesOnce
        TrainRobotRunsTheStackForItsMinutesAndStopsTheGateThenTheDriverLast)
  add_test(NAME robot_path_test.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run ${PROJECT_SOURCE_DIR}/tests/support/rt_attempts 3
                   $<TARGET_FILE:robot_path_test> --gtest_filter=RobotPath.${case})
  # Alone: real-time loops on two cores.
  set_tests_properties(robot_path_test.${case} PROPERTIES TIMEOUT 780 LABELS "integration;netns;safety" RUN_SERIAL TRUE)
endforeach()

# Every channel of the channel table decodes in Java as lcm-spy finds types
# (by fingerprint on the class path) with the project's types jar.
add_executable(channel_message_bytes tools/channel_message_bytes.cc)
ddpgfd_target_options(channel_message_bytes)
target_link_libraries(channel_message_bytes PRIVATE ddpgfd::bus)
add_test(NAME lcm_spy_types_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/tools/lcm_spy_types_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(lcm_spy_types_test PROPERTIES LABELS safety TIMEOUT 120)

# Start-up failures of every main: exit 2 and a line naming the cause.
add_test(NAME full_disk_test COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run
         ${PROJECT_SOURCE_DIR}/tests/integration/full_disk_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(full_disk_test PROPERTIES TIMEOUT 300 LABELS "integration;netns")
add_test(NAME log_bounded_test COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run
         ${PROJECT_SOURCE_DIR}/tests/integration/log_bounded_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(log_bounded_test PROPERTIES TIMEOUT 300 LABELS "integration;netns")
add_test(NAME exit_codes_test COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/exit_codes_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(exit_codes_test PROPERTIES TIMEOUT 300 LABELS integration)

# Three hosts (a learning host, two actor hosts with two actors each), namespaces joined by
# veth pairs on a bridge, every process from its installed unit's command line; one actor
# host cut off and back: the others never wait, every batch stored exactly once.
add_test(NAME three_host_test COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/three_host_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(three_host_test PROPERTIES TIMEOUT 400 LABELS "integration;netns;deploy" SKIP_RETURN_CODE 77)

# Learning core.
ddpgfd_add_test(mlp_test SOURCES nn/mlp_test.cc DEPS ddpgfd::nn)
ddpgfd_add_test(isa_kernels_test SOURCES nn/isa_kernels_test.cc DEPS ddpgfd::nn LABELS nn)
ddpgfd_add_test(compute_thread_tuner_test SOURCES nn/compute_thread_tuner_test.cc DEPS ddpgfd::nn LABELS nn)
# A portable build's binaries hold AVX / SSE4 only in the wider levels' kernels.
if(NOT DDPGFD_NATIVE)
  add_test(NAME isa_isolation_test COMMAND ${PROJECT_SOURCE_DIR}/tests/nn/isa_isolation_test.sh
           $<TARGET_FILE:ddpgfd> $<TARGET_FILE:ddpgfd-learner> $<TARGET_FILE:isa_kernels_test>)
  set_tests_properties(isa_isolation_test PROPERTIES LABELS nn TIMEOUT 120)
endif()
ddpgfd_add_test(prioritized_replay_test SOURCES replay/prioritized_replay_test.cc DEPS ddpgfd::replay)
ddpgfd_add_test(actor_service_test SOURCES actor/actor_service_test.cc DEPS ddpgfd::actor_service LABELS sim)
ddpgfd_add_test(reset_velocity_test SOURCES actor/reset_velocity_test.cc DEPS ddpgfd::actor_service LABELS unit)
ddpgfd_add_test(rate_limiter_test SOURCES replay/rate_limiter_test.cc DEPS ddpgfd::replay)
ddpgfd_add_test(replay_persistence_test SOURCES replay/replay_persistence_test.cc DEPS ddpgfd::replay_service)
ddpgfd_add_test(durable_acks_test SOURCES replay/durable_acks_test.cc DEPS ddpgfd::replay_service ddpgfd::msgs)
ddpgfd_add_test(same_data_test SOURCES replay/same_data_test.cc DEPS ddpgfd::replay ddpgfd::msgs)
ddpgfd_add_test(replay_service_test SOURCES replay/replay_service_test.cc DEPS ddpgfd::replay_service ddpgfd::learner_service)
ddpgfd_add_test(nstep_test SOURCES core/nstep_test.cc DEPS ddpgfd::core)
ddpgfd_add_test(action_noise_test SOURCES core/action_noise_test.cc DEPS ddpgfd::core)
ddpgfd_add_test(policy_weights_test SOURCES msgs/policy_weights_test.cc DEPS ddpgfd::msgs)
ddpgfd_add_test(transition_message_test SOURCES msgs/transition_message_test.cc DEPS ddpgfd::msgs)
ddpgfd_add_test(robot_bus_auth_test SOURCES msgs/robot_bus_auth_test.cc DEPS ddpgfd::msgs)
ddpgfd_add_test(robot_bus_messages_test SOURCES msgs/robot_bus_messages_test.cc DEPS ddpgfd::msgs)
ddpgfd_add_test(ddpgfd_update_test SOURCES learner/ddpgfd_update_test.cc DEPS ddpgfd::learner)
ddpgfd_add_test(learner_checkpoint_test SOURCES learner/checkpoint_test.cc DEPS ddpgfd::learner_service)
# Under the interposed allocation counter (glibc has no malloc hooks).
ddpgfd_add_test(update_allocations_test SOURCES learner/update_allocations_test.cc DEPS ddpgfd::learner ddpgfd::common)
set_tests_properties(update_allocations_test PROPERTIES ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:ddpgfd_malloc_counter>")
add_dependencies(update_allocations_test ddpgfd_malloc_counter)
ddpgfd_add_test(learns_slot_test SOURCES train/learns_slot_test.cc DEPS ddpgfd::train TIMEOUT 300 LABELS learning)
ddpgfd_add_test(task_defaults_test SOURCES train/task_defaults_test.cc DEPS ddpgfd::train LABELS train)
ddpgfd_add_test(takeover_test SOURCES train/takeover_test.cc DEPS ddpgfd::train LABELS train)

ddpgfd_add_test(safety_pipeline_test SOURCES safety/pipeline_test.cc DEPS ddpgfd::safety_math LABELS safety)
ddpgfd_add_test(safety_kinematics_test SOURCES safety/kinematics_test.cc DEPS ddpgfd::safety_math ddpgfd::sim LABELS safety)

# Robot driver: the watchdog (pure), the MuJoCo twin with an injected clock,
# the loop tick by tick (its no-allocation check under the allocation
# counter), and the I/O ends in-process.
ddpgfd_add_test(driver_watchdog_test SOURCES robot_driver/driver_watchdog_test.cc DEPS ddpgfd::robot_driver LABELS robot_driver)
ddpgfd_add_test(mujoco_twin_test SOURCES robot_driver/mujoco_twin_test.cc DEPS ddpgfd::robot_driver LABELS robot_driver sim)
ddpgfd_add_test(driver_loop_test SOURCES robot_driver/driver_loop_test.cc DEPS ddpgfd::robot_driver LABELS robot_driver)
set_tests_properties(driver_loop_test PROPERTIES ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:ddpgfd_malloc_counter>")
add_dependencies(driver_loop_test ddpgfd_malloc_counter)
ddpgfd_add_test(driver_io_test SOURCES robot_driver/driver_io_test.cc DEPS ddpgfd::robot_driver LABELS robot_driver)
ddpgfd_add_test(driver_service_test SOURCES robot_driver/driver_service_test.cc DEPS ddpgfd::robot_driver LABELS robot_driver)
# End robot driver.
ddpgfd_add_test(gate_supervisor_test SOURCES safety/gate_supervisor_test.cc DEPS ddpgfd::safety_math LABELS safety)
ddpgfd_add_test(gate_loop_test SOURCES safety/gate_loop_test.cc DEPS ddpgfd::safety LABELS safety)
ddpgfd_add_test(state_since_clock_test SOURCES safety/state_since_clock_test.cc DEPS ddpgfd::safety_math LABELS safety)
# Under the interposed allocation counter (glibc has no malloc hooks).
ddpgfd_add_test(gate_loop_allocations_test SOURCES safety/gate_loop_allocations_test.cc DEPS ddpgfd::safety LABELS safety)
set_tests_properties(gate_loop_allocations_test PROPERTIES ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:ddpgfd_malloc_counter>")
add_dependencies(gate_loop_allocations_test ddpgfd_malloc_counter)

ddpgfd_add_test(insertion_env_test SOURCES sim/insertion_env_test.cc DEPS ddpgfd::sim LABELS sim TIMEOUT 300)
ddpgfd_add_test(rewards_test SOURCES sim/rewards_test.cc DEPS ddpgfd::sim LABELS sim TIMEOUT 300)
ddpgfd_add_test(demo_log_test SOURCES msgs/demo_log_test.cc DEPS ddpgfd::demos LABELS sim)
ddpgfd_add_test(robot_log_demos_test SOURCES tools/robot_log_demos_test.cc DEPS ddpgfd::demos LABELS sim)
ddpgfd_add_test(scene_tool_test SOURCES tools/scene_tool_test.cc DEPS ddpgfd::robot_tools)

# The architecture: the folder layering table (scripts/check_layers) holds for
# the tree, the checker fails on planted forbidden includes, and the replay
# server and learner link no simulator.
add_test(NAME check_layers COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_layers --root ${PROJECT_SOURCE_DIR})
add_test(NAME check_layers_test COMMAND ${PROJECT_SOURCE_DIR}/tests/layers/check_layers_test.sh ${PROJECT_SOURCE_DIR})
add_test(NAME services_link_no_simulator_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/layers/services_link_no_simulator_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(check_layers check_layers_test services_link_no_simulator_test PROPERTIES LABELS layers TIMEOUT 60)

# Static checks over the built tree (they read compile_commands.json and the
# generated headers). Serial: clang-tidy keeps both cores busy for minutes.
add_test(NAME thread_safety_annotations_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/layers/thread_safety_annotations_test.sh ${PROJECT_SOURCE_DIR})
add_test(NAME check_thread_safety COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_thread_safety ${PROJECT_BINARY_DIR})
add_test(NAME check_tidy COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_tidy ${PROJECT_BINARY_DIR})
set_tests_properties(thread_safety_annotations_test PROPERTIES LABELS static TIMEOUT 120)
set_tests_properties(check_thread_safety check_tidy PROPERTIES LABELS static TIMEOUT 1500 RUN_SERIAL TRUE)

# deploy/: the systemd units (systemd-analyze verify and security, what each unit must say),
# deploy/install into scratch roots (each role's tree, modes and owners, run twice it changes
# nothing, edited configs kept, --uninstall / --purge), and the installed configs taken by the
# real programs from the units' own command lines. Never touches this host's system.
foreach(case units install configs)
  add_test(NAME deploy_${case}_test
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/deploy/deploy_test.py ${case}
                   --build ${PROJECT_BINARY_DIR})
  set_tests_properties(deploy_${case}_test PROPERTIES LABELS deploy TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
# The installed stack (deploy/install as on a real host, in overlays of /etc, /var/lib and
# /usr/local in a mount and network namespace) runs from the units' own command lines as the
# ddpgfd user, serves, stops cleanly; under strace its syscalls stay inside the units' filters.
add_test(NAME deploy_units_run_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/units_run_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_units_run_test PROPERTIES LABELS "deploy;netns" TIMEOUT 300 SKIP_RETURN_CODE 77)

# See what was learned: `ddpgfd eval` (the peg policy, a policy that never
# moves, a trainer's own final evaluation repeated, bad input) and `ddpgfd
# render` (frames, GIF, no GL context) as the built binary; `ddpgfd eval
# --robot` through the gate and the twin in a network namespace.
find_package(PNG REQUIRED)
find_package(GIF REQUIRED)
ddpgfd_add_test(eval_render_test SOURCES tools/eval_render_test.cc
                DEPS ddpgfd::sim ddpgfd::core ddpgfd::nn ddpgfd::common PNG::PNG GIF::GIF nlohmann_json::nlohmann_json
                LABELS sim TIMEOUT 180)
add_dependencies(eval_render_test ddpgfd)
add_test(NAME eval_robot_test COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run
         ${PROJECT_SOURCE_DIR}/tests/tools/eval_robot_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(eval_robot_test PROPERTIES TIMEOUT 240 LABELS "integration;netns;safety" RUN_SERIAL TRUE
                     SKIP_RETURN_CODE 77)

# `ddpgfd status`: the fleet model (rates, silence, restarts, hostile text) and the live view
# against a running stack in a pseudo-terminal.
ddpgfd_add_test(fleet_view_test SOURCES tools/fleet_view_test.cc DEPS ddpgfd::status_tools)
add_test(NAME status_live_test COMMAND ${PROJECT_SOURCE_DIR}/tests/support/netns_run
         ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/tools/status_live_test.py ${PROJECT_BINARY_DIR})
set_tests_properties(status_live_test PROPERTIES TIMEOUT 300 LABELS "integration;netns")

# bench/run paper's aggregator and runner on hand-made runs and a fake ddpgfd (no C++ build).
add_test(NAME paper_aggregate_test COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/bench/paper_aggregate_test.py)
set_tests_properties(paper_aggregate_test PROPERTIES LABELS bench TIMEOUT 60)
add_test(NAME scaling_plot_test COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/bench/scaling_plot_test.py)
set_tests_properties(scaling_plot_test PROPERTIES LABELS bench TIMEOUT 60)
