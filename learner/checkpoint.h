#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "learner/ddpgfd_update.h"
#include "core/observation_normalizer.h"

namespace ddpgfd::learner {

// What a learner needs to resume besides its networks.
struct CheckpointCounters {
  int64_t updates = 0;          // learner steps (pre-training included)
  int64_t policy_version = -1;  // last weights version published
  bool pretrained = false;      // demonstration pre-training finished
};

// Checkpoints in one directory: DIR/checkpoint-<updates>.nn (the networks,
// targets, both optimisers and the normaliser, nn/param_file format) and
// DIR/latest.json naming it with the counters. Each file is written to .tmp
// and renamed, latest.json last, so a crash at any point leaves the previous
// checkpoint whole; older .nn files are removed after.
void SaveCheckpoint(const std::string& dir, const DdpgfdLearner& learner, const core::ObservationNormalizer& normalizer,
                    const CheckpointCounters& counters);

// nullopt when DIR holds no checkpoint. Otherwise loads it into `learner`
// (whose shapes must match) and `normalizer`; throws StartupError naming the
// file and what is wrong.
std::optional<CheckpointCounters> LoadCheckpoint(const std::string& dir, DdpgfdLearner& learner,
                                                 core::ObservationNormalizer& normalizer);

// Weight versions never go back, even past a kill -9 between checkpoints:
// versions are reserved in blocks in DIR/versions (written before use).
class VersionReservation {
 public:
  static constexpr int64_t kMaxVersion = int64_t{1} << 62;  // 1e9 publications a second for 146 years
  explicit VersionReservation(const std::string& dir);  // reads the reserved floor
  // The next version (> every version handed out before, in any run).
  int64_t Next();

 private:
  std::string path_;
  int64_t next_ = 0;
  int64_t reserved_ = 0;  // versions < reserved_ may be handed out
};

}  // namespace ddpgfd::learner
