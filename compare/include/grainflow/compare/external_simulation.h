#pragma once
// Particle snapshots written by other SPH solvers, as the comparison's SimulationSeries:
//  - a ParaView collection (.pvd) of VTK XML PolyData/UnstructuredGrid files (.vtp/.vtu,
//    as DualSPHysics and SPHinXsys write them), each DataSet's timestep its time;
//  - VTK files or CSV files, one per snapshot, named by a printf pattern or a glob
//    (text_table.h), their times from a `time` column or from `times`/`interval`.
// Read per particle: the position (VTK Points; CSV x, y[, z]), the velocity (a point-data
// array named Vel, Velocity, V or U, or scalar arrays / CSV columns vx, vy[, vz] or u, v[,
// w]), optionally an id (id, idp, ids, particle_id) and the volume (volume, or mass and
// density/rho/rhop). Names in any case; SI units, or mm and mm/s where a CSV header says
// so in brackets. Walls are not read.
//
// The camera plane is two of the solver's axes (`plane`, x-y by default, x-z for a
// DualSPHysics 2-D run). A 3-D run is cut by a section: the particles within
// `half_thickness` of the plane at `position` along the third axis, each standing for the
// area volume / (2 half_thickness) in it.
//
// Particles are followed between snapshots by id (linear in time, as for grainflow's own
// runs); without ids the comparison takes the snapshot nearest in time (comparison.h).
//
// Threading: the loader reads files; one call at a time.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grainflow/compare/comparison.h"

namespace grainflow::compare {

struct PlaneSection {
  int axis = 2;                             // 0, 1, 2: the plane is normal to x, y or z
  double position = 0, half_thickness = 0;  // [m]
};

// "z=0.01,0.002" (axis=position,half_thickness in m). ConfigError naming the text.
PlaneSection parse_section(std::string_view text);

struct ExternalSimulationParams {
  std::array<int, 2> plane{0, 1};          // the solver axes seen as the camera's x and y
  std::optional<PlaneSection> section;     // for a 3-D run
  std::vector<double> times;               // one per file, where the files carry no time, or
  std::optional<double> interval;          // the time between snapshots [s] from
  double start_time = 0;                   // the first one's [s]
  std::optional<double> spacing;           // the initial particle spacing dp [m]
  std::optional<double> smoothing_length;  // h of the resampling [m]; default 1.2 dp
};

// `input`: a .pvd, a .vtp/.vtu/.csv file, or a pattern of them. InputError naming the
// file and the column or array (no velocity, a file the collection names that is
// missing, a 3-D run without a section); ConfigError naming what must be given (the
// times, the spacing or h, the volumes).
SimulationSeries open_external_simulation(const std::string& input,
                                          const ExternalSimulationParams& params);

}  // namespace grainflow::compare
