// ReplayService, sampling thread: sample requests answered in order, each
// minibatch sampled (and counted by the rate limiter) on its own.
#include <spdlog/spdlog.h>

#include <random>

#include "common/seed.h"
#include "common/time.h"
#include "msgs/sample_message.h"
#include "replay_server/replay_service.h"

namespace ddpgfd::replay {

namespace {

bool ValidRequest(const ddpgfd_msgs::sample_request_t& r) {
  if (r.num_batches == 0) return true;  // a question about the sizes
  return r.batch_size >= 1 && r.num_batches >= 1 && r.num_batches <= 64 &&
         static_cast<int64_t>(r.batch_size) * r.num_batches <= 65536 && r.beta >= 0.0f && r.beta <= 1.0f;
}

}  // namespace

void ReplayService::SampleLoop() {
  std::mt19937_64 rng(DeriveSeed(static_cast<uint64_t>(config_.seed), "replay-sampler"));
  ReplaySample sample;
  Transition scratch;
  MutexLock lock(mutex_);
  while (true) {
    while (!stop_ && pending_requests_.empty()) {
      sample_heartbeat_.Beat();
      lock.WaitFor(sample_wake_, kIdleBeat);
    }
    sample_heartbeat_.Beat();
    if (stop_) return;
    const ddpgfd_msgs::sample_request_t request = pending_requests_.front();
    ddpgfd_msgs::sample_response_t response{};
    response.request_id = request.request_id;
    response.status = ddpgfd_msgs::sample_response_t::STATUS_OK;
    if (!ValidRequest(request)) {
      response.status = ddpgfd_msgs::sample_response_t::STATUS_BAD_REQUEST;
      counters_.bad_requests++;
    } else if (request.num_batches > 0) {
      bool ok = true;
      response.items.reserve(static_cast<size_t>(request.batch_size) * static_cast<size_t>(request.num_batches));
      for (int32_t k = 0; k < request.num_batches && ok; ++k) {
        if (!request.demos_only) {
          samples_blocked_ = !limiter_.CanSample();
          while (!stop_ && !limiter_.CanSample()) {
            sample_heartbeat_.Beat();  // held back by the rate limiter: alive
            lock.WaitFor(sample_wake_, kIdleBeat);
          }
          samples_blocked_ = false;
          if (stop_) return;
        }
        lock.Unlock();
        ok = replay_->Sample(request.batch_size, request.beta, rng, sample, request.demos_only);
        if (ok) msgs::AppendSampleItems(sample, response, scratch);
        lock.Lock();
        if (!ok) break;
        if (!request.demos_only) limiter_.Sampled();
        if (inserts_blocked_) ingest_wake_.notify_one();  // inserts may go on
        const int64_t now = NowUtime();
        for (const auto& key : sample.keys) {
          const auto i = static_cast<size_t>(key.slot);
          if (i < sampled_once_.size() && !sampled_once_[i]) {
            sampled_once_[i] = 1;
            if (first_sample_latency_ms_.size() < 100'000) {
              first_sample_latency_ms_.push_back(static_cast<float>(now - sent_utime_[i]) * 1e-3f);
            }
          }
        }
      }
      // Not enough data can only be the first minibatch (the replay never shrinks).
      if (!ok) {
        response.status = ddpgfd_msgs::sample_response_t::STATUS_NOT_ENOUGH_DATA;
        response.items.clear();
      }
    }
    pending_requests_.pop_front();
    lock.Unlock();
    response.num_items = static_cast<int32_t>(response.items.size());
    response.replay_size = replay_->size();
    response.num_demos = replay_->num_demos();
    response.obs_dim = config_.obs_dim;
    response.act_dim = config_.act_dim;
    response.utime = NowUtime();
    response.seq = response_seq_++;
    if (Status s = response_pub_->Publish(response); !s.ok()) spdlog::warn("sample response: {}", s.message());
    lock.Lock();
    counters_.responses++;
  }
}

}  // namespace ddpgfd::replay
