#include "learner/replay_sizes.h"

#include <atomic>

#include "common/process/signal_wait.h"
#include "common/time.h"

namespace ddpgfd::learner {

std::optional<ReplaySizes> AskReplayForSizes(bus::Bus& bus, int32_t learner_id, double timeout_s, bool* stopped) {
  // Request ids of size questions stay clear of the learner's own (>= 0).
  constexpr int64_t kSizesRequestId = -1;
  std::atomic<int32_t> obs_dim{0}, act_dim{0};
  auto publisher = bus.MakePublisher(bus::kSampleRequest);
  const bus::Subscription sub = bus.Subscribe<ddpgfd_msgs::sample_response_t>(
      bus::kSampleResponse, [&](const ddpgfd_msgs::sample_response_t& r) {
        if (r.request_id != kSizesRequestId || r.status != ddpgfd_msgs::sample_response_t::STATUS_OK) return;
        if (r.obs_dim < 1 || r.act_dim < 1) return;
        act_dim = r.act_dim;
        obs_dim = r.obs_dim;  // last: obs_dim > 0 says both are there
      });
  *stopped = false;
  const int64_t deadline = MonotonicNs() + static_cast<int64_t>(timeout_s * 1e9);
  for (int64_t seq = 0; obs_dim == 0 && MonotonicNs() < deadline; ++seq) {
    ddpgfd_msgs::sample_request_t q{};
    q.utime = NowUtime();
    q.seq = seq;
    q.learner_id = learner_id;
    q.request_id = kSizesRequestId;
    q.num_batches = 0;
    publisher.PublishBestEffort(q);  // not there yet: asked again
    for (int i = 0; i < 10 && obs_dim == 0; ++i) {
      if (TerminationSignalWithin(50)) {
        *stopped = true;
        return std::nullopt;
      }
    }
  }
  if (obs_dim == 0) return std::nullopt;
  return ReplaySizes{obs_dim.load(), act_dim.load()};
}

}  // namespace ddpgfd::learner
