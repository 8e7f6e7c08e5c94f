#pragma once

#include <atomic>
#include <cstdint>

namespace ddpgfd::bus {

// What happened on one channel in this process. Every received payload lands in
// exactly one of delivered / too_short / wrong_fingerprint / malformed /
// oversized; a handler that throws is counted too (the message was delivered).
struct ChannelStats {
  int64_t published = 0;
  int64_t publish_errors = 0;    // timeouts, oversize, transport failures
  int64_t received = 0;
  int64_t delivered = 0;
  int64_t too_short = 0;         // fewer bytes than a fingerprint
  int64_t wrong_fingerprint = 0; // another type (or garbage) on this channel
  int64_t malformed = 0;         // a length field disagrees with the bytes, or trailing bytes
  int64_t oversized = 0;         // larger than the channel's max_message_bytes
  int64_t handler_errors = 0;    // the subscriber's handler threw

  int64_t decode_errors() const { return too_short + wrong_fingerprint + malformed + oversized; }
};

// The live counters behind ChannelStats (updated from transport threads).
struct ChannelCounters {
  std::atomic<int64_t> published{0};
  std::atomic<int64_t> publish_errors{0};
  std::atomic<int64_t> received{0};
  std::atomic<int64_t> delivered{0};
  std::atomic<int64_t> too_short{0};
  std::atomic<int64_t> wrong_fingerprint{0};
  std::atomic<int64_t> malformed{0};
  std::atomic<int64_t> oversized{0};
  std::atomic<int64_t> handler_errors{0};

  ChannelStats Snapshot() const {
    ChannelStats s;
    s.published = published.load();
    s.publish_errors = publish_errors.load();
    s.received = received.load();
    s.delivered = delivered.load();
    s.too_short = too_short.load();
    s.wrong_fingerprint = wrong_fingerprint.load();
    s.malformed = malformed.load();
    s.oversized = oversized.load();
    s.handler_errors = handler_errors.load();
    return s;
  }
};

}  // namespace ddpgfd::bus
