#pragma once
// How a subcommand plugs into the `grainflow` program. main.cpp turns every key of the
// schema into a command-line option (--section.key VALUE, plus the key's cli_alias),
// adds --config FILE and --print-config, resolves the configuration strictly and calls
// run(). Subcommands hold no algorithm: they read the Config and call the libraries.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "grainflow/common/config.h"

namespace grainflow::tools {

struct Subcommand {
  std::string name;
  std::string summary;      // one line for `grainflow --help`
  std::string description;  // a paragraph for `grainflow <name> --help`
  std::function<config::Schema()> schema;
  // Key set by a positional argument ("input.file" for `grainflow info FILE`), if any.
  std::string positional_key;
  // Extra shorthand options that expand into overrides (e.g. --facet 32x32 sets
  // facet.width and facet.height). Called before parsing; push overrides from callbacks.
  std::function<void(CLI::App&, std::vector<config::Override>&)> add_shorthands;
  // Does the work. Throws grainflow::Error (ConfigError, InputError, ...) on bad input.
  std::function<void(const config::Config&)> run;
};

// One factory per subcommand, each in its own cmd_<name>.cpp.
Subcommand make_synth_command();
Subcommand make_correlate_command();
Subcommand make_info_command();
Subcommand make_simulate_command();
Subcommand make_plot_command();
Subcommand make_render_command();
Subcommand make_compare_command();
Subcommand make_export_command();
#ifdef GRAINFLOW_CALIBRATE
Subcommand make_calibrate_command();  // built where NLopt is found
#endif

}  // namespace grainflow::tools
