#pragma once
// Strict, typed configuration shared by every subcommand and by the SPH scenario files.
//
// A Schema declares every key a command understands (dotted name "section.key", kind,
// default, range, choices, units, help). A Config is resolved in three layers:
// the schema's defaults, then a TOML file, then command-line overrides ("key=value"
// strings). Resolution is strict: an unknown key, a wrong type, a value out of range or
// not among the choices, or a missing required key throws ConfigError with one message
// naming the file, the line and the key. Config::to_toml() writes the fully resolved
// configuration with every default, which is stored in every output file.
//
// Threading: a resolved Config is immutable and may be read from any thread.

#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace grainflow::config {

// table_list: an array of tables ([[section.key]] in TOML), each resolved against the
// key's own schema of items; set in a configuration file only, not on the command line.
enum class Kind { boolean, integer, real, string, real_list, string_list, table_list };

class Config;
class Schema;
struct Builder;
using Tables = std::vector<std::shared_ptr<const Config>>;

using Value = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                           std::vector<std::string>, Tables>;

struct Key {
  std::string name;  // "section.key"; at most one dot-separated level of sections is typical
  Kind kind = Kind::real;
  std::string help;
  std::optional<Value> default_value;    // none and !optional: the key is required
  bool optional = false;                 // may be left unset (no default, not required)
  std::optional<double> min, max;        // numeric bounds, inclusive (also for list elements);
                                         // integers without one stay within 32 bits
  bool min_exclusive = false;            // min is a strict bound ("> 0")
  std::vector<std::string> choices;      // allowed strings, if not empty
  std::string units;                     // for help and --print-config ("px", "m/s", ...)
  std::string cli_alias;                 // extra option names, CLI11 syntax ("-o,--output")
  std::optional<std::size_t> list_size;  // exact length for lists, if fixed
  std::shared_ptr<const Schema> items;   // table_list: the keys of each table (no dots)
};

class Schema {
 public:
  Schema& add(Key key);
  // Shorthands for the common cases; the returned Key can be adjusted further.
  Key& real(std::string name, double def, std::string help, std::string units = {});
  Key& integer(std::string name, std::int64_t def, std::string help, std::string units = {});
  Key& boolean(std::string name, bool def, std::string help);
  Key& string(std::string name, std::string def, std::string help);
  Key& choice(std::string name, std::string def, std::vector<std::string> choices,
              std::string help);
  Key& required(std::string name, Kind kind, std::string help, std::string units = {});
  Key& optional(std::string name, Kind kind, std::string help, std::string units = {});
  // An array of tables whose keys `items` declares (dotless names); empty by default.
  Key& tables(std::string name, Schema items, std::string help);

  const Key* find(std::string_view name) const;
  // A deque, so that the Key& returned by add functions stays valid as more are added.
  const std::deque<Key>& keys() const { return keys_; }

 private:
  Key& push(Key key);
  std::deque<Key> keys_;
};

// Where a value came from, for error messages: "run.toml:12", "command line", "default".
struct Origin {
  std::string file;  // empty for defaults and the command line
  int line = 0;
  bool command_line = false;
  std::string describe() const;
};

struct Override {
  std::string key;
  std::string value;   // parsed according to the key's kind
  std::string option;  // the option as typed ("--fps"), for messages
};

class Config {
 public:
  // Throws ConfigError (file, line, key) on any problem.
  // `require_all = false` leaves required keys unset instead of failing (for
  // --print-config, which then shows them as required and not set).
  static Config resolve(const Schema& schema, const std::optional<std::filesystem::path>& file,
                        const std::vector<Override>& overrides = {}, bool require_all = true);
  // Resolves from TOML text already in memory (`name` is used in messages, and is the
  // source_file() whose folder the configuration's relative paths lead from).
  static Config resolve_text(const Schema& schema, std::string_view toml_text,
                             const std::string& name, const std::vector<Override>& overrides = {},
                             bool require_all = true);

  bool has(std::string_view key) const;
  bool boolean(std::string_view key) const;
  std::int64_t integer(std::string_view key) const;
  double real(std::string_view key) const;
  const std::string& string(std::string_view key) const;
  const std::vector<double>& reals(std::string_view key) const;
  const std::vector<std::string>& strings(std::string_view key) const;
  const Tables& tables(std::string_view key) const;
  const Origin& origin(std::string_view key) const;

  // For checks that involve several keys: throws ConfigError naming the key and where it
  // was set ("run.toml:7: facet.width = 600: larger than the region of interest (512 px)").
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  // For a table of a table_list: its place, "rig.walls[2]", which fail() and the
  // messages of its keys put before the key's name.
  const std::string& label() const { return label_; }

  // The fully resolved configuration as TOML, every key with its value and a comment.
  std::string to_toml() const;

  const Schema& schema() const { return *schema_; }
  // The TOML file it was resolved from (empty without one): an input of the run, which
  // no output may overwrite.
  const std::filesystem::path& source_file() const { return source_file_; }

 private:
  struct Entry {
    const Key* key = nullptr;
    std::optional<Value> value;
    Origin origin;
  };
  const Entry& entry(std::string_view key) const;
  friend struct Builder;  // resolves TOML tables into Configs (config.cpp)
  std::shared_ptr<const Schema> schema_;  // a copy: the Config never dangles
  std::vector<Entry> entries_;            // in schema order
  std::string label_;                     // "" for a whole configuration
  std::filesystem::path source_file_;
};

// A key whose value differs between two configurations of one schema.
struct Difference {
  std::string key;
  std::string value, other_value;  // as TOML text; "(unset)" for a key without a value
};

// Levenshtein distance between two names, for "did you mean" on an unknown key or
// subcommand.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The first key, in schema order, whose value differs between `a` and `b` (both resolved
// from the same schema), among the keys `compared` accepts; nullopt when they agree. For
// checking that a restart or a resumed run continues the run that wrote a file.
std::optional<Difference> first_difference(const Config& a, const Config& b,
                                           const std::function<bool(const std::string&)>& compared);

std::string kind_name(Kind kind);
// A value as TOML source text ("1.5", "\"a\"", "[1, 2]").
std::string to_toml_value(const Value& value);

}  // namespace grainflow::config
