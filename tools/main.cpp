// The `grainflow` program: parses the command line, resolves each subcommand's
// configuration strictly, and reports errors on one line with a documented exit code.

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "grainflow/common/error.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/version.h"
#include "installed_data.h"
#include "subcommand.h"

namespace {

using grainflow::config::Key;
using grainflow::config::Kind;
using grainflow::config::Override;
using grainflow::tools::Subcommand;

std::vector<Subcommand> all_subcommands() {
  using namespace grainflow::tools;
  std::vector<Subcommand> list;
  list.push_back(make_synth_command());
  list.push_back(make_correlate_command());
  list.push_back(make_plot_command());
  list.push_back(make_simulate_command());
  list.push_back(make_render_command());
  list.push_back(make_compare_command());
#ifdef GRAINFLOW_CALIBRATE
  list.push_back(make_calibrate_command());
#endif
  list.push_back(make_export_command());
  list.push_back(make_info_command());
  return list;
}

std::string option_help(const Key& key) {
  std::string help = key.help;
  if (!key.units.empty())
    help += " [" + key.units + "]";
  if (!key.choices.empty()) {
    std::string list;
    for (const auto& c : key.choices)
      list += (list.empty() ? "" : "|") + c;
    help += " {" + list + "}";
  }
  if (key.default_value) {
    help += " (default " + grainflow::config::to_toml_value(*key.default_value) + ")";
  } else if (!key.optional) {
    help += " (required)";
  }
  return help;
}

// Per subcommand: the raw strings of every key given on the command line.
struct Bound {
  Subcommand command;
  CLI::App* app = nullptr;
  std::string config_file;
  bool print_config = false;
  std::map<std::string, std::string> raw;  // key -> value as typed
  std::vector<std::pair<std::string, CLI::Option*>> options;
  std::string positional;
  CLI::Option* positional_option = nullptr;
  std::vector<Override> shorthands;
};

void bind(CLI::App& root, Bound& b) {
  b.app = root.add_subcommand(b.command.name, b.command.summary);
  b.app->footer(b.command.description);
  // A relative name not found here is looked up in the installed data folder, so that
  // "--config data/scenarios/silo_discharge.toml" works from any folder.
  b.app
      ->add_option("-c,--config", b.config_file,
                   "TOML configuration file (a relative name not found in the working folder "
                   "is looked up in the installed data folder, see --version)")
      ->transform(CLI::Validator(
          [](std::string& name) {
            const auto found = grainflow::tools::find_config_file(name);
            if (!found)
              return "File does not exist: " + name;
            if (found->string() != name) {
              grainflow::log::info("--config ", name, ": read from the installed ",
                                   found->string());
              name = found->string();
            }
            return std::string();
          },
          "FILE"));
  b.app->add_flag("--print-config", b.print_config,
                  "Print the fully resolved configuration (every key, every default) and exit");
  if (!b.command.positional_key.empty()) {
    b.positional_option =
        b.app->add_option(b.command.positional_key, b.positional,
                          option_help(*b.command.schema().find(b.command.positional_key)));
  }
  const grainflow::config::Schema schema = b.command.schema();
  for (const Key& key : schema.keys()) {
    // An array of tables is set in the configuration file only.
    if (key.name == b.command.positional_key || key.kind == Kind::table_list)
      continue;
    std::string names = "--" + key.name;
    if (!key.cli_alias.empty())
      names = key.cli_alias + "," + names;
    CLI::Option* option = b.app->add_option(names, b.raw[key.name], option_help(key));
    option->type_name(key.kind == Kind::boolean   ? "BOOL"
                      : key.kind == Kind::integer ? "INT"
                      : key.kind == Kind::real    ? "NUM"
                      : key.kind == Kind::string  ? "TEXT"
                                                  : "LIST");
    option->group(key.name.find('.') == std::string::npos
                      ? "Options"
                      : "[" + key.name.substr(0, key.name.rfind('.')) + "]");
    b.options.emplace_back(key.name, option);
  }
  if (b.command.add_shorthands)
    b.command.add_shorthands(*b.app, b.shorthands);
}

int run(Bound& b) {
  std::vector<Override> overrides = b.shorthands;
  for (const auto& [key, option] : b.options) {
    if (option->count() > 0)
      overrides.push_back({key, b.raw[key], option->get_name()});
  }
  if (b.positional_option && b.positional_option->count() > 0) {
    overrides.push_back({b.command.positional_key, b.positional, b.command.positional_key});
  }
  std::optional<std::filesystem::path> file;
  if (!b.config_file.empty())
    file = b.config_file;
  const auto config =
      grainflow::config::Config::resolve(b.command.schema(), file, overrides, !b.print_config);
  if (b.print_config) {
    std::cout << "# grainflow " << grainflow::version_string << " " << b.command.name
              << " configuration\n"
              << config.to_toml();
    return 0;
  }
  b.command.run(config);
  return 0;
}

// For `grainflow frobnicate`: CLI11 only says that a subcommand is required. The first
// word that is not an option, when it names no subcommand, is named with the nearest one.
std::optional<std::string> unknown_subcommand(int argc, char** argv,
                                              const std::vector<std::unique_ptr<Bound>>& bound) {
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-')
      continue;  // the program's own options (-v, -q) take no value
    std::string nearest, names;
    std::size_t best = std::string::npos;
    for (const auto& b : bound) {
      if (b->command.name == word)
        return std::nullopt;
      names += (names.empty() ? "" : ", ") + b->command.name;
      const std::size_t d = grainflow::config::edit_distance(word, b->command.name);
      if (d < best) {
        best = d;
        nearest = b->command.name;
      }
    }
    return "unknown subcommand '" + word + "' (did you mean '" + nearest +
           "'? the subcommands are " + names + "; see --help)";
  }
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"grainflow " + std::string(grainflow::version_string) +
               ": digital speckle photography and SPH simulation of granular flow"};
  app.set_version_flag("--version", grainflow::tools::version_text());
  app.require_subcommand(1);
  app.fallthrough();  // -v and -q also work after the subcommand
  int verbosity = 0;
  bool quiet = false;
  app.add_flag("-v,--verbose", verbosity, "More log output on stderr (repeat for more)");
  app.add_flag("-q,--quiet", quiet, "Only warnings and errors on stderr; no progress line");
  app.footer(
      "Each subcommand takes --config FILE.toml; every key can also be given as --section.key.\n"
      "Exit codes: 0 ok, 1 internal error, 2 bad command line or configuration,\n"
      "3 bad input data, 4 cannot write output, 130 interrupted.");

  std::vector<std::unique_ptr<Bound>> bound;
  for (auto& command : all_subcommands()) {
    bound.push_back(std::make_unique<Bound>());
    bound.back()->command = std::move(command);
    bind(app, *bound.back());
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success))
      return app.exit(error);  // --help, --version
    if (const auto unknown = unknown_subcommand(argc, argv, bound)) {
      std::fprintf(stderr, "grainflow: error: %s\n", unknown->c_str());
      return static_cast<int>(grainflow::ExitCode::usage);
    }
    // One line like every other error; CLI11's message names the option.
    std::fprintf(stderr, "grainflow: error: %s (see --help)\n", error.what());
    return static_cast<int>(grainflow::ExitCode::usage);
  }
  grainflow::log::set_level(quiet           ? grainflow::log::Level::warning
                            : verbosity > 0 ? grainflow::log::Level::debug
                                            : grainflow::log::Level::info);
  grainflow::install_interrupt_handler();
  // Past a file-size limit (ulimit -f) write() then fails with EFBIG, which is reported as
  // an output error naming the file (exit code 4), instead of SIGXFSZ killing the run
  // with a half-written file and no message.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    for (auto& b : bound) {
      if (b->app->parsed())
        return run(*b);
    }
  } catch (const grainflow::Error& error) {
    std::fprintf(stderr, "grainflow: error: %s\n", error.what());
    return static_cast<int>(error.code());
  } catch (const std::exception& error) {
    std::fprintf(stderr, "grainflow: internal error: %s\n", error.what());
    return static_cast<int>(grainflow::ExitCode::internal);
  }
  return static_cast<int>(grainflow::ExitCode::usage);
}
