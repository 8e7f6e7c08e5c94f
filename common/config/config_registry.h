#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace ddpgfd {

// A scalar from a config file or a flag, before a table handler interprets it.
using ConfigValue = std::variant<std::string, int64_t, double, bool>;

// Interpretations of a ConfigValue that throw StartupError naming `key`.
std::string ConfigAsString(const ConfigValue& value, const std::string& key);
int64_t ConfigAsInt(const ConfigValue& value, const std::string& key);
double ConfigAsDouble(const ConfigValue& value, const std::string& key);
bool ConfigAsBool(const ConfigValue& value, const std::string& key);

// Declares each config field once and binds it to both a TOML file key and a
// flag: key "bus.lcm_robot_url" is `[bus] lcm_robot_url = ...` in a file and
// `--bus.lcm_robot_url ...` on the command line. Files are parsed by toml++,
// flags by CLI11; flags override the file, the file overrides in-class defaults.
// Unknown keys and values of the wrong type fail with a StartupError naming the key.
class ConfigRegistry {
 public:
  // T: std::string, bool, int32_t, int64_t, float, double, std::vector<std::string>,
  // std::vector<int32_t> (layer widths) or std::vector<double> (limit tables,
  // boxes): parsed and range-checked here, once.
  template <typename T>
  void Add(const std::string& key, T* field, const std::string& help);

  // An enumeration: the value is one of `names` (e.g. "sparse" | "shaped"),
  // parsed once at start-up; anything else fails naming the key and the choices.
  template <typename E>
  void AddEnum(const std::string& key, E* field, const std::vector<std::pair<std::string_view, E>>& names,
               const std::string& help);

  // A table of free-form entries, e.g. prefix "channels": file keys
  // `channels.NAME.field = value` and repeated flags `--channels NAME.field=value`
  // reach `handler("NAME.field", value)`.
  using TableHandler = std::function<void(const std::string& subkey, const ConfigValue& value)>;
  void AddTable(const std::string& prefix, TableHandler handler, const std::string& help);

  // Applies a TOML file; throws StartupError naming the file and the bad key.
  void LoadFile(const std::string& path);

  // Registers --config and every field's flag on `app`.
  void AddToCli(CLI::App& app);
  // After app.parse(): loads each --config in the order given (a later file
  // overrides an earlier one: a shared file, then a role's), then applies the
  // flags over them.
  void ApplyParsedCli();

  // Whether a config file or a flag gave `key` (not the in-class default, not ApplyDefault).
  [[nodiscard]] bool IsSetByUser(const std::string& key) const { return set_by_user_.count(key) != 0; }
  // A default that depends on other settings (e.g. on the task): `key` takes
  // `value` unless the user set it. Returns whether it was applied; throws
  // StartupError for an undeclared key or a value of the wrong type.
  bool ApplyDefault(const std::string& key, const ConfigValue& value);

  // "key = value" lines of the effective configuration, for the start-up log.
  std::string Dump() const;

 private:
  struct Field {
    std::string help;
    std::function<void(const ConfigValue&, const std::string& where)> set_scalar;
    std::function<void(const std::vector<std::string>&, const std::string& where)> set_list;
    std::function<void(CLI::App&, const std::string& flag, const std::string& help)> add_flag;
    std::function<bool()> apply_flag;  // whether the flag was given
    std::function<std::string()> show;
  };
  struct Table {
    std::string help;
    TableHandler handler;
    std::vector<std::string> flag_values;
  };

  void ApplyTableEntry(const std::string& key, const ConfigValue& value, const std::string& where);

  std::map<std::string, Field> fields_;
  std::map<std::string, Table> tables_;
  std::vector<std::string> config_paths_;
  std::set<std::string> set_by_user_;  // keys a file or a flag gave
};

// Parses the command line of a process: flags, then --config, then flags over it.
// The registry's flags go on `register_on` (a subcommand of `app`; default `app`).
// Returns an exit code when the process should stop now (--help: 0; a bad flag or
// config: 2, with the message on stderr), or nullopt to go on.
std::optional<int> ParseCommandLine(CLI::App& app, ConfigRegistry& registry, int argc,
                                    const char* const* argv, CLI::App* register_on = nullptr);

}  // namespace ddpgfd

#include "common/config/config_registry_impl.h"
