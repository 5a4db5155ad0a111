// Fuzz target: the strict configuration layer against the program's real schemas.
//
// Input: TOML text, optionally followed by a NUL byte and command-line overrides, one
// "key=value" per line. The text is resolved against every subcommand's schema (the
// scenario schema of `simulate` included); an unknown key, a wrong type or a value out of
// range is a ConfigError, as intended. Whenever a resolution succeeds, the resolved
// configuration must survive the trip every output file makes: Config::to_toml() parsed
// again gives the same values and the same text.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.h"
#include "grainflow/common/config.h"
#include "subcommand.h"

namespace {

using grainflow::config::Config;
using grainflow::config::Kind;
using grainflow::config::Override;
using grainflow::config::Schema;
using grainflow::fuzz::check;

const std::vector<Schema>& schemas() {
  static const std::vector<Schema> list = [] {
    using namespace grainflow::tools;
    std::vector<Schema> out;
    for (const Subcommand& command :
         {make_synth_command(), make_correlate_command(), make_plot_command(),
          make_simulate_command(), make_render_command(), make_compare_command(),
          make_info_command(), make_export_command()}) {
      out.push_back(command.schema());
    }
#ifdef GRAINFLOW_CALIBRATE
    out.push_back(make_calibrate_command().schema());
#endif
    return out;
  }();
  return list;
}

std::vector<Override> parse_overrides(std::string_view text) {
  std::vector<Override> out;
  while (!text.empty()) {
    const auto end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    const auto equals = line.find('=');
    if (equals != std::string_view::npos) {
      Override o;
      o.key = std::string(line.substr(0, equals));
      o.value = std::string(line.substr(equals + 1));
      out.push_back(std::move(o));
    }
    if (end == std::string_view::npos)
      break;
    text.remove_prefix(end + 1);
  }
  return out;
}

bool same_value(const Config& a, const Config& b, const grainflow::config::Key& key) {
  if (a.has(key.name) != b.has(key.name))
    return false;
  if (!a.has(key.name))
    return true;
  switch (key.kind) {
    case Kind::boolean:
      return a.boolean(key.name) == b.boolean(key.name);
    case Kind::integer:
      return a.integer(key.name) == b.integer(key.name);
    case Kind::real:
      return a.real(key.name) == b.real(key.name);
    case Kind::string:
      return a.string(key.name) == b.string(key.name);
    case Kind::real_list:
      return a.reals(key.name) == b.reals(key.name);
    case Kind::string_list:
      return a.strings(key.name) == b.strings(key.name);
    case Kind::table_list: {
      const auto& x = a.tables(key.name);
      const auto& y = b.tables(key.name);
      if (x.size() != y.size())
        return false;
      for (std::size_t k = 0; k < x.size(); ++k)
        if (x[k]->to_toml() != y[k]->to_toml())
          return false;
      return true;
    }
  }
  return false;
}

void round_trip(const Schema& schema, const Config& config) {
  const std::string text = config.to_toml();
  Config again;
  try {
    again = Config::resolve_text(schema, text, "resolved.toml", {}, false);
  } catch (const grainflow::ConfigError& error) {
    std::fprintf(stderr, "resolved configuration does not parse back: %s\n%s\n", error.what(),
                 text.c_str());
    check(false, "to_toml() output resolves again");
  }
  for (const auto& key : schema.keys()) {
    if (!same_value(config, again, key)) {
      std::fprintf(stderr, "key %s changed in the round trip\n", key.name.c_str());
      check(false, "to_toml() keeps every value");
    }
  }
  check(again.to_toml() == text, "to_toml() is stable");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const auto nul = input.find('\0');
  const std::string_view toml = input.substr(0, nul);
  const std::vector<Override> overrides = nul == std::string_view::npos
                                              ? std::vector<Override>{}
                                              : parse_overrides(input.substr(nul + 1));
  for (const Schema& schema : schemas()) {
    grainflow::fuzz::expect_user_errors([&] {
      const Config config = Config::resolve_text(schema, toml, "fuzz.toml", overrides, false);
      round_trip(schema, config);
      // The same input with every required key demanded, as a real run resolves it.
      Config::resolve_text(schema, toml, "fuzz.toml", overrides, true);
    });
  }
  return 0;
}
