#include "grainflow/common/config.h"

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "grainflow/common/error.h"

namespace grainflow::config {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

namespace {

std::string trim(std::string_view s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string_view::npos)
    return {};
  const auto end = s.find_last_not_of(" \t");
  return std::string(s.substr(begin, end - begin + 1));
}

std::vector<std::string> split_list(std::string_view text) {
  std::string s = trim(text);
  if (s.size() >= 2 && s.front() == '[' && s.back() == ']')
    s = s.substr(1, s.size() - 2);
  std::vector<std::string> items;
  if (trim(s).empty())
    return items;
  std::size_t start = 0;
  while (true) {
    const auto comma = s.find(',', start);
    items.push_back(trim(std::string_view(s).substr(start, comma - start)));
    if (comma == std::string::npos)
      break;
    start = comma + 1;
  }
  return items;
}

std::string suggestion(const Schema& schema, std::string_view unknown) {
  const Key* best = nullptr;
  std::size_t best_distance = 4;  // farther than this is not a typo
  for (const Key& key : schema.keys()) {
    const std::size_t d = edit_distance(unknown, key.name);
    if (d < best_distance) {
      best_distance = d;
      best = &key;
    }
  }
  return best ? " (did you mean '" + best->name + "'?)" : std::string();
}

std::string format_real(double v) {
  if (std::isnan(v))
    return "nan";
  if (std::isinf(v))
    return v > 0 ? "inf" : "-inf";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  std::string s(buffer, result.ptr);
  if (s.find_first_of(".eE") == std::string::npos)
    s += ".0";
  return s;
}

std::string quote(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        // TOML allows no raw control character in a basic string, DEL (0x7f) included.
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string describe_bounds(const Key& key) {
  // An integer key's bounds as integers ("between 0 and 1024", not "0.0 and 1024.0").
  const auto bound = [&key](double v) {
    return key.kind == Kind::integer ? std::to_string(static_cast<std::int64_t>(v))
                                     : format_real(v);
  };
  std::ostringstream out;
  if (key.min && key.max) {
    out << "between " << bound(*key.min) << (key.min_exclusive ? " (exclusive)" : "") << " and "
        << bound(*key.max);
  } else if (key.min) {
    out << (key.min_exclusive ? "greater than " : "at least ") << bound(*key.min);
  } else if (key.max) {
    out << "at most " << bound(*key.max);
  }
  return out.str();
}

// Checks a number against the key's bounds; returns an empty string when fine.
std::string check_number(const Key& key, double v) {
  if (!std::isfinite(v))
    return "must be a finite number, not " + format_real(v);
  const bool below = key.min && (key.min_exclusive ? v <= *key.min : v < *key.min);
  const bool above = key.max && v > *key.max;
  if (below || above)
    return "must be " + describe_bounds(key);
  return {};
}

std::string check_value(const Key& key, const Value& value) {
  switch (key.kind) {
    case Kind::integer: {
      const std::int64_t v = std::get<std::int64_t>(value);
      if (auto problem = check_number(key, static_cast<double>(v)); !problem.empty())
        return problem;
      // The commands read their integers as int: a larger value would wrap silently
      // (a stride of 2^32 + 1 would become 1).
      if (!key.max && v > std::numeric_limits<std::int32_t>::max())
        return "must be at most " + std::to_string(std::numeric_limits<std::int32_t>::max());
      if (!key.min && v < std::numeric_limits<std::int32_t>::min())
        return "must be at least " + std::to_string(std::numeric_limits<std::int32_t>::min());
      return {};
    }
    case Kind::real:
      return check_number(key, std::get<double>(value));
    case Kind::string: {
      const auto& s = std::get<std::string>(value);
      if (!key.choices.empty() &&
          std::find(key.choices.begin(), key.choices.end(), s) == key.choices.end()) {
        std::string list;
        for (const auto& c : key.choices)
          list += (list.empty() ? "" : ", ") + c;
        return "must be one of: " + list;
      }
      return {};
    }
    case Kind::real_list: {
      const auto& list = std::get<std::vector<double>>(value);
      if (key.list_size && list.size() != *key.list_size) {
        return "must have " + std::to_string(*key.list_size) + " numbers, not " +
               std::to_string(list.size());
      }
      for (const double v : list) {
        if (auto problem = check_number(key, v); !problem.empty())
          return "every element " + problem;
      }
      return {};
    }
    case Kind::string_list: {
      const auto& list = std::get<std::vector<std::string>>(value);
      if (key.list_size && list.size() != *key.list_size) {
        return "must have " + std::to_string(*key.list_size) + " entries, not " +
               std::to_string(list.size());
      }
      return {};
    }
    case Kind::boolean:
    case Kind::table_list:  // each table is checked as it is resolved
      return {};
  }
  return {};
}

std::string toml_type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

std::string expected_name(Kind kind) {
  switch (kind) {
    case Kind::boolean:
      return "a boolean (true or false)";
    case Kind::integer:
      return "an integer";
    case Kind::real:
      return "a number";
    case Kind::string:
      return "a string";
    case Kind::real_list:
      return "an array of numbers";
    case Kind::string_list:
      return "an array of strings";
    case Kind::table_list:
      return "an array of tables ([[...]] blocks in a configuration file)";
  }
  return "?";
}

// Converts a TOML node to the key's kind; nullopt when the type does not fit.
std::optional<Value> from_toml(const Key& key, const toml::node& node) {
  switch (key.kind) {
    case Kind::boolean:
      if (auto v = node.value_exact<bool>())
        return *v;
      return std::nullopt;
    case Kind::integer:
      if (auto v = node.value_exact<std::int64_t>())
        return *v;
      return std::nullopt;
    case Kind::real:
      if (node.is_floating_point())
        return *node.value<double>();
      if (node.is_integer())
        return static_cast<double>(*node.value<std::int64_t>());
      return std::nullopt;
    case Kind::string:
      if (auto v = node.value_exact<std::string>())
        return *v;
      return std::nullopt;
    case Kind::real_list: {
      const auto* array = node.as_array();
      if (!array)
        return std::nullopt;
      std::vector<double> out;
      for (const auto& element : *array) {
        if (element.is_floating_point()) {
          out.push_back(*element.value<double>());
        } else if (element.is_integer()) {
          out.push_back(static_cast<double>(*element.value<std::int64_t>()));
        } else {
          return std::nullopt;
        }
      }
      return out;
    }
    case Kind::string_list: {
      const auto* array = node.as_array();
      if (!array)
        return std::nullopt;
      std::vector<std::string> out;
      for (const auto& element : *array) {
        auto v = element.value_exact<std::string>();
        if (!v)
          return std::nullopt;
        out.push_back(*v);
      }
      return out;
    }
    case Kind::table_list:  // resolved table by table (Builder)
      return std::nullopt;
  }
  return std::nullopt;
}

bool parse_real(std::string_view text, double& out) {
  const std::string s = trim(text);
  if (s.empty())
    return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// Converts a command-line string to the key's kind; an empty string on success,
// otherwise what was expected.
std::optional<Value> from_text(const Key& key, std::string_view text) {
  switch (key.kind) {
    case Kind::boolean: {
      const std::string s = trim(text);
      if (s == "true" || s == "1" || s == "yes" || s == "on")
        return true;
      if (s == "false" || s == "0" || s == "no" || s == "off")
        return false;
      return std::nullopt;
    }
    case Kind::integer: {
      const std::string s = trim(text);
      std::int64_t v = 0;
      const auto result = std::from_chars(s.data(), s.data() + s.size(), v);
      if (result.ec != std::errc() || result.ptr != s.data() + s.size() || s.empty()) {
        return std::nullopt;
      }
      return v;
    }
    case Kind::real: {
      double v = 0;
      if (!parse_real(text, v))
        return std::nullopt;
      return v;
    }
    case Kind::string:
      return std::string(text);
    case Kind::real_list: {
      std::vector<double> out;
      for (const auto& item : split_list(text)) {
        double v = 0;
        if (!parse_real(item, v))
          return std::nullopt;
        out.push_back(v);
      }
      return out;
    }
    case Kind::string_list:
      return split_list(text);
    case Kind::table_list:  // not on the command line
      return std::nullopt;
  }
  return std::nullopt;
}

void flatten(const toml::table& table, const std::string& prefix,
             std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [name, node] : table) {
    const std::string full =
        prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, full, out);
    } else {
      out.emplace_back(full, &node);
    }
  }
}

}  // namespace

std::string kind_name(Kind kind) {
  return expected_name(kind);
}

std::string to_toml_value(const Value& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return std::to_string(v);
        } else if constexpr (std::is_same_v<T, double>) {
          return format_real(v);
        } else if constexpr (std::is_same_v<T, std::string>) {
          return quote(v);
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          std::string s = "[";
          for (std::size_t i = 0; i < v.size(); ++i)
            s += (i ? ", " : "") + format_real(v[i]);
          return s + "]";
        } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
          std::string s = "[";
          for (std::size_t i = 0; i < v.size(); ++i)
            s += (i ? ", " : "") + quote(v[i]);
          return s + "]";
        } else {  // Tables: written as [[...]] blocks by Config::to_toml
          return "(" + std::to_string(v.size()) + (v.size() == 1 ? " table)" : " tables)");
        }
      },
      value);
}

Schema& Schema::add(Key key) {
  push(std::move(key));
  return *this;
}

Key& Schema::push(Key key) {
  if (find(key.name))
    throw std::logic_error("configuration key declared twice: " + key.name);
  keys_.push_back(std::move(key));
  return keys_.back();
}

namespace {
Key make_key(std::string name, Kind kind, std::string help, std::string units = {}) {
  Key key;
  key.name = std::move(name);
  key.kind = kind;
  key.help = std::move(help);
  key.units = std::move(units);
  return key;
}
}  // namespace

Key& Schema::real(std::string name, double def, std::string help, std::string units) {
  Key key = make_key(std::move(name), Kind::real, std::move(help), std::move(units));
  key.default_value = def;
  return push(std::move(key));
}
Key& Schema::integer(std::string name, std::int64_t def, std::string help, std::string units) {
  Key key = make_key(std::move(name), Kind::integer, std::move(help), std::move(units));
  key.default_value = def;
  return push(std::move(key));
}
Key& Schema::boolean(std::string name, bool def, std::string help) {
  Key key = make_key(std::move(name), Kind::boolean, std::move(help));
  key.default_value = def;
  return push(std::move(key));
}
Key& Schema::string(std::string name, std::string def, std::string help) {
  Key key = make_key(std::move(name), Kind::string, std::move(help));
  key.default_value = std::move(def);
  return push(std::move(key));
}
Key& Schema::choice(std::string name, std::string def, std::vector<std::string> choices,
                    std::string help) {
  Key key = make_key(std::move(name), Kind::string, std::move(help));
  key.default_value = std::move(def);
  key.choices = std::move(choices);
  return push(std::move(key));
}
Key& Schema::required(std::string name, Kind kind, std::string help, std::string units) {
  return push(make_key(std::move(name), kind, std::move(help), std::move(units)));
}
Key& Schema::optional(std::string name, Kind kind, std::string help, std::string units) {
  Key key = make_key(std::move(name), kind, std::move(help), std::move(units));
  key.optional = true;
  return push(std::move(key));
}

Key& Schema::tables(std::string name, Schema items, std::string help) {
  for (const Key& item : items.keys())
    if (item.name.find('.') != std::string::npos || item.kind == Kind::table_list)
      throw std::logic_error("a table_list item key has a section or tables: " + item.name);
  Key key = make_key(std::move(name), Kind::table_list, std::move(help));
  key.default_value = Tables{};
  key.items = std::make_shared<const Schema>(std::move(items));
  return push(std::move(key));
}

const Key* Schema::find(std::string_view name) const {
  for (const Key& key : keys_) {
    if (key.name == name)
      return &key;
  }
  return nullptr;
}

std::string Origin::describe() const {
  if (command_line)
    return "command line";
  if (file.empty())
    return "default";
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

Config Config::resolve(const Schema& schema, const std::optional<std::filesystem::path>& file,
                       const std::vector<Override>& overrides, bool require_all) {
  if (!file)
    return resolve_text(schema, "", "", overrides, require_all);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(*file, ec)) {
    throw ConfigError(file->string() + ": configuration file not found");
  }
  std::ifstream in(*file, std::ios::binary);
  if (!in)
    throw ConfigError(file->string() + ": cannot read the configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  Config config = resolve_text(schema, text.str(), file->string(), overrides, require_all);
  config.source_file_ = *file;
  return config;
}

// Resolves TOML tables into Configs: the document's keys, and each table of a
// table_list key against that key's item schema.
struct Builder {
  // A Config of `schema` holding its defaults; `label` is its place for messages.
  static Config defaults(std::shared_ptr<const Schema> schema, std::string label) {
    Config config;
    config.schema_ = std::move(schema);
    config.label_ = std::move(label);
    for (const Key& key : config.schema_->keys())
      config.entries_.push_back(Config::Entry{&key, key.default_value, Origin{}});
    return config;
  }

  static Config::Entry* entry_for(Config& config, std::string_view key_name) {
    for (Config::Entry& e : config.entries_) {
      if (e.key->name == key_name)
        return &e;
    }
    return nullptr;
  }

  // The keys of `table` into `config`; `name` is the file.
  static void apply(Config& config, const toml::table& table, const std::string& name) {
    std::vector<std::pair<std::string, const toml::node*>> leaves;
    flatten(table, "", leaves);
    const std::string prefix = config.label_.empty() ? "" : config.label_ + ".";
    for (const auto& [key_name, node] : leaves) {
      const int line = static_cast<int>(node->source().begin.line);
      const std::string where = name + ":" + std::to_string(line);
      const std::string shown = prefix + key_name;
      Config::Entry* e = entry_for(config, key_name);
      if (!e) {
        throw ConfigError(where + ": unknown key '" + shown + "'" +
                          suggestion(*config.schema_, key_name));
      }
      if (e->key->kind == Kind::table_list) {
        e->value = tables(*e->key, *node, name, where, shown);
      } else {
        auto value = from_toml(*e->key, *node);
        if (!value) {
          throw ConfigError(where + ": " + shown + ": expected " + expected_name(e->key->kind) +
                            ", got " + toml_type_name(*node));
        }
        if (auto problem = check_value(*e->key, *value); !problem.empty()) {
          throw ConfigError(where + ": " + shown + " = " + to_toml_value(*value) + ": " +
                            problem);
        }
        e->value = std::move(value);
      }
      e->origin = Origin{name, line, false};
    }
  }

  // Each table of an array of tables resolved against the key's items.
  static Tables tables(const Key& key, const toml::node& node, const std::string& name,
                       const std::string& where, const std::string& shown) {
    const auto* array = node.as_array();
    if (!array || !array->is_array_of_tables()) {
      throw ConfigError(where + ": " + shown + ": expected " + expected_name(key.kind) +
                        ", got " + toml_type_name(node));
    }
    Tables out;
    for (std::size_t k = 0; k < array->size(); ++k) {
      Config item = defaults(key.items, shown + "[" + std::to_string(k + 1) + "]");
      apply(item, *array->get(k)->as_table(), name);
      require(item, name);
      out.push_back(std::make_shared<const Config>(std::move(item)));
    }
    return out;
  }

  static void require(const Config& config, const std::string& name) {
    const std::string prefix = config.label_.empty() ? "" : config.label_ + ".";
    for (const Config::Entry& e : config.entries_) {
      if (!e.value && !e.key->optional) {
        const std::string where = name.empty() ? "configuration" : name;
        if (!prefix.empty())
          throw ConfigError(where + ": " + config.label_ + ": missing required key '" +
                            e.key->name + "'");
        throw ConfigError(where + ": missing required key '" + e.key->name +
                          "' (set it in a --config file or with --" + e.key->name + ")");
      }
    }
  }
};

Config Config::resolve_text(const Schema& schema, std::string_view toml_text,
                            const std::string& name, const std::vector<Override>& overrides,
                            bool require_all) {
  Config config = Builder::defaults(std::make_shared<const Schema>(schema), "");
  config.source_file_ = name;
  if (!name.empty() || !toml_text.empty()) {
    toml::table table;
    try {
      table = toml::parse(toml_text, name);
    } catch (const toml::parse_error& error) {
      std::ostringstream message;
      message << name << ":" << error.source().begin.line
              << ": invalid TOML: " << error.description();
      throw ConfigError(message.str());
    }
    Builder::apply(config, table, name);
  }

  for (const Override& o : overrides) {
    const std::string option = o.option.empty() ? "--" + o.key : o.option;
    Entry* e = Builder::entry_for(config, o.key);
    if (!e) {
      throw ConfigError("command line: " + option + ": unknown key '" + o.key + "'" +
                        suggestion(*config.schema_, o.key));
    }
    if (e->key->kind == Kind::table_list) {
      throw ConfigError("command line: " + option + ": " + o.key +
                        " is an array of tables, set in the configuration file ([[" + o.key +
                        "]] blocks)");
    }
    auto value = from_text(*e->key, o.value);
    if (!value) {
      throw ConfigError("command line: " + option + " " + o.value + ": expected " +
                        expected_name(e->key->kind));
    }
    if (auto problem = check_value(*e->key, *value); !problem.empty()) {
      throw ConfigError("command line: " + option + " " + o.value + ": " + problem);
    }
    e->value = std::move(value);
    e->origin = Origin{{}, 0, true};
  }

  if (require_all)
    Builder::require(config, name);
  return config;
}

const Config::Entry& Config::entry(std::string_view key) const {
  for (const Entry& e : entries_) {
    if (e.key->name == key)
      return e;
  }
  throw std::logic_error("configuration key not in the schema: " + std::string(key));
}

bool Config::has(std::string_view key) const {
  return entry(key).value.has_value();
}

namespace {
template <class T>
const T& get(const std::optional<Value>& value, std::string_view key) {
  if (!value)
    throw std::logic_error("configuration key has no value: " + std::string(key));
  const T* v = std::get_if<T>(&*value);
  if (!v)
    throw std::logic_error("configuration key read as the wrong kind: " + std::string(key));
  return *v;
}
}  // namespace

bool Config::boolean(std::string_view key) const {
  return get<bool>(entry(key).value, key);
}
std::int64_t Config::integer(std::string_view key) const {
  return get<std::int64_t>(entry(key).value, key);
}
double Config::real(std::string_view key) const {
  return get<double>(entry(key).value, key);
}
const std::string& Config::string(std::string_view key) const {
  return get<std::string>(entry(key).value, key);
}
const std::vector<double>& Config::reals(std::string_view key) const {
  return get<std::vector<double>>(entry(key).value, key);
}
const std::vector<std::string>& Config::strings(std::string_view key) const {
  return get<std::vector<std::string>>(entry(key).value, key);
}
const Tables& Config::tables(std::string_view key) const {
  return get<Tables>(entry(key).value, key);
}
const Origin& Config::origin(std::string_view key) const {
  return entry(key).origin;
}

void Config::fail(std::string_view key, const std::string& message) const {
  const Entry& e = entry(key);
  std::string text = e.origin.describe() + ": " + (label_.empty() ? "" : label_ + ".") +
                     std::string(key);
  if (e.value)
    text += " = " + to_toml_value(*e.value);
  throw ConfigError(text + ": " + message);
}

std::string Config::to_toml() const {
  // Keys without a section first (TOML requires them before any [table]), then each
  // section in the order the schema declares it.
  std::vector<std::string> sections;
  for (const Entry& e : entries_) {
    const auto dot = e.key->name.rfind('.');
    const std::string section = dot == std::string::npos ? "" : e.key->name.substr(0, dot);
    if (std::find(sections.begin(), sections.end(), section) == sections.end()) {
      sections.push_back(section);
    }
  }
  std::stable_partition(sections.begin(), sections.end(),
                        [](const std::string& s) { return s.empty(); });
  std::ostringstream out;
  for (const std::string& section : sections) {
    if (!section.empty())
      out << "\n[" << section << "]\n";
    for (const Entry& e : entries_) {
      if (e.key->kind == Kind::table_list)
        continue;  // after every section, below
      const auto dot = e.key->name.rfind('.');
      const std::string key_section = dot == std::string::npos ? "" : e.key->name.substr(0, dot);
      if (key_section != section)
        continue;
      const std::string leaf = dot == std::string::npos ? e.key->name : e.key->name.substr(dot + 1);
      std::string comment = e.key->help;
      if (!e.key->units.empty())
        comment += " [" + e.key->units + "]";
      if (e.value) {
        out << leaf << " = " << to_toml_value(*e.value);
      } else {
        out << "# " << leaf << (e.key->optional ? " = (not set)" : " = (required, not set)");
      }
      if (!comment.empty())
        out << "  # " << comment;
      out << "\n";
    }
  }
  // Arrays of tables last: a [[name]] header's keys run to the next header.
  for (const Entry& e : entries_) {
    if (e.key->kind != Kind::table_list)
      continue;
    const Tables& items = std::get<Tables>(*e.value);
    out << "\n# " << e.key->name << ": " << e.key->help << (items.empty() ? " (none)" : "")
        << "\n";
    for (const auto& item : items)
      out << "\n[[" << e.key->name << "]]\n" << item->to_toml();
  }
  return out.str();
}

std::optional<Difference> first_difference(
    const Config& a, const Config& b, const std::function<bool(const std::string&)>& compared) {
  // Compared as TOML text, which writes reals in their shortest exact form: equal text,
  // equal value.
  auto text = [](const Config& c, const Key& key) -> std::string {
    if (!c.has(key.name))
      return "(unset)";
    switch (key.kind) {
      case Kind::boolean:
        return to_toml_value(c.boolean(key.name));
      case Kind::integer:
        return to_toml_value(c.integer(key.name));
      case Kind::real:
        return to_toml_value(c.real(key.name));
      case Kind::string:
        return to_toml_value(c.string(key.name));
      case Kind::real_list:
        return to_toml_value(c.reals(key.name));
      case Kind::string_list:
        return to_toml_value(c.strings(key.name));
      case Kind::table_list: {
        std::string all;
        for (const auto& item : c.tables(key.name))
          all += "[[]]\n" + item->to_toml();
        return all;
      }
    }
    return {};
  };
  for (const Key& key : a.schema().keys()) {
    if (!compared(key.name))
      continue;
    std::string value = text(a, key), other = text(b, key);
    if (value != other)
      return Difference{key.name, std::move(value), std::move(other)};
  }
  return std::nullopt;
}

}  // namespace grainflow::config
