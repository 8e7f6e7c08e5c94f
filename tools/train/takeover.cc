#include "tools/train/takeover.h"

#include "common/seed.h"

namespace ddpgfd::train {

Takeover::Takeover(const std::string& task, double probability, uint64_t seed)
    : probability_(probability), seed_(seed), rng_(DeriveSeed(seed, "takeover")) {
  if (probability_ > 0.0) demonstrator_ = sim::MakeDemonstrator(task);
}

void Takeover::StartEpisode(int max_steps) {
  max_steps_ = max_steps;
  at_step_ = -1;
  steps_in_part_ = 0;
  just_began_ = false;
  if (probability_ <= 0.0) return;
  // Two draws every episode, taken over or not, so that one episode's
  // decision does not shift the next one's.
  const bool take = std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < probability_;
  const int at = std::uniform_int_distribution<int>(0, max_steps - 1)(rng_);
  if (take) at_step_ = at;
}

bool Takeover::Acts(int episode_step) {
  just_began_ = at_step_ >= 0 && episode_step == at_step_;
  if (just_began_) {
    demonstrator_->Reset(DeriveSeed(seed_, "takeover-demonstrator", static_cast<uint64_t>(counts_.takeovers)));
    ++counts_.takeovers;
  }
  return at_step_ >= 0 && episode_step >= at_step_;
}

std::vector<float> Takeover::Act(const std::vector<float>& obs) {
  ++steps_in_part_;
  ++counts_.steps;
  return demonstrator_->Act(obs);
}

void Takeover::PartStored(bool as_demonstration, int64_t steps) {
  if (!as_demonstration) return;
  ++counts_.successes;
  counts_.demo_steps += steps;
}

}  // namespace ddpgfd::train
