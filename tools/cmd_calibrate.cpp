// `grainflow calibrate`: material parameters of a scenario identified from a measured
// velocity field (compare/calibrate.h).

#include <cmath>
#include <cstdio>
#include <iostream>

#include "alignment_keys.h"
#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/compare/calibrate.h"
#include "grainflow/compare/measurement.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema calibrate_schema() {
  config::Schema s;
  s.required("scenario.file", Kind::string, "The scenario to simulate (a `simulate` TOML file)")
      .cli_alias = "--scenario";
  s.optional("scenario.set", Kind::string_list,
             "Scenario keys set on top of the file, \"key=value\" each (e.g. \"time.end=0.1\")");
  s.required("measurement.file", Kind::string, "The measured flow: a grainflow DIC result (.h5)")
      .cli_alias = "--dic";
  s.required("output.file", Kind::string,
             "Calibration file: every evaluation and the result (HDF5)")
      .cli_alias = "-o,--output";
  s.optional("output.simulation", Kind::string,
             "Simulation file of the best parameters (default: output.file's name + _best.h5)");
  s.optional("output.plot", Kind::string,
             "PNG of the objective along each parameter (default: output.file's name + "
             "_objective.png)");
  s.boolean("restart.resume", false,
            "Continue the calibration in output.file: recorded evaluations are replayed, not "
            "simulated");

  config::Schema parameter;
  parameter.required("key", Kind::string, "A real-valued scenario key (material.friction_angle)");
  parameter.required("lower", Kind::real, "Lower bound, in the key's units");
  parameter.required("upper", Kind::real, "Upper bound, in the key's units");
  parameter.required("start", Kind::real, "Start of the optimiser, within the bounds");
  s.tables("parameters", std::move(parameter),
           "The parameters to identify ([[parameters]] blocks: key, lower, upper, start)");
  s.optional("objective.stages", Kind::real_list,
             "The measurement's stages (indices from 0) compared (default: every one)");
  auto& window = s.integer("objective.window", 1,
                           "Consecutive stages whose mean velocities are compared as one (1: "
                           "each stage alone; more for a flow whose particle-scale motion is "
                           "chaotic, docs/validation.md)");
  window.min = 1;
  window.max = 1000000;

  auto& tolerance = s.real("optimiser.tolerance", 1e-3,
                           "Stop when BOBYQA's steps are below this share of each parameter's "
                           "bounds");
  tolerance.min = 0;
  tolerance.min_exclusive = true;
  tolerance.max = 0.5;
  auto& step = s.real("optimiser.initial_step", 0.25,
                      "BOBYQA's first step, as a share of each parameter's bounds (wide: its "
                      "first models then span the small bumps of a particle run's objective)");
  step.min = 0;
  step.min_exclusive = true;
  step.max = 0.5;
  auto& budget = s.integer("optimiser.max_evaluations", 100,
                           "Evaluations (simulations) the optimiser may spend");
  budget.min = 1;
  budget.max = 100000;
  auto& polish = s.integer("optimiser.polish_steps", 3,
                           "Gauss-Newton steps from BOBYQA's optimum, each kept where it lowers "
                           "the objective (0: none)");
  polish.min = 0;
  polish.max = 100;
  auto& curvature = s.real("uncertainty.step", 0.02,
                           "Central-difference step of the Jacobian at the optimum, as a share "
                           "of each parameter's bounds");
  curvature.min = 0;
  curvature.min_exclusive = true;
  curvature.max = 0.25;
  auto& profile = s.integer("uncertainty.profile_points", 9,
                            "Evaluations along each parameter's bounds for the plot (0: none)");
  profile.min = 0;
  profile.max = 1000;
  auto& parallel = s.integer("uncertainty.parallel_runs", 1,
                             "Simulations at once for the Jacobian's stencil and the profile, "
                             "whose runs are independent (each with its own solver.threads; the "
                             "result is the same bits as one after another)");
  parallel.min = 1;
  parallel.max = 64;

  add_alignment_keys(s);
  add_grid_keys(s);
  add_named_region_keys(s);
  return s;
}

// The keys that do not change a calibration's result: a resume may give them anew.
bool is_result_key(const std::string& key) {
  return key != "optimiser.max_evaluations" && key != "restart.resume" &&
         key != "uncertainty.parallel_runs" && key.rfind("output.", 0) != 0;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

std::filesystem::path beside(const std::filesystem::path& output, const std::string& suffix) {
  std::filesystem::path p = output;
  p.replace_filename(output.stem().string() + suffix);
  return p;
}

void add_shorthands(CLI::App& app, std::vector<config::Override>& overrides) {
  app.add_flag_callback(
         "--resume",
         [&overrides] {
           overrides.push_back({"restart.resume", "true", "--resume"});
         },
         "Continue an interrupted calibration in its output file (sets restart.resume)")
      ->group("Shorthands");
}

void run_calibrate(const config::Config& c) {
  compare::CalibrationParams p;
  p.scenario_file = c.string("scenario.file");
  if (c.has("scenario.set")) {
    for (const std::string& item : c.strings("scenario.set")) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0)
        c.fail("scenario.set", "'" + item + "': expected key=value");
      p.scenario_overrides.push_back(
          {item.substr(0, eq), item.substr(eq + 1), "scenario.set '" + item + "'"});
    }
  }
  for (const auto& t : c.tables("parameters")) {
    compare::CalibrationParameter q{t->string("key"), t->real("lower"), t->real("upper"),
                                    t->real("start")};
    if (!(q.lower < q.upper))
      t->fail("upper", "the bounds [" + number(q.lower) + ", " + number(q.upper) +
                           "] are not an interval lower < upper");
    if (!(q.start >= q.lower && q.start <= q.upper))
      t->fail("start",
              "outside the bounds [" + number(q.lower) + ", " + number(q.upper) + "] of " + q.key);
    for (const auto& o : p.scenario_overrides) {
      if (o.key == q.key)
        t->fail("key", q.key + " is also set by scenario.set: give one of the two");
    }
    p.parameters.push_back(q);
  }
  if (p.parameters.empty())
    c.fail("parameters",
           "no parameter to identify: give [[parameters]] blocks (key, lower, "
           "upper, start)");
  if (c.has("objective.stages")) {
    for (const double s : c.reals("objective.stages")) {
      if (!(s >= 0 && s == std::floor(s) && s < 1e9))
        c.fail("objective.stages", number(s) + " is not a stage index (0, 1, 2, ...)");
      p.stages.push_back(static_cast<std::size_t>(s));
    }
  }
  p.window = c.integer("objective.window");
  p.tolerance = c.real("optimiser.tolerance");
  p.initial_step = c.real("optimiser.initial_step");
  p.max_evaluations = c.integer("optimiser.max_evaluations");
  p.curvature_step = c.real("uncertainty.step");
  p.polish_steps = c.integer("optimiser.polish_steps");
  p.profile_points = c.integer("uncertainty.profile_points");
  p.parallel_runs = c.integer("uncertainty.parallel_runs");
  if (p.profile_points == 1)
    c.fail("uncertainty.profile_points", "0 (no plot) or at least 2");
  p.output = c.string("output.file");
  p.best_simulation = c.has("output.simulation")
                          ? std::filesystem::path(c.string("output.simulation"))
                          : beside(p.output, "_best.h5");
  p.plot = c.has("output.plot") ? std::filesystem::path(c.string("output.plot"))
                                : beside(p.output, "_objective.png");
  if (p.profile_points == 0)
    p.plot.clear();
  p.resume = c.boolean("restart.resume");
  p.config_toml = c.to_toml();
  p.check_stored_config = [&c, &p](const std::string& stored) {
    const config::Config before =
        config::Config::resolve_text(c.schema(), stored, p.output.string());
    if (const auto d = config::first_difference(before, c, is_result_key)) {
      c.fail(d->key, "cannot resume " + p.output.string() + ": " + d->key + " was " + d->value +
                         " in the calibration begun, " + d->other_value +
                         " now (only optimiser.max_evaluations, uncertainty.parallel_runs and "
                         "output.* may differ)");
    }
  };

  RunFiles files(c);
  files.input("scenario.file", p.scenario_file);
  files.input("measurement.file", c.string("measurement.file"));
  files.output("output.file", p.output);
  files.output("output.simulation", p.best_simulation);
  files.output("the XDMF sidecar of output.simulation", sidecar_path(p.best_simulation, ".xmf"));
  files.output("the time series of output.simulation", sidecar_path(p.best_simulation, ".csv"));
  files.output("output.plot", p.plot);
  if (c.has("region.mask"))
    files.input("region.mask", c.string("region.mask"));
  if (c.has("region.masks")) {
    for (const std::string& entry : c.strings("region.masks")) {
      const auto eq = entry.find('=');
      if (eq != std::string::npos)
        files.input("region.masks", entry.substr(eq + 1));
    }
  }
  files.check();

  compare::MeasurementSeries dic = compare::open_dic_result(c.string("measurement.file"));
  p.comparison.alignment = alignment_from_keys(c, dic);
  grid_params_from_keys(c, dic, 0.0, p.comparison);  // 0: each run's own h
  // With named regions each weighs alike in the objective (calibrate.h).
  named_regions_from_keys(c, dic, p.comparison);
  // Its objective is the same in either axes; its differences stay in image axes, as its
  // file documents them.
  p.comparison.axes = compare::OutputAxes::image;

  const OutputLock lock(p.output);
  const compare::CalibrationResult r = compare::calibrate(dic, p);
  if (r.already_complete) {
    std::cout << p.output.string() << " is complete (" << r.evaluations
              << " evaluations): nothing to resume\n";
  }
  std::printf("%s after %zu evaluations (%s), %zu Gauss-Newton step%s kept: objective %.6g\n",
              r.converged ? "calibrated" : "not converged", r.evaluations, r.stop_reason.c_str(),
              r.polish_steps, r.polish_steps == 1 ? "" : "s", r.objective);
  const std::size_t n = p.parameters.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (r.converged && !std::isfinite(r.sigma[k]))
      std::printf("  %s = %.6g (not determined by the measurement)\n", p.parameters[k].key.c_str(),
                  r.best[k]);
    else if (r.converged && std::isnan(r.sigma_measurement[k]))
      std::printf("  %s = %.6g +- %.3g (residual; the measurement gives no uncertainty)\n",
                  p.parameters[k].key.c_str(), r.best[k], r.sigma[k]);
    else if (r.converged)
      std::printf("  %s = %.6g +- %.3g (residual %.3g, measurement noise %.3g)\n",
                  p.parameters[k].key.c_str(), r.best[k], r.sigma[k], r.sigma_residual[k],
                  r.sigma_measurement[k]);
    else
      std::printf("  %s = %.6g (best so far)\n", p.parameters[k].key.c_str(), r.best[k]);
  }
  if (r.converged) {
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b)
        std::printf("  correlation %s, %s: %.3f\n", p.parameters[a].key.c_str(),
                    p.parameters[b].key.c_str(), r.correlation[a * n + b]);
    }
    std::printf(
        "  residual RMS %.4g (normalised); its autocorrelation %.2f along x, %.2f along y, "
        "%.2f between stages: %.3g grid points per independent error\n",
        r.residual_rms, r.autocorrelation[0], r.autocorrelation[1], r.autocorrelation[2],
        r.independence);
  } else {
    std::printf(
        "  no uncertainty: the optimiser did not converge; rerun with --resume and a "
        "larger optimiser.max_evaluations\n");
  }
  if (!r.already_complete) {
    std::printf("%zu simulated, %zu replayed from %s, %.1f s\n", r.simulated, r.replayed,
                p.output.string().c_str(), r.seconds);
    std::cout << "wrote " << p.output.string();
    if (r.converged) {
      std::cout << ", " << p.best_simulation.string();
      if (!p.plot.empty())
        std::cout << ", " << p.plot.string();
    }
    std::cout << "\n";
  }
}

}  // namespace

Subcommand make_calibrate_command() {
  Subcommand command;
  command.name = "calibrate";
  command.summary = "Identify scenario parameters from a measured flow (SPH runs vs DIC, BOBYQA)";
  command.description =
      "Simulates the scenario with trial values of the [[parameters]] keys, compares every run\n"
      "with the DIC measurement on its grid (as compare does) and moves the values with NLopt's\n"
      "BOBYQA until the objective, the sum over stages of (velocity RMSE / measured RMS speed)^2,\n"
      "settles; then the uncertainty of each parameter from the Jacobian at the optimum.\n"
      "  grainflow calibrate --config cal.toml -o cal.h5\n"
      "An interrupted calibration continues with the same command line and --resume.";
  command.schema = calibrate_schema;
  command.add_shorthands = add_shorthands;
  command.run = run_calibrate;
  return command;
}

}  // namespace grainflow::tools
