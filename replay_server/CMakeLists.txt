# The prioritized replay: pure C++/Eigen, no LCM or MuJoCo.
ddpgfd_add_library(replay SOURCES sum_tree.cc prioritized_replay.cc rate_limiter.cc priority_snapshot.cc
                   DEPS ddpgfd::core ddpgfd::nn ddpgfd::common)
# The replay server around it: bus, persistence log, demonstrations.
ddpgfd_add_library(replay_service SOURCES replay_service.cc replay_ingest.cc replay_sampling.cc replay_stats.cc replay_log.cc
                   DEPS ddpgfd::replay ddpgfd::msgs ddpgfd::bus)
ddpgfd_add_executable(ddpgfd-replay SOURCES main.cc DEPS ddpgfd::replay_service)
