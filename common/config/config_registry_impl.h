#pragma once
// Template part of config_registry.h.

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
  if constexpr (std::is_same_v<T, std::vector<std::string>>) {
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
    if constexpr (!std::is_same_v<T, std::vector<std::string>>) option->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  };
  f.apply_flag = [field, flag_value] {
    if (flag_value->has_value()) *field = **flag_value;
  };
  fields_.emplace(key, std::move(f));
}

}  // namespace ddpgfd
