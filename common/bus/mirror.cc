#include "common/bus/mirror.h"

#include <algorithm>
#include <chrono>
#include <optional>

#include "common/bus/dds_security.h"
#include "common/error.h"
#include "common/time.h"

namespace ddpgfd::bus {

struct Mirror::Lane {
  std::unique_ptr<RawWriter> writer;  // LCM training URL
  int64_t last_sent_ns = 0;
  std::optional<std::vector<uint8_t>> pending;
  MirrorStats stats;
};

void MirrorConfig::Validate(const ChannelTable& table) const {
  if (!(max_rate_hz > 0.0 && max_rate_hz <= 10000.0)) {
    throw StartupError("mirror.max_rate_hz: " + std::to_string(max_rate_hz) + " is not in (0, 10000]");
  }
  if (max_message_bytes < 1 || max_message_bytes > (int64_t{1} << 30)) {
    throw StartupError("mirror.max_message_bytes: " + std::to_string(max_message_bytes) + " is not in [1, 2^30]");
  }
  for (const auto& name : channels) {
    const ChannelSpec* spec = table.Find(name);
    if (spec == nullptr) throw StartupError("mirror.channels: unknown channel '" + name + "'");
    if (spec->bus != BusKind::kDds) {
      throw StartupError("mirror.channels: " + name + " is already on LCM (" + ToString(spec->bus) + ")");
    }
  }
}

void RegisterMirrorConfig(ConfigRegistry& registry, MirrorConfig& config) {
  registry.Add("mirror.channels", &config.channels, "DDS channels to republish on LCM (default: every training topic, those the mirror role may read)");
  registry.Add("mirror.max_rate_hz", &config.max_rate_hz, "most messages per second per channel");
  registry.Add("mirror.max_message_bytes", &config.max_message_bytes, "larger messages are not republished (counted)");
}

Mirror::Mirror(Bus& bus, MirrorConfig config)
    : config_(std::move(config)),
      min_interval_ns_(static_cast<int64_t>(1e9 / config_.max_rate_hz)) {
  if (config_.channels.empty()) {
    // The DDS channels the mirror's role may read (the training topics, not
    // the benchmarks' BENCH_DDS): with DDS Security on, a subscription
    // outside the grant is refused.
    const RolePermissions& mirror = DdsRole("mirror");
    for (const auto& spec : bus.channels().specs()) {
      const bool granted = std::find(mirror.subscribe.begin(), mirror.subscribe.end(), spec.name) != mirror.subscribe.end();
      if (spec.bus == BusKind::kDds && granted) config_.channels.push_back(spec.name);
    }
  }
  config_.Validate(bus.channels());
  for (const auto& name : config_.channels) {
    ChannelSpec lcm_spec = bus.channels().Get(name);
    lcm_spec.bus = BusKind::kLcmTraining;
    lcm_spec.qos = Qos::BestEffort(lcm_spec.qos.depth);
    auto lane = std::make_unique<Lane>();
    lane->writer = bus.CreateRawWriter(lcm_spec);
    lanes_.emplace(name, std::move(lane));
  }
  // Subscribed before the flush thread exists: a refused subscription
  // (DDS Security) throws StartupError out of here with no thread to join.
  for (const auto& name : config_.channels) {
    Lane* lane = lanes_.at(name).get();
    subscriptions_.push_back(
        bus.SubscribeRaw(name, [this, lane](std::span<const uint8_t> payload) { OnMessage(*lane, payload); }));
  }
  flush_thread_ = std::thread([this] { FlushLoop(); });
}

Mirror::~Mirror() {
  subscriptions_.clear();  // no more OnMessage calls
  {
    MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (flush_thread_.joinable()) flush_thread_.join();
}

void Mirror::OnMessage(Lane& lane, std::span<const uint8_t> payload) {
  MutexLock lock(mutex_);
  lane.stats.received++;
  if (static_cast<int64_t>(payload.size()) > config_.max_message_bytes) {
    lane.stats.too_large++;
    return;
  }
  if (lane.pending) lane.stats.skipped++;
  const int64_t now = MonotonicNs();
  if (now - lane.last_sent_ns >= min_interval_ns_) {
    lane.pending.reset();
    lane.last_sent_ns = now;
    (lane.writer->Write(payload).ok() ? lane.stats.forwarded : lane.stats.errors)++;
    return;
  }
  lane.pending.emplace(payload.begin(), payload.end());
  wake_.notify_all();
}

void Mirror::FlushLoop() {
  MutexLock lock(mutex_);
  while (!stop_) {
    heartbeat_.Beat();
    // Sleep until the earliest pending message is due.
    int64_t next_due = std::numeric_limits<int64_t>::max();
    const int64_t now = MonotonicNs();
    for (auto& [name, lane] : lanes_) {
      if (!lane->pending) continue;
      const int64_t due = lane->last_sent_ns + min_interval_ns_;
      if (due <= now) {
        lane->last_sent_ns = now;
        (lane->writer->Write(*lane->pending).ok() ? lane->stats.forwarded : lane->stats.errors)++;
        lane->pending.reset();
      } else {
        next_due = std::min(next_due, due);
      }
    }
    if (next_due == std::numeric_limits<int64_t>::max()) {
      lock.WaitFor(wake_, std::chrono::milliseconds(200));  // idle: still beats
    } else {
      lock.WaitFor(wake_, std::chrono::nanoseconds(next_due - now));
    }
  }
}

MirrorStats Mirror::Stats(const std::string& channel) const {
  MutexLock lock(mutex_);
  const auto it = lanes_.find(channel);
  return it == lanes_.end() ? MirrorStats{} : it->second->stats;
}

}  // namespace ddpgfd::bus
