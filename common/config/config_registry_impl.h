#pragma once
// Template part of config_registry.h.

#include <limits>
#include <sstream>
#include <type_traits>

#include "common/error.h"

namespace ddpgfd {

template <typename T>
void ConfigRegistry::Add(const std::string& key, T* field, const std::string& help) {
  if (fields_.count(key) != 0) throw StartupError("config: field '" + key + "' declared twice");
  Field f;
  f.help = help;
  auto flag_value = std::make_shared<std::optional<T>>();
  if constexpr (std::is_same_v<T, std::vector<int32_t>>) {
    f.set_list = [field](const std::vector<std::string>& v, const std::string& where) {
      std::vector<int32_t> parsed;
      for (const auto& item : v) {
        const int64_t i = ConfigAsInt(ConfigValue(item), where);
        if (i < std::numeric_limits<int32_t>::min() || i > std::numeric_limits<int32_t>::max()) {
          throw StartupError(where + ": value " + item + " does not fit the field");
        }
        parsed.push_back(static_cast<int32_t>(i));
      }
      *field = std::move(parsed);
    };
    f.show = [field] {
      std::string s = "[";
      for (size_t i = 0; i < field->size(); ++i) s += (i ? ", " : "") + std::to_string((*field)[i]);
      return s + "]";
    };
  } else if constexpr (std::is_same_v<T, std::vector<double>>) {
    f.set_list = [field](const std::vector<std::string>& v, const std::string& where) {
      std::vector<double> parsed;
      for (const auto& item : v) parsed.push_back(ConfigAsDouble(ConfigValue(item), where));
      *field = std::move(parsed);
    };
    f.show = [field] {
      std::ostringstream out;
      out << "[";
      for (size_t i = 0; i < field->size(); ++i) out << (i ? ", " : "") << (*field)[i];
      out << "]";
      return out.str();
    };
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    f.set_list = [field](const std::vector<std::string>& v, const std::string&) { *field = v; };
    f.show = [field] {
      std::string s = "[";
      for (size_t i = 0; i < field->size(); ++i) s += (i ? ", \"" : "\"") + (*field)[i] + "\"";
      return s + "]";
    };
  } else {
    f.set_scalar = [field](const ConfigValue& v, const std::string& where) {
      if constexpr (std::is_same_v<T, std::string>) {
        *field = ConfigAsString(v, where);
      } else if constexpr (std::is_same_v<T, bool>) {
        *field = ConfigAsBool(v, where);
      } else if constexpr (std::is_floating_point_v<T>) {
        *field = static_cast<T>(ConfigAsDouble(v, where));
      } else {
        static_assert(std::is_same_v<T, int32_t> || std::is_same_v<T, int64_t>,
                      "unsupported config field type");
        const int64_t i = ConfigAsInt(v, where);
        if (i < std::numeric_limits<T>::min() || i > std::numeric_limits<T>::max()) {
          throw StartupError(where + ": value " + std::to_string(i) + " does not fit the field");
        }
        *field = static_cast<T>(i);
      }
    };
    f.show = [field] {
      std::ostringstream out;
      if constexpr (std::is_same_v<T, std::string>) {
        out << '"' << *field << '"';
      } else if constexpr (std::is_same_v<T, bool>) {
        out << (*field ? "true" : "false");
      } else {
        out << *field;
      }
      return out.str();
    };
  }
  f.add_flag = [flag_value](CLI::App& app, const std::string& flag, const std::string& h) {
    CLI::Option* option = app.add_option(flag, *flag_value, h);
    // A flag given twice: the last one wins (scripts pass defaults, users append overrides).
    if constexpr (!std::is_same_v<T, std::vector<std::string>> && !std::is_same_v<T, std::vector<int32_t>> &&
                  !std::is_same_v<T, std::vector<double>>) option->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  };
  f.apply_flag = [field, flag_value] {
    if (flag_value->has_value()) *field = **flag_value;
    return flag_value->has_value();
  };
  fields_.emplace(key, std::move(f));
}

template <typename E>
void ConfigRegistry::AddEnum(const std::string& key, E* field, const std::vector<std::pair<std::string_view, E>>& names,
                             const std::string& help) {
  if (fields_.count(key) != 0) throw StartupError("config: field '" + key + "' declared twice");
  std::string choices;
  for (const auto& [name, value] : names) choices += (choices.empty() ? "" : " | ") + std::string(name);
  auto parse = [field, names, choices](const std::string& text, const std::string& where) {
    for (const auto& [name, value] : names) {
      if (name == text) {
        *field = value;
        return;
      }
    }
    throw StartupError(where + ": '" + text + "' is not one of " + choices);
  };
  Field f;
  f.help = help + " (" + choices + ")";
  auto flag_value = std::make_shared<std::optional<std::string>>();
  f.set_scalar = [parse](const ConfigValue& v, const std::string& where) { parse(ConfigAsString(v, where), where); };
  f.show = [field, names] {
    for (const auto& [name, value] : names) {
      if (value == *field) return '"' + std::string(name) + '"';
    }
    return std::string("?");
  };
  f.add_flag = [flag_value](CLI::App& app, const std::string& flag, const std::string& h) {
    app.add_option(flag, *flag_value, h)->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  };
  f.apply_flag = [flag_value, parse, key] {
    if (flag_value->has_value()) parse(**flag_value, "--" + key);
    return flag_value->has_value();
  };
  fields_.emplace(key, std::move(f));
}

}  // namespace ddpgfd
