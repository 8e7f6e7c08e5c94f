#pragma once

#include <cstdint>
#include <string>

namespace ddpgfd::bus {

// Which bus a channel travels on (DESIGN.md "Transport: one schema, two buses").
enum class BusKind {
  kLcmRobot,     // LCM multicast, robot URL: 1 kHz state/commands, never bulk data
  kLcmTraining,  // LCM multicast, training URL: telemetry, episode reports, mirrors
  kDds,          // Cyclone DDS: streams where a lost message is lost data
};

enum class Reliability { kBestEffort, kReliable };
enum class Durability { kVolatile, kTransientLocal };
enum class History { kKeepLast, kKeepAll };

struct Qos {
  Reliability reliability = Reliability::kBestEffort;
  Durability durability = Durability::kVolatile;
  History history = History::kKeepLast;
  // KEEP_LAST: samples kept. KEEP_ALL: the most unacknowledged / untaken samples
  // before a writer blocks (that is the backpressure). LCM: subscriber queue.
  int32_t depth = 1;
  // How long a DDS writer may block on a full reliable queue before Publish()
  // returns kTimeout.
  int64_t max_blocking_ms = 10000;

  static Qos BestEffort(int32_t depth);
  static Qos ReliableKeepAll(int32_t depth);
  static Qos ReliableTransientLocal();  // keep-last 1: late joiners get the last value
};

struct ChannelSpec {
  std::string name;       // [A-Z0-9_], at most 63 characters (LCM's limit)
  std::string type_name;  // "package.type" of the LCM message
  int64_t fingerprint = 0;
  BusKind bus = BusKind::kLcmTraining;
  Qos qos;
  int64_t max_message_bytes = 64 << 20;  // larger messages are dropped and counted
};

// A channel whose message type is known at compile time; the table gives its
// bus and QoS. Declared in common/bus/channels.h.
template <typename T>
struct Channel {
  const char* name;
};

const char* ToString(BusKind bus);
const char* ToString(Reliability reliability);
const char* ToString(Durability durability);
const char* ToString(History history);
// Parsers for config; throw StartupError naming `key`.
BusKind ParseBusKind(const std::string& text, const std::string& key);
Reliability ParseReliability(const std::string& text, const std::string& key);
Durability ParseDurability(const std::string& text, const std::string& key);
History ParseHistory(const std::string& text, const std::string& key);

// One line describing a spec, for logs and --list-channels.
std::string Describe(const ChannelSpec& spec);

}  // namespace ddpgfd::bus
