#include "replay_server/rate_limiter.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace ddpgfd::replay {

void RateLimiterConfig::Validate() const {
  if (!(replay_ratio >= 0.0 && replay_ratio <= 1e6)) {
    throw StartupError("rate_limiter.replay_ratio: must be in [0, 1e6]");
  }
  if (min_size < 1) throw StartupError("rate_limiter.min_size: must be >= 1");
  if (!(tolerance > 0.0 && tolerance < 1.0)) throw StartupError("rate_limiter.tolerance: must be in (0, 1)");
}

double RateLimiter::Error() const {
  // e = U - r E: samples served beyond the ratio's share of the transitions.
  return static_cast<double>(samples_) - config_.replay_ratio * static_cast<double>(inserted_ - config_.min_size);
}

double RateLimiter::Ceiling() const {
  // C = min(r m / 2, r tol E): half the largest insert ahead, and never past the band.
  const double r = config_.replay_ratio;
  return std::min(r * static_cast<double>(largest_insert_) / 2.0,
                  r * config_.tolerance * static_cast<double>(inserted_ - config_.min_size));
}

bool RateLimiter::CanInsert(int64_t n) const {
  // Until min_size no one samples, so nothing may hold the actors.
  if (config_.replay_ratio == 0.0 || inserted_ < config_.min_size) return true;
  // e >= r n / 2: the insert leaves e at -r n / 2, as far under 0 as it was over.
  return !CanSample() || Error() >= config_.replay_ratio * static_cast<double>(n) / 2.0;
}

bool RateLimiter::CanSample() const {
  if (inserted_ < config_.min_size) return false;
  if (config_.replay_ratio == 0.0) return true;
  return Error() <= Ceiling();
}

void RateLimiter::Inserted(int64_t n) {
  inserted_ += n;
  largest_insert_ = std::max(largest_insert_, n);
}

void RateLimiter::Restore(int64_t inserted) {
  inserted_ = inserted;
  samples_ = static_cast<int64_t>(
      std::llround(config_.replay_ratio * static_cast<double>(std::max<int64_t>(0, inserted - config_.min_size))));
}

double RateLimiter::ratio() const {
  if (inserted_ <= config_.min_size) return 0.0;
  return static_cast<double>(samples_) / static_cast<double>(inserted_ - config_.min_size);
}

}  // namespace ddpgfd::replay
