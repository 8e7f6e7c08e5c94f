#include "common/config/config_registry.h"

#include <toml++/toml.h>

#include <charconv>
#include <iostream>
#include <sstream>

namespace ddpgfd {

namespace {

std::string TypeName(const ConfigValue& v) {
  switch (v.index()) {
    case 0: return "a string";
    case 1: return "an integer";
    case 2: return "a float";
    default: return "a boolean";
  }
}

[[noreturn]] void WrongType(const ConfigValue& v, const std::string& key, const char* wanted) {
  throw StartupError(key + ": expected " + wanted + ", got " + TypeName(v));
}

}  // namespace

std::string ConfigAsString(const ConfigValue& value, const std::string& key) {
  if (const auto* s = std::get_if<std::string>(&value)) return *s;
  WrongType(value, key, "a string");
}

int64_t ConfigAsInt(const ConfigValue& value, const std::string& key) {
  if (const auto* i = std::get_if<int64_t>(&value)) return *i;
  if (const auto* s = std::get_if<std::string>(&value)) {  // from a --table flag
    int64_t parsed = 0;
    const auto [end, ec] = std::from_chars(s->data(), s->data() + s->size(), parsed);
    if (ec == std::errc() && end == s->data() + s->size()) return parsed;
    throw StartupError(key + ": expected an integer, got '" + *s + "'");
  }
  WrongType(value, key, "an integer");
}

double ConfigAsDouble(const ConfigValue& value, const std::string& key) {
  if (const auto* d = std::get_if<double>(&value)) return *d;
  if (const auto* i = std::get_if<int64_t>(&value)) return static_cast<double>(*i);
  if (const auto* s = std::get_if<std::string>(&value)) {
    try {
      size_t used = 0;
      const double parsed = std::stod(*s, &used);
      if (used == s->size()) return parsed;
    } catch (const std::exception&) {
    }
    throw StartupError(key + ": expected a number, got '" + *s + "'");
  }
  WrongType(value, key, "a number");
}

bool ConfigAsBool(const ConfigValue& value, const std::string& key) {
  if (const auto* b = std::get_if<bool>(&value)) return *b;
  if (const auto* s = std::get_if<std::string>(&value)) {
    if (*s == "true" || *s == "1") return true;
    if (*s == "false" || *s == "0") return false;
    throw StartupError(key + ": expected true or false, got '" + *s + "'");
  }
  WrongType(value, key, "a boolean");
}

void ConfigRegistry::AddTable(const std::string& prefix, TableHandler handler,
                              const std::string& help) {
  tables_[prefix] = Table{help, std::move(handler), {}};
}

void ConfigRegistry::ApplyTableEntry(const std::string& key, const ConfigValue& value,
                                     const std::string& where) {
  const auto dot = key.find('.');
  const auto table = tables_.find(key.substr(0, dot));
  if (table == tables_.end() || dot == std::string::npos) {
    throw StartupError(where + ": unknown key '" + key + "'");
  }
  table->second.handler(key.substr(dot + 1), value);
}

void ConfigRegistry::LoadFile(const std::string& path) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream out;
    out << "config file " << path << ": " << e.description() << " (line "
        << e.source().begin.line << ")";
    throw StartupError(out.str());
  }
  const std::string where_prefix = "config file " + path + ": ";
  // Depth-first over the file; every leaf must be a declared field or table entry.
  std::function<void(const toml::table&, const std::string&)> walk =
      [&](const toml::table& table, const std::string& prefix) {
        for (const auto& [k, node] : table) {
          const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
          if (const auto* sub = node.as_table()) {
            walk(*sub, key);
            continue;
          }
          const std::string where = where_prefix + key;
          const auto field = fields_.find(key);
          if (const auto* array = node.as_array()) {
            if (field == fields_.end() || !field->second.set_list) {
              throw StartupError(field == fields_.end() ? std::string(where_prefix).append("unknown key '").append(key) + "'"
                                                        : where + ": expected a single value, got a list");
            }
            std::vector<std::string> items;
            for (const auto& item : *array) {
              if (const auto s = item.value_exact<std::string>()) {
                items.push_back(*s);
              } else if (const auto i = item.value_exact<int64_t>()) {
                items.push_back(std::to_string(*i));  // a list of integers (layer widths)
              } else if (const auto d = item.value_exact<double>()) {
                std::ostringstream exact;  // a list of numbers (limit tables): every digit kept
                exact.precision(17);
                exact << *d;
                items.push_back(exact.str());
              } else {
                throw StartupError(where + ": expected a list of strings or numbers");
              }
            }
            field->second.set_list(items, where);
            set_by_user_.insert(key);
            continue;
          }
          ConfigValue value;
          if (const auto s = node.value_exact<std::string>()) {
            value = *s;
          } else if (const auto i = node.value_exact<int64_t>()) {
            value = *i;
          } else if (const auto d = node.value_exact<double>()) {
            value = *d;
          } else if (const auto b = node.value_exact<bool>()) {
            value = *b;
          } else {
            throw StartupError(where + ": unsupported value type");
          }
          if (field == fields_.end()) {
            ApplyTableEntry(key, value, where_prefix.substr(0, where_prefix.size() - 2));
          } else if (!field->second.set_scalar) {
            throw StartupError(where + ": expected a list of strings");
          } else {
            field->second.set_scalar(value, where);
          }
          set_by_user_.insert(key);
        }
      };
  walk(root, "");
}

bool ConfigRegistry::ApplyDefault(const std::string& key, const ConfigValue& value) {
  const auto field = fields_.find(key);
  if (field == fields_.end() || !field->second.set_scalar) throw StartupError("config: no single-valued field '" + key + "'");
  if (IsSetByUser(key)) return false;
  field->second.set_scalar(value, "default of " + key);
  return true;
}

void ConfigRegistry::AddToCli(CLI::App& app) {
  app.add_option("--config", config_paths_,
                 "TOML config file; repeatable, later files override earlier ones (flags override them all)")
      ->check(CLI::ExistingFile)
      ->take_all();
  for (auto& [key, field] : fields_) field.add_flag(app, "--" + key, field.help);
  for (auto& [prefix, table] : tables_) {
    app.add_option("--" + prefix, table.flag_values, table.help + " (repeatable: KEY=VALUE)");
  }
}

void ConfigRegistry::ApplyParsedCli() {
  for (const auto& path : config_paths_) LoadFile(path);
  for (auto& [key, field] : fields_) {
    if (field.apply_flag()) set_by_user_.insert(key);
  }
  for (auto& [prefix, table] : tables_) {
    for (const auto& entry : table.flag_values) {
      const auto eq = entry.find('=');
      if (eq == std::string::npos) {
        throw StartupError(std::string("--").append(prefix).append(": expected KEY=VALUE, got '").append(entry) + "'");
      }
      table.handler(entry.substr(0, eq), ConfigValue(entry.substr(eq + 1)));
    }
  }
}

std::string ConfigRegistry::Dump() const {
  std::string out;
  for (const auto& [key, field] : fields_) out += key + " = " + field.show() + "\n";
  return out;
}

std::optional<int> ParseCommandLine(CLI::App& app, ConfigRegistry& registry, int argc,
                                    const char* const* argv, CLI::App* register_on) {
  registry.AddToCli(register_on != nullptr ? *register_on : app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    registry.ApplyParsedCli();
  } catch (const StartupError& e) {
    std::cerr << app.get_name() << ": " << e.what() << "\n";
    return 2;
  }
  return std::nullopt;
}

}  // namespace ddpgfd
