#include "common/bus/channels.h"

#include <algorithm>

#include "common/error.h"
#include "lcmtypes/message_checks.h"

namespace ddpgfd::bus {

namespace {

template <typename T>
ChannelSpec Spec(const Channel<T>& channel, BusKind bus, Qos qos) {
  ChannelSpec spec;
  spec.name = channel.name;
  spec.type_name = lcmtypes::FullTypeName<T>();
  spec.fingerprint = T::getHash();
  spec.bus = bus;
  spec.qos = qos;
  return spec;
}

}  // namespace

ChannelTable ChannelTable::Default() {
  ChannelTable t;
  // Lost data if lost: reliable, keep-all; a full reader blocks writers.
  t.specs_.push_back(Spec(kTransitions, BusKind::kDds, Qos::ReliableKeepAll(256)));
  t.specs_.push_back(Spec(kTransitionAck, BusKind::kDds, Qos::ReliableKeepAll(256)));
  t.specs_.push_back(Spec(kSampleRequest, BusKind::kDds, Qos::ReliableKeepAll(64)));
  t.specs_.push_back(Spec(kSampleResponse, BusKind::kDds, Qos::ReliableKeepAll(64)));
  t.specs_.push_back(Spec(kPriorityUpdate, BusKind::kDds, Qos::ReliableKeepAll(64)));
  // Late joiners need the last value.
  t.specs_.push_back(Spec(kPolicyWeights, BusKind::kDds, Qos::ReliableTransientLocal()));
  // Latest is what counts; loss is harmless.
  t.specs_.push_back(Spec(kEpisodeReport, BusKind::kLcmTraining, Qos::BestEffort(256)));
  t.specs_.push_back(Spec(kLearnerStats, BusKind::kLcmTraining, Qos::BestEffort(16)));
  t.specs_.push_back(Spec(kReplayStats, BusKind::kLcmTraining, Qos::BestEffort(16)));
  t.specs_.push_back(Spec(kActorStats, BusKind::kLcmTraining, Qos::BestEffort(64)));
  // Robot loop: a queue of one, so a consumer always sees the newest command/state.
  t.specs_.push_back(Spec(kRobotState, BusKind::kLcmRobot, Qos::BestEffort(1)));
  t.specs_.push_back(Spec(kRobotCommand, BusKind::kLcmRobot, Qos::BestEffort(1)));
  t.specs_.push_back(Spec(kAgentCommand, BusKind::kLcmRobot, Qos::BestEffort(1)));
  t.specs_.push_back(Spec(kSafetyStatus, BusKind::kLcmRobot, Qos::BestEffort(8)));
  // Operator commands are rare; a few queued so that none is lost behind another.
  t.specs_.push_back(Spec(kSafetyControl, BusKind::kLcmRobot, Qos::BestEffort(4)));
  // Scene: the newest pose counts (it is republished); a reset request is resent until answered.
  t.specs_.push_back(Spec(kSceneState, BusKind::kLcmRobot, Qos::BestEffort(4)));
  t.specs_.push_back(Spec(kSceneReset, BusKind::kLcmRobot, Qos::BestEffort(4)));
  t.specs_.push_back(Spec(kBenchLcm, BusKind::kLcmTraining, Qos::BestEffort(4096)));
  t.specs_.push_back(Spec(kBenchDds, BusKind::kDds, Qos::ReliableKeepAll(256)));
  return t;
}

const ChannelSpec* ChannelTable::Find(std::string_view name) const {
  const auto it = std::find_if(specs_.begin(), specs_.end(),
                               [&](const ChannelSpec& s) { return s.name == name; });
  return it == specs_.end() ? nullptr : &*it;
}

const ChannelSpec& ChannelTable::Get(std::string_view name) const {
  const ChannelSpec* spec = Find(name);
  if (spec == nullptr) throw StartupError("channel '" + std::string(name) + "' is not in the channel table");
  return *spec;
}

void ChannelTable::ApplyOverride(const std::string& subkey, const ConfigValue& value) {
  const auto dot = subkey.find('.');
  const std::string name = subkey.substr(0, dot);
  const std::string key = "channels." + subkey;
  auto it = std::find_if(specs_.begin(), specs_.end(), [&](const ChannelSpec& s) { return s.name == name; });
  if (it == specs_.end()) throw StartupError(key + ": unknown channel '" + name + "'");
  if (dot == std::string::npos) throw StartupError(key + ": expected channels.NAME.field");
  const std::string field = subkey.substr(dot + 1);
  ChannelSpec& spec = *it;
  if (field == "bus") {
    spec.bus = ParseBusKind(ConfigAsString(value, key), key);
  } else if (field == "reliability") {
    spec.qos.reliability = ParseReliability(ConfigAsString(value, key), key);
  } else if (field == "durability") {
    spec.qos.durability = ParseDurability(ConfigAsString(value, key), key);
  } else if (field == "history") {
    spec.qos.history = ParseHistory(ConfigAsString(value, key), key);
  } else if (field == "depth") {
    const int64_t depth = ConfigAsInt(value, key);
    if (depth < 1 || depth > 1'000'000) throw StartupError(key + ": " + std::to_string(depth) + " is not in [1, 1000000]");
    spec.qos.depth = static_cast<int32_t>(depth);
  } else if (field == "max_blocking_ms") {
    const int64_t ms = ConfigAsInt(value, key);
    if (ms < 0) throw StartupError(key + ": must be >= 0");
    spec.qos.max_blocking_ms = ms;
  } else if (field == "max_message_bytes") {
    const int64_t bytes = ConfigAsInt(value, key);
    if (bytes < 8 || bytes > (int64_t{1} << 31) - 1) throw StartupError(key + ": " + std::to_string(bytes) + " is not in [8, 2^31)");
    spec.max_message_bytes = bytes;
  } else {
    throw StartupError(key + ": unknown field '" + field +
                       "' (bus, reliability, durability, history, depth, max_blocking_ms, max_message_bytes)");
  }
}

void ChannelTable::MoveAllTo(BusKind bus) {
  for (auto& spec : specs_) {
    spec.bus = bus;
    if (bus != BusKind::kDds) {  // LCM is best-effort and volatile; keep the queue depth
      spec.qos.reliability = Reliability::kBestEffort;
      spec.qos.durability = Durability::kVolatile;
      spec.qos.history = History::kKeepLast;
    }
  }
}

void ChannelTable::Validate() const {
  for (const auto& spec : specs_) {
    const std::string key = "channels." + spec.name;
    if (spec.name.empty() || spec.name.size() > 63 ||
        !std::all_of(spec.name.begin(), spec.name.end(), [](char c) {
          return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
        })) {
      throw StartupError(key + ": channel names are [A-Z0-9_], 1 to 63 characters");
    }
    if (spec.bus != BusKind::kDds && spec.qos.durability == Durability::kTransientLocal) {
      throw StartupError(key + ".durability: transient_local needs bus = \"dds\"");
    }
    if (spec.bus != BusKind::kDds && spec.qos.reliability == Reliability::kReliable) {
      throw StartupError(key + ".reliability: LCM is best-effort; reliable needs bus = \"dds\"");
    }
    if (spec.qos.durability == Durability::kTransientLocal && spec.qos.reliability != Reliability::kReliable) {
      throw StartupError(key + ".durability: transient_local needs reliability = \"reliable\"");
    }
  }
}

}  // namespace ddpgfd::bus
