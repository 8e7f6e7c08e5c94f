#include "common/bus/channel_spec.h"

#include <array>
#include <utility>

#include "common/error.h"

namespace ddpgfd::bus {

Qos Qos::BestEffort(int32_t depth) {
  Qos q;
  q.depth = depth;
  return q;
}

Qos Qos::ReliableKeepAll(int32_t depth) {
  Qos q;
  q.reliability = Reliability::kReliable;
  q.history = History::kKeepAll;
  q.depth = depth;
  return q;
}

Qos Qos::ReliableTransientLocal() {
  Qos q;
  q.reliability = Reliability::kReliable;
  q.durability = Durability::kTransientLocal;
  q.history = History::kKeepLast;
  q.depth = 1;
  return q;
}

namespace {

template <typename E, size_t N>
E ParseEnum(const std::array<std::pair<const char*, E>, N>& names, const std::string& text,
            const std::string& key) {
  std::string choices;
  for (const auto& [name, value] : names) {
    if (text == name) return value;
    choices += (choices.empty() ? "" : ", ") + std::string(name);
  }
  throw StartupError(key + ": unknown value '" + text + "' (" + choices + ")");
}

template <typename E, size_t N>
const char* EnumName(const std::array<std::pair<const char*, E>, N>& names, E value) {
  for (const auto& [name, v] : names) {
    if (v == value) return name;
  }
  return "?";
}

constexpr std::array<std::pair<const char*, BusKind>, 3> kBusNames{{
    {"lcm_robot", BusKind::kLcmRobot}, {"lcm_training", BusKind::kLcmTraining}, {"dds", BusKind::kDds}}};
constexpr std::array<std::pair<const char*, Reliability>, 2> kReliabilityNames{{
    {"best_effort", Reliability::kBestEffort}, {"reliable", Reliability::kReliable}}};
constexpr std::array<std::pair<const char*, Durability>, 2> kDurabilityNames{{
    {"volatile", Durability::kVolatile}, {"transient_local", Durability::kTransientLocal}}};
constexpr std::array<std::pair<const char*, History>, 2> kHistoryNames{{
    {"keep_last", History::kKeepLast}, {"keep_all", History::kKeepAll}}};

}  // namespace

const char* ToString(BusKind bus) { return EnumName(kBusNames, bus); }
const char* ToString(Reliability r) { return EnumName(kReliabilityNames, r); }
const char* ToString(Durability d) { return EnumName(kDurabilityNames, d); }
const char* ToString(History h) { return EnumName(kHistoryNames, h); }

BusKind ParseBusKind(const std::string& text, const std::string& key) {
  return ParseEnum(kBusNames, text, key);
}
Reliability ParseReliability(const std::string& text, const std::string& key) {
  return ParseEnum(kReliabilityNames, text, key);
}
Durability ParseDurability(const std::string& text, const std::string& key) {
  return ParseEnum(kDurabilityNames, text, key);
}
History ParseHistory(const std::string& text, const std::string& key) {
  return ParseEnum(kHistoryNames, text, key);
}

std::string Describe(const ChannelSpec& spec) {
  return spec.name + " " + spec.type_name + " bus=" + ToString(spec.bus) +
         " reliability=" + ToString(spec.qos.reliability) +
         " durability=" + ToString(spec.qos.durability) + " history=" + ToString(spec.qos.history) +
         " depth=" + std::to_string(spec.qos.depth) +
         " max_message_bytes=" + std::to_string(spec.max_message_bytes);
}

}  // namespace ddpgfd::bus
