#pragma once
// The bundled scenario files (data/scenarios/) for tests that build from the keys as a
// user does.
#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/common/config.h"
#include "grainflow/sph/scenario.h"

namespace grainflow::sph::test {

inline const std::filesystem::path kScenarios =
    std::filesystem::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios";

// A bundled scenario file with the command-line overrides `overrides` (output.file set to
// a name that is never written unless the overrides give one).
inline config::Config resolve_scenario(const std::string& file,
                                       std::vector<config::Override> overrides) {
  overrides.insert(overrides.begin(), {"output.file", "unused.h5", "-o"});
  return config::Config::resolve(scenario_schema(), kScenarios / file, overrides);
}

}  // namespace grainflow::sph::test
