#pragma once
// Running a scenario to its end time with output: HDF5 snapshots (every N steps and/or
// every Δt of simulated time; layout in docs/formats.md), an XDMF sidecar so ParaView
// animates the particles, a CSV time series, a progress line on stderr, and restart
// from any snapshot. A restarted run reproduces the uninterrupted one bitwise: a
// snapshot holds the complete state (including the accelerations of the last step).
// A killed or interrupted run can also be resumed in its own output file: it continues
// from the last snapshot there, appending to the same file and time series, which end
// up as the uninterrupted run would have written them.
//
// Threading: one run per thread; the solver parallelises internally.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "grainflow/common/config.h"
#include "grainflow/sph/scenario.h"

namespace grainflow::sph {

// 2: each snapshot's interleaved `xy` and `velocity` for XDMF (no `zeros`); readers take 1 too.
inline constexpr int kResultFormatVersion = 2;

struct RunOptions {
  std::filesystem::path output;     // HDF5 result file
  std::filesystem::path series;     // CSV time series
  std::int64_t snapshot_every = 0;  // steps, 0: off
  double snapshot_interval = 0.0;   // simulated seconds, 0: off
  std::int64_t series_every = 20;   // steps between CSV rows
  std::optional<std::filesystem::path> restart_file;
  std::int64_t restart_snapshot = -1;  // -1: the last
  // Continue `output` from its last snapshot (restart.* are then not read); without the
  // file, or with no finished snapshot in it, start anew.
  bool resume = false;
  int threads = 0;  // 0: the OpenMP default
  // [t0, t1] of output.flow_window: the mean discharge rate over it goes into the summary
  // and the result file's root attribute flow_rate.
  std::optional<std::pair<double, double>> flow_window;
  bool progress = true;
};

struct RunSummary {
  double time = 0.0;
  std::int64_t steps = 0;
  std::size_t snapshots = 0;
  std::size_t particles = 0;
  double discharged_mass = 0.0;       // [kg/m]; axisymmetric: [kg]
  double gauge_fill_ratio = 0.0;      // mass in the gauge region / its capacity
  double max_gauge_fall_speed = 0.0;  // largest downward speed in the gauge region [m/s]
  double flow_rate = 0.0;             // mean discharge rate over the window [kg/(m s)]; [kg/s]
  double wall_seconds = 0.0;
  std::int64_t wall_corrections = 0;
  bool already_complete = false;  // resume found the run finished and did nothing
};

// Options from the output.* and restart.* keys of a scenario configuration.
RunOptions run_options(const config::Config& config);

// Runs `scenario` (built from `config`) and writes the outputs. Throws OutputError,
// InputError (restart file; with resume, an output file that is not an SPH result, is
// corrupt or whose time series cannot be continued), ConfigError (a restart of another
// scenario, or a resume of a run with another configuration, naming the first key that
// differs) or Interrupted (SIGINT, after writing a final snapshot).
//
// Resume: the snapshot to continue from is the last one, or the one before a failure
// snapshot; snapshots after it (and one a kill left half-written) are removed, and so
// are the time-series rows after its step. A snapshot written on SIGINT is off the
// schedule: its state is read and the snapshot removed, so that the file continues as
// the uninterrupted run's. Every key but solver.threads, solver.neighbour_skin,
// restart.resume and output.file must have the value it had in the first run.
RunSummary run_simulation(const Scenario& scenario, const config::Config& config,
                          const RunOptions& options);

struct Snapshot {
  Particles particles;
  double time = 0.0;
  std::int64_t step = 0;
  double discharged_mass = 0.0;
  std::string config_toml;        // the configuration of the run that wrote it
  std::vector<double> gas_state;  // the gas phase's (gas.h), empty when it was off
  std::size_t count = 0;          // snapshots in the file
};

// Reads snapshot `index` (-1: the last) of a result file.
Snapshot read_snapshot(const std::filesystem::path& file, std::int64_t index);

}  // namespace grainflow::sph
