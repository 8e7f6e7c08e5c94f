#include "replay_server/rate_limiter.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace ddpgfd::replay {

void RateLimiterConfig::Validate() const {
  if (!(replay_ratio >= 0.0 && replay_ratio <= 1e6)) throw StartupError("rate_limiter.replay_ratio: must be in [0, 1e6]");
  if (min_size < 1) throw StartupError("rate_limiter.min_size: must be >= 1");
  if (!(tolerance > 0.0 && tolerance < 1.0)) throw StartupError("rate_limiter.tolerance: must be in (0, 1)");
}

double RateLimiter::Slack() const {
  const double effective = static_cast<double>(std::max<int64_t>(0, inserted_ - config_.min_size));
  const double r = config_.replay_ratio;
  return std::max(0.0, r * static_cast<double>(largest_insert_) / 2.0 - r * config_.tolerance * effective) + 1.0;
}

bool RateLimiter::CanInsert(int64_t n) const {
  if (config_.replay_ratio == 0.0 || inserted_ + n <= config_.min_size) return true;
  // After the insert, the ratio may not fall under the band's floor (beyond the slack).
  const double effective = static_cast<double>(inserted_ + n - config_.min_size);
  return static_cast<double>(samples_) >= config_.replay_ratio * (1.0 - config_.tolerance) * effective - Slack();
}

bool RateLimiter::CanSample() const {
  if (inserted_ < config_.min_size) return false;
  if (config_.replay_ratio == 0.0) return true;
  const double effective = static_cast<double>(inserted_ - config_.min_size);
  return static_cast<double>(samples_ + 1) <= config_.replay_ratio * (1.0 + config_.tolerance) * effective + Slack();
}

void RateLimiter::Inserted(int64_t n) {
  inserted_ += n;
  largest_insert_ = std::max(largest_insert_, n);
}

void RateLimiter::Restore(int64_t inserted) {
  inserted_ = inserted;
  samples_ = static_cast<int64_t>(std::llround(config_.replay_ratio * static_cast<double>(std::max<int64_t>(0, inserted - config_.min_size))));
}

double RateLimiter::ratio() const {
  if (inserted_ <= config_.min_size) return 0.0;
  return static_cast<double>(samples_) / static_cast<double>(inserted_ - config_.min_size);
}

}  // namespace ddpgfd::replay
