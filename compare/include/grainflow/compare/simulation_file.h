#pragma once
// An SPH result file (kind "sph", docs/formats.md) as the comparison and the renderer see
// it: the snapshot times, a loader for any snapshot (positions, velocities, volumes m/ρ,
// ids), the wall polylines at any time (rebuilt from the run's stored scenario, so the
// fill shoe is where it was), and the smoothing length h of the run.
//
// Threading: the loader opens the file per call; use it from one thread (HDF5).

#include <filesystem>

#include <optional>

#include "grainflow/compare/comparison.h"
#include "grainflow/compare/external_simulation.h"

namespace grainflow::compare {

// InputError naming the file when it is missing, not an SPH result or holds no snapshot.
// A 3-D run is seen through a glass wall: the particles within the section's half
// thickness of a plane z = position (the camera looks along z at the x–y plane), each
// standing for the area m/(ρ 2 half_thickness); InputError for a 3-D run without a
// section, ConfigError for a section of a 2-D run or across another axis.
SimulationSeries open_simulation(const std::filesystem::path& path,
                                 std::optional<PlaneSection> section = std::nullopt);

}  // namespace grainflow::compare
