#pragma once

#include <spdlog/spdlog.h>

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "common/bus/bus_config.h"
#include "common/bus/channel_stats.h"
#include "common/bus/channels.h"
#include "common/bus/transport.h"
#include "lcmtypes/message_checks.h"

namespace ddpgfd::bus {

using Subscription = std::unique_ptr<RawSubscription>;

template <typename T>
class Publisher;

// The process's view of both buses: typed publishers and subscribers for the
// channels of the table, over LCM, Cyclone DDS or in-process as configured.
// Every received payload is checked (lcmtypes/message_checks.h) before it is
// decoded; one that fails is dropped and counted per channel (Stats()).
class Bus {
 public:
  explicit Bus(BusConfig config);  // validates the config; throws StartupError
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  template <typename T>
  Publisher<T> MakePublisher(const Channel<T>& channel);

  // `handler` runs on a transport thread (in-process: the publisher's thread).
  template <typename T>
  Subscription Subscribe(const Channel<T>& channel, std::function<void(const T&)> handler);

  // Unchecked payloads of a channel (the mirror forwards them as they are).
  Subscription SubscribeRaw(std::string_view channel, RawHandler handler);
  // A writer for `spec`, which may differ from the table's (the mirror writes
  // DDS channels onto LCM).
  std::unique_ptr<RawWriter> CreateRawWriter(const ChannelSpec& spec);

  ChannelStats Stats(std::string_view channel) const;
  const ChannelTable& channels() const { return config_.channels; }
  const BusConfig& config() const { return config_; }

  // Bookkeeping used by Publisher and the typed subscribers.
  ChannelCounters& CountersFor(std::string_view channel) const;
  const ChannelSpec& SpecFor(std::string_view channel, std::string_view type_name) const;

 private:
  Transport& TransportFor(BusKind bus);

  BusConfig config_;
  std::map<std::string, std::unique_ptr<ChannelCounters>, std::less<>> counters_;
  std::mutex transports_mutex_;
  std::map<BusKind, std::unique_ptr<Transport>> transports_;  // opened on first use
};

// Encodes and publishes one channel's messages. Not thread-safe (it reuses its
// buffer): one per publishing thread.
template <typename T>
class Publisher {
 public:
  Publisher(const ChannelSpec* spec, std::unique_ptr<RawWriter> writer, ChannelCounters* counters)
      : spec_(spec), writer_(std::move(writer)), counters_(counters) {}

  Status Publish(const T& message) {
    const int size = message.getEncodedSize();
    if (size > spec_->max_message_bytes) {
      counters_->publish_errors++;
      return Status::Error(Status::Code::kTooLarge, spec_->name + ": message of " + std::to_string(size) +
                                                        " bytes is over max_message_bytes");
    }
    buffer_.resize(static_cast<size_t>(size));
    if (message.encode(buffer_.data(), 0, size) != size) {
      counters_->publish_errors++;
      return Status::Error(Status::Code::kInvalid, spec_->name + ": message does not encode (num_x fields "
                                                                 "disagree with array sizes?)");
    }
    Status status = writer_->Write(buffer_);
    (status.ok() ? counters_->published : counters_->publish_errors)++;
    return status;
  }

  // For telemetry and repeats (stats, re-acknowledgements) that the next
  // message supersedes: a failure is counted in Stats(channel).publish_errors
  // (as every failed Publish is) and logged at the 1st, 2nd, 4th, ... failure.
  void PublishBestEffort(const T& message) {
    if (Status s = Publish(message); !s.ok()) {
      const int64_t n = ++best_effort_failures_;
      if ((n & (n - 1)) == 0) spdlog::warn("{} ({} failed so far)", s.message(), n);
    }
  }

  // See RawWriter::WaitForReaders.
  bool WaitForSubscribers(int32_t count, int64_t timeout_ms) { return writer_->WaitForReaders(count, timeout_ms); }

  const ChannelSpec& spec() const { return *spec_; }

 private:
  const ChannelSpec* spec_;
  std::unique_ptr<RawWriter> writer_;
  ChannelCounters* counters_;
  std::vector<uint8_t> buffer_;
  int64_t best_effort_failures_ = 0;
};

namespace detail {

// Logs the 1st, 2nd, 4th, 8th ... drop of a kind, so a flood cannot flood the log.
inline void CountDrop(std::atomic<int64_t>& counter, const std::string& channel, const char* what) {
  const int64_t n = ++counter;
  if ((n & (n - 1)) == 0) spdlog::warn("{}: dropped a message ({}), {} so far", channel, what, n);
}

// Checks, decodes and delivers one payload of channel `spec`.
template <typename T>
void DeliverChecked(std::span<const uint8_t> payload, const ChannelSpec& spec, ChannelCounters& c,
                    const std::function<void(const T&)>& handler) {
  c.received++;
  if (static_cast<int64_t>(payload.size()) > spec.max_message_bytes) {
    CountDrop(c.oversized, spec.name, "over max_message_bytes");
    return;
  }
  const auto check = lcmtypes::CheckEncoded<T>(payload.data(), payload.size());
  switch (check) {
    case lcmtypes::CheckResult::kOk: break;
    case lcmtypes::CheckResult::kTooShort: CountDrop(c.too_short, spec.name, "too short"); return;
    case lcmtypes::CheckResult::kFingerprint: CountDrop(c.wrong_fingerprint, spec.name, "wrong fingerprint"); return;
    case lcmtypes::CheckResult::kMalformed:
    case lcmtypes::CheckResult::kTrailingBytes: CountDrop(c.malformed, spec.name, lcmtypes::ToString(check)); return;
  }
  T message;
  if (message.decode(payload.data(), 0, static_cast<int>(payload.size())) < 0) {
    CountDrop(c.malformed, spec.name, "decode failed");
    return;
  }
  c.delivered++;
  try {
    handler(message);
  } catch (const std::exception& e) {
    CountDrop(c.handler_errors, spec.name, e.what());
  }
}

}  // namespace detail

template <typename T>
Publisher<T> Bus::MakePublisher(const Channel<T>& channel) {
  const ChannelSpec& spec = SpecFor(channel.name, lcmtypes::FullTypeName<T>());
  return Publisher<T>(&spec, CreateRawWriter(spec), &CountersFor(spec.name));
}

template <typename T>
Subscription Bus::Subscribe(const Channel<T>& channel, std::function<void(const T&)> handler) {
  const ChannelSpec& spec = SpecFor(channel.name, lcmtypes::FullTypeName<T>());
  ChannelCounters& counters = CountersFor(spec.name);
  return TransportFor(spec.bus).Subscribe(
      spec, [&spec, &counters, handler = std::move(handler)](std::span<const uint8_t> payload) {
        detail::DeliverChecked<T>(payload, spec, counters, handler);
      });
}

}  // namespace ddpgfd::bus
