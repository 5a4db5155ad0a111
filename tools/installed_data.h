#pragma once
// Where an installed `grainflow` finds the files it ships with (the scenarios and demo
// configurations of data/): P/share/grainflow beside P/bin/grainflow, found from the
// program's own location, so that the installed program needs no source tree and runs
// from any folder.

#include <filesystem>
#include <optional>
#include <string>

namespace grainflow::tools {

// P/share/grainflow (holding data/) of the running program, when that folder exists; none
// for a program run from its build tree.
std::optional<std::filesystem::path> installed_data_dir();

// A configuration file named on the command line: `name` when it exists; otherwise, for a
// relative name, the same path under installed_data_dir() ("data/scenarios/silo.toml"),
// when that exists; nullopt when neither does.
std::optional<std::filesystem::path> find_config_file(const std::filesystem::path& name);

// The lines of `grainflow --version`: version, build (git describe, build type) and the
// installed data folder.
std::string version_text();

}  // namespace grainflow::tools
