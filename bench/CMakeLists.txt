# Benchmarks: run through bench/run NAME (see docs/BENCHMARKS.md).
find_package(nlohmann_json REQUIRED)

add_executable(bench_bus bus/bus_bench.cc)
ddpgfd_target_options(bench_bus)
target_link_libraries(bench_bus PRIVATE ddpgfd::bus nlohmann_json::nlohmann_json)

find_package(benchmark REQUIRED)

add_executable(bench_learner learner/learner_bench.cc)
ddpgfd_target_options(bench_learner)
target_link_libraries(bench_learner PRIVATE ddpgfd::learner ddpgfd::replay benchmark::benchmark CLI11::CLI11
                      nlohmann_json::nlohmann_json)

add_executable(bench_replay replay/replay_bench.cc)
ddpgfd_target_options(bench_replay)
target_link_libraries(bench_replay PRIVATE ddpgfd::replay benchmark::benchmark CLI11::CLI11
                      nlohmann_json::nlohmann_json)

add_executable(bench_sim sim/sim_bench.cc)
ddpgfd_target_options(bench_sim)
target_link_libraries(bench_sim PRIVATE ddpgfd::sim benchmark::benchmark CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(bench_stack stack/stack_bench.cc)
ddpgfd_target_options(bench_stack)
target_link_libraries(bench_stack PRIVATE ddpgfd::bus ddpgfd::learner ddpgfd::replay ddpgfd::sim ddpgfd::train ddpgfd::security_tools CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(bench_stack ddpgfd ddpgfd-replay ddpgfd-learner ddpgfd-actor)

add_executable(bench_safety safety/safety_bench.cc)
ddpgfd_target_options(bench_safety)
target_link_libraries(bench_safety PRIVATE ddpgfd::bus ddpgfd::msgs ddpgfd::train CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(bench_safety ddpgfd ddpgfd-safety ddpgfd-driver ddpgfd-replay ddpgfd-learner ddpgfd-actor ddpgfd_malloc_counter)
