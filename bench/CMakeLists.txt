# Benchmarks: run through bench/run NAME (see docs/BENCHMARKS.md).
find_package(nlohmann_json REQUIRED)

add_executable(bench_bus bus/bus_bench.cc)
ddpgfd_target_options(bench_bus)
target_link_libraries(bench_bus PRIVATE ddpgfd::bus nlohmann_json::nlohmann_json)
