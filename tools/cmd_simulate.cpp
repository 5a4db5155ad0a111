// `grainflow simulate`: runs an SPH scenario (data/scenarios/*.toml) and writes HDF5
// snapshots, an XDMF sidecar and a CSV time series.
#include <iostream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {

namespace {

void add_shorthands(CLI::App& app, std::vector<config::Override>& overrides) {
  app.add_flag_callback(
         "--resume",
         [&overrides] {
           overrides.push_back({"restart.resume", "true", "--resume"});
         },
         "Continue an interrupted run in its output file (sets restart.resume)")
      ->group("Shorthands");
}

void run_simulate(const config::Config& config) {
  const sph::Scenario scenario = sph::build_scenario(config);
  const sph::RunOptions options = sph::run_options(config);
  RunFiles files(config);
  // A resumed run with its file reads that file, not the restart file.
  if (options.restart_file && !(options.resume && std::filesystem::exists(options.output)))
    files.input("restart.file", *options.restart_file);
  files.output("output.file", options.output);
  files.output("the XDMF sidecar of output.file", sidecar_path(options.output, ".xmf"));
  files.output("output.series", options.series);
  files.check();
  const OutputLock lock({options.output, sidecar_path(options.output, ".xmf"),
                         std::filesystem::path(options.series)});
  for (const std::string& warning : scenario.warnings)
    log::warn(warning);
  std::cerr << "grainflow: " << scenario.type << ", " << scenario.particles.size()
            << " particles, dx = " << scenario.setup.params.spacing
            << " m, to t = " << scenario.end_time << " s\n";
  sph::RunSummary s;
  try {
    s = sph::run_simulation(scenario, config, options);
  } catch (const Interrupted& e) {
    throw Interrupted(std::string(e.what()) + "; rerun with --resume to continue");
  }
  if (s.already_complete) {
    std::cout << options.output.string() << " is complete (" << s.snapshots << " snapshots, "
              << s.steps << " steps to t = " << s.time << " s): nothing to resume\n";
    return;
  }
  std::cout << "wrote " << options.output.string() << " (" << s.snapshots << " snapshots, "
            << s.steps << " steps to t = " << s.time << " s, " << s.particles
            << " particles left)\n"
            << "wrote " << options.series.string() << "\n";
  // Per metre of depth in plane strain, the whole body's in axisymmetry and 3-D.
  const bool ring = scenario.setup.params.geometry != sph::Geometry::plane_strain;
  if (s.discharged_mass > 0.0)
    std::cout << (scenario.gauge.active ? "spilled past the plate's ends " : "discharged ")
              << s.discharged_mass << (ring ? " kg\n" : " kg/m\n");
  if (options.flow_window)
    std::cout << "discharge rate " << s.flow_rate << (ring ? " kg/s" : " kg/(m s)")
              << " from t = " << options.flow_window->first << " to " << options.flow_window->second
              << " s\n";
  if (scenario.gauge.active)
    std::cout << "die fill ratio " << s.gauge_fill_ratio << ", largest fall speed in the die "
              << s.max_gauge_fall_speed << " m/s\n";
  if (s.wall_corrections > 0)
    std::cout << "the walls' safeguard put particles back " << s.wall_corrections
              << " times (a particle of the bulk found behind a wall; "
                 "docs/sph.md)\n";
}

}  // namespace

Subcommand make_simulate_command() {
  Subcommand command;
  command.name = "simulate";
  command.summary = "Simulate granular flow with SPH (column collapse, die filling, silo)";
  command.description =
      "Runs an SPH scenario (2-D plane strain, axisymmetric or 3-D) with a Drucker-Prager or\n"
      "Krieg-type material and writes HDF5 snapshots with an XDMF sidecar (ParaView) and a\n"
      "CSV time series.\n"
      "Every key of the scenario file is also an option. Examples:\n"
      "  grainflow simulate --config data/scenarios/column_collapse.toml -o run.h5\n"
      "  grainflow simulate --config data/scenarios/silo_discharge.toml -o silo.h5 \\\n"
      "      --restart.file silo_first.h5\n"
      "A killed or interrupted run continues from its last snapshot with the same command\n"
      "line and --resume.";
  command.schema = sph::scenario_schema;
  command.add_shorthands = add_shorthands;
  command.run = run_simulate;
  return command;
}

}  // namespace grainflow::tools
