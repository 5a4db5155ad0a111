#include "grainflow/compare/calibrate.h"

#include <nlopt.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/dic/plot.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

namespace fs = std::filesystem;

namespace grainflow::compare {
namespace {

enum class Kind : std::int64_t { optimiser = 0, curvature = 1, profile = 2, polish = 3 };
constexpr std::size_t kKinds = 4;

struct Evaluation {
  std::vector<double> parameters;
  double objective = 0;
  std::vector<double> stage_rmse;  // NaN where nothing was compared
  double seconds = 0;
  // Curvature runs: per stage and grid point the velocity difference (vx, vy) [m/s], and
  // where both fields cover the point.
  std::vector<double> differences;
  std::vector<std::uint8_t> both;
};

using Table = std::map<std::vector<double>, Evaluation>;

std::string exact(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string short_name(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string describe(const std::vector<CalibrationParameter>& p, const std::vector<double>& x) {
  std::ostringstream out;
  out.precision(5);
  for (std::size_t k = 0; k < p.size(); ++k)
    out << (k ? ", " : "") << short_name(p[k].key) << " " << x[k];
  return out.str();
}

// The parameters' checks against the scenario's own schema.
void validate_parameters(const std::vector<CalibrationParameter>& parameters) {
  if (parameters.empty())
    throw ConfigError("parameters: no parameter to identify ([[parameters]] blocks)");
  const config::Schema schema = sph::scenario_schema();
  for (std::size_t k = 0; k < parameters.size(); ++k) {
    const CalibrationParameter& p = parameters[k];
    // Numbered from 1, as the configuration's messages number [[parameters]] blocks.
    const std::string where = "parameters[" + std::to_string(k + 1) + "].key = '" + p.key + "'";
    const config::Key* key = schema.find(p.key);
    if (!key) {
      std::string nearest;
      std::size_t best = 4;
      for (const config::Key& other : schema.keys()) {
        const std::size_t d = config::edit_distance(p.key, other.name);
        if (d < best) {
          best = d;
          nearest = other.name;
        }
      }
      throw ConfigError(where + ": not a key of the scenario" +
                        (nearest.empty() ? "" : " (did you mean '" + nearest + "'?)"));
    }
    if (key->kind != config::Kind::real)
      throw ConfigError(where + ": a " + config::kind_name(key->kind) +
                        " key; only real-valued scenario keys can be identified");
    for (std::size_t j = 0; j < k; ++j) {
      if (parameters[j].key == p.key)
        throw ConfigError(where + ": named twice (also parameters[" + std::to_string(j + 1) + "])");
    }
    const std::string name = "parameters[" + std::to_string(k + 1) + "] (" + p.key + ")";
    if (!(std::isfinite(p.lower) && std::isfinite(p.upper) && p.lower < p.upper))
      throw ConfigError(name + ": bounds [" + exact(p.lower) + ", " + exact(p.upper) +
                        "] are not an interval lower < upper");
    if (!(p.start >= p.lower && p.start <= p.upper))
      throw ConfigError(name + ": start " + exact(p.start) + " lies outside its bounds [" +
                        exact(p.lower) + ", " + exact(p.upper) + "]");
    if (key->min && (p.lower < *key->min || (key->min_exclusive && p.lower == *key->min)))
      throw ConfigError(name + ": lower bound " + exact(p.lower) + " is below the key's range (" +
                        (key->min_exclusive ? "> " : ">= ") + exact(*key->min) + ")");
    if (key->max && p.upper > *key->max)
      throw ConfigError(name + ": upper bound " + exact(p.upper) +
                        " is above the key's range (<= " + exact(*key->max) + ")");
  }
}

// Consecutive groups of `window` of `stages` chosen stages, as positions into their list;
// the last group holds the remainder.
std::vector<std::vector<std::size_t>> stage_windows(std::size_t stages, std::size_t window) {
  std::vector<std::vector<std::size_t>> windows;
  for (std::size_t first = 0; first < stages; first += window) {
    windows.emplace_back();
    for (std::size_t s = first; s < std::min(stages, first + window); ++s)
      windows.back().push_back(s);
  }
  return windows;
}

// Whether a point seen at `count` of a window's `size` stages counts in the window: at
// half of them or more (calibrate.h, "Windows").
bool counts_in_window(std::size_t count, std::size_t size) {
  return count > 0 && 2 * count >= size;
}

// One window of stages as one comparison (calibrate.h, "Windows"): per point the mean
// measured and simulated velocity over the window's stages where both cover it, kept
// where that is at least half of them, and the metrics compare_stages gives a stage.
StageComparison window_comparison(const std::vector<StageComparison>& stages,
                                  const std::vector<std::size_t>& window,
                                  const std::vector<NamedRegion>& regions) {
  const std::size_t n = stages[window.front()].both.size();
  StageComparison w;
  w.measured.vx.assign(n, 0.0);
  w.measured.vy.assign(n, 0.0);
  w.measured.usable.assign(n, 0);
  w.simulated.vx.assign(n, 0.0);
  w.simulated.vy.assign(n, 0.0);
  w.simulated.covered.assign(n, 0);
  w.both.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t count = 0;
    double mx = 0, my = 0, sx = 0, sy = 0;
    for (const std::size_t s : window) {
      const StageComparison& c = stages[s];
      if (!c.both[i])
        continue;
      ++count;
      mx += c.measured.vx[i];
      my += c.measured.vy[i];
      sx += c.simulated.vx[i];
      sy += c.simulated.vy[i];
    }
    if (!counts_in_window(count, window.size()))
      continue;
    const double inv = 1.0 / static_cast<double>(count);
    w.measured.vx[i] = mx * inv;
    w.measured.vy[i] = my * inv;
    w.simulated.vx[i] = sx * inv;
    w.simulated.vy[i] = sy * inv;
    w.measured.usable[i] = w.simulated.covered[i] = w.both[i] = 1;
  }
  const auto& m = w.measured;
  const auto& sim = w.simulated;
  w.metrics.vx = compare_fields(m.vx, sim.vx, m.usable, sim.covered, nullptr);
  w.metrics.vy = compare_fields(m.vy, sim.vy, m.usable, sim.covered, nullptr);
  for (const NamedRegion& region : regions) {
    std::vector<std::uint8_t> in(n);
    for (std::size_t i = 0; i < n; ++i)
      in[i] = w.both[i] && region.points[i];
    RegionMetrics r{region.name, {}, {}, {}};
    r.vx = compare_fields(m.vx, sim.vx, in, in, nullptr);
    r.vy = compare_fields(m.vy, sim.vy, in, in, nullptr);
    w.metrics.regions.push_back(std::move(r));
  }
  return w;
}

// A simulation file removed when its evaluation is done with it.
struct ScratchRun {
  fs::path file, sidecar, series;
  ~ScratchRun() {
    std::error_code ec;
    for (const fs::path& p : {file, sidecar, series}) {
      if (!p.empty())
        fs::remove(p, ec);
    }
  }
};

class Evaluator {
 public:
  // part_speed[w][k]: the measured RMS speed of part k (the grid or a named region) in
  // window w of `windows` (positions into `stages`; one stage each without windows).
  Evaluator(const MeasurementSeries& measurement, const CalibrationParams& params,
            std::vector<std::size_t> stages, std::vector<std::vector<std::size_t>> windows,
            std::vector<std::vector<double>> part_speed)
      : measurement_(measurement),
        params_(params),
        stages_(std::move(stages)),
        windows_(std::move(windows)),
        part_speed_(std::move(part_speed)) {
    const fs::path folder = params.output.parent_path();
    std::string name = ".";  // appended: "." + std::string&& trips GCC 12's -Wrestrict
    name += params.output.filename().string();
    name += ".run.h5";
    scratch_ = (folder.empty() ? fs::path(".") : folder) / name;
  }

  // The scenario's configuration with `values` for the parameters, writing to `output`.
  config::Config scenario_config(const std::vector<double>& values, const fs::path& output) const {
    std::vector<config::Override> overrides = params_.scenario_overrides;
    for (std::size_t k = 0; k < values.size(); ++k)
      overrides.push_back(
          {params_.parameters[k].key, exact(values[k]),
           "parameters[" + std::to_string(k + 1) + "] (" + params_.parameters[k].key + ")"});
    if (!output.empty()) {
      overrides.push_back({"output.file", output.string(), "the calibration's run"});
      overrides.push_back(
          {"output.series", sidecar_path(output, ".csv").string(), "the calibration's run"});
      overrides.push_back({"restart.resume", "false", "the calibration's run"});
    }
    return config::Config::resolve(sph::scenario_schema(), params_.scenario_file, overrides);
  }

  // Simulates `values` into `output` (kept) and returns nothing else.
  void simulate(const std::vector<double>& values, const fs::path& output) const {
    const config::Config config = scenario_config(values, output);
    const sph::Scenario scenario = sph::build_scenario(config);
    sph::RunOptions options = sph::run_options(config);
    options.progress = false;
    options.resume = false;
    sph::run_simulation(scenario, config, options);
  }

  // `slot`: which of the runs at once (its own scratch file).
  Evaluation evaluate(const std::vector<double>& values, bool fields, bool check_overlap,
                      std::size_t slot = 0) const {
    const auto start = std::chrono::steady_clock::now();
    fs::path scratch = scratch_;
    if (slot > 0)
      scratch.replace_extension(std::to_string(slot) + ".h5");
    ScratchRun run{scratch, sidecar_path(scratch, ".xmf"), sidecar_path(scratch, ".csv")};
    simulate(values, scratch);
    const SimulationSeries sim = open_simulation(scratch);
    ComparisonParams comparison = params_.comparison;
    if (!(comparison.resample.smoothing_length > 0))
      comparison.resample.smoothing_length = sim.smoothing_length;
    std::vector<StageComparison> stages = compare_stages(measurement_, sim, comparison, stages_);
    if (params_.window > 1) {
      std::vector<StageComparison> windowed;
      for (const std::vector<std::size_t>& window : windows_)
        windowed.push_back(window_comparison(stages, window, comparison.regions));
      stages = std::move(windowed);
    }
    Evaluation e;
    e.parameters = values;
    const std::size_t n = measurement_.layout.size();
    if (fields) {
      e.differences.assign(stages.size() * n * 2, 0.0);
      e.both.assign(stages.size() * n, 0);
    }
    for (std::size_t s = 0; s < stages.size(); ++s) {
      const StageComparison& c = stages[s];
      double rmse = std::numeric_limits<double>::quiet_NaN();
      if (c.metrics.vx.count > 0) {
        rmse = std::hypot(c.metrics.vx.rmse, c.metrics.vy.rmse);
      } else if (check_overlap) {
        std::ostringstream message;
        const std::size_t first = stages_[windows_[s].front()];
        message << "no spatial overlap: no facet of " << measurement_.name
                << " lies in the simulated material at stage " << first << " (t = "
                << measurement_.times[first] << " s"
                << (windows_[s].size() > 1 ? ", the first of its objective.window" : "")
                << ") with the start parameters (check align.scale, align.origin, "
                   "align.y_axis, align.time_offset, align.time_rate and objective.stages)";
        throw InputError(message.str());
      }
      e.stage_rmse.push_back(rmse);
      // The whole grid, or each named region, weighs alike.
      const std::vector<RegionMetrics>& regions = c.metrics.regions;
      const std::size_t parts = regions.empty() ? 1 : regions.size();
      for (std::size_t k = 0; k < parts; ++k) {
        const Metrics& vx = regions.empty() ? c.metrics.vx : regions[k].vx;
        const Metrics& vy = regions.empty() ? c.metrics.vy : regions[k].vy;
        double normalised = 1;  // nothing compared: as if the simulation stood still
        if (vx.count > 0)
          normalised = std::hypot(vx.rmse, vy.rmse) / part_speed_[s][k];
        e.objective += normalised * normalised;
      }
      if (fields) {
        for (std::size_t i = 0; i < n; ++i) {
          if (!c.both[i])
            continue;
          e.both[s * n + i] = 1;
          e.differences[2 * (s * n + i)] = c.measured.vx[i] - c.simulated.vx[i];
          e.differences[2 * (s * n + i) + 1] = c.measured.vy[i] - c.simulated.vy[i];
        }
      }
    }
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return e;
  }

 private:
  const MeasurementSeries& measurement_;
  const CalibrationParams& params_;
  std::vector<std::size_t> stages_;
  std::vector<std::vector<std::size_t>> windows_;
  std::vector<std::vector<double>> part_speed_;
  fs::path scratch_;
};

// The calibration file: every evaluation appended and flushed (docs/formats.md).
class CalibrationFile {
 public:
  // A new file, or (resume) the existing one with its records read into the tables.
  CalibrationFile(const CalibrationParams& params, std::size_t stage_count, std::size_t grid,
                  const std::string& scenario_toml, Table tables[kKinds], bool& already_complete)
      : path_(params.output) {
    const std::size_t p = params.parameters.size();
    const std::vector<hsize_t> pdims{p};
    if (params.resume && fs::exists(path_)) {
      {
        h5::File probe =
            h5::open_grainflow_file(path_, "calibration", nullptr, kCalibrationFormatVersion);
        const std::string stored = h5::read_string_attribute(probe.id(), "config");
        if (params.check_stored_config)
          params.check_stored_config(stored);
        const std::string stored_scenario =
            h5::read_string_attribute(probe.id(), "scenario_config");
        if (stored_scenario != scenario_toml) {
          const config::Config a =
              config::Config::resolve_text(sph::scenario_schema(), stored_scenario, path_.string());
          const config::Config b =
              config::Config::resolve_text(sph::scenario_schema(), scenario_toml, "scenario");
          const auto d = config::first_difference(a, b, sph::is_physics_key);
          if (d) {
            throw ConfigError(path_.string() + ": cannot resume: the scenario's " + d->key +
                              " is " + d->value + " in the calibration begun, " + d->other_value +
                              " now");
          }
        }
        if (h5::has_attribute(probe.id(), "complete") &&
            h5::read_integer_attribute(probe.id(), "complete") == 1) {
          already_complete = true;
          return;
        }
      }
      file_.emplace(path_, h5::File::Mode::read_write);
      const hid_t root = file_->id();
      try {
        open_stacks(root);
      } catch (const Error&) {
        throw InputError(path_.string() +
                         ": the calibration file is corrupt and cannot be resumed");
      }
      // A kill between two appends leaves the stacks of unequal length: the records all
      // stacks hold are the finished ones.
      const hsize_t n = std::min({parameters_->size(), objective_->size(), stage_rmse_->size(),
                                  seconds_->size(), kind_->size()});
      const hsize_t m =
          std::min({curv_parameters_->size(), curv_differences_->size(), curv_both_->size()});
      for (auto* s : {&*parameters_, &*objective_, &*stage_rmse_, &*seconds_})
        s->truncate(n);
      kind_->truncate(n);
      curv_parameters_->truncate(m);
      curv_differences_->truncate(m);
      curv_both_->truncate(m);
      const auto x = h5::read_dataset<double>(root, "/evaluations/parameters");
      const auto f = h5::read_dataset<double>(root, "/evaluations/objective");
      const auto r = h5::read_dataset<double>(root, "/evaluations/stage_rmse");
      const auto t = h5::read_dataset<double>(root, "/evaluations/seconds");
      const auto k = h5::read_dataset<std::int64_t>(root, "/evaluations/kind");
      if (x.dims.size() != 2 || x.dims[1] != p || r.dims.size() != 2 || r.dims[1] != stage_count)
        throw InputError(path_.string() + ": its evaluations hold other parameters or stages");
      for (hsize_t i = 0; i < n; ++i) {
        Evaluation e;
        e.parameters.assign(x.data.begin() + i * p, x.data.begin() + (i + 1) * p);
        e.objective = f.data[i];
        e.stage_rmse.assign(r.data.begin() + i * stage_count,
                            r.data.begin() + (i + 1) * stage_count);
        e.seconds = t.data[i];
        const auto kind = static_cast<std::size_t>(k.data[i]);
        if (kind != static_cast<std::size_t>(Kind::curvature) && kind < kKinds)
          tables[kind][e.parameters] = e;
        else if (kind == static_cast<std::size_t>(Kind::curvature))
          curvature_records_.push_back(e);
      }
      const auto cx = h5::read_dataset<double>(root, "/curvature/parameters");
      const std::size_t field = stage_count * grid;
      for (hsize_t i = 0; i < m; ++i) {
        const std::vector<double> key(cx.data.begin() + i * p, cx.data.begin() + (i + 1) * p);
        const auto d = h5::read_stack_entry<double>(root, "/curvature/differences", i);
        const auto b = h5::read_stack_entry<std::uint8_t>(root, "/curvature/both", i);
        if (d.data.size() != 2 * field || b.data.size() != field)
          throw InputError(path_.string() + ": its curvature runs hold another grid");
        for (const Evaluation& e : curvature_records_) {
          if (e.parameters == key) {
            Evaluation full = e;
            full.differences = d.data;
            full.both = b.data;
            tables[static_cast<std::size_t>(Kind::curvature)][key] = std::move(full);
            break;
          }
        }
      }
      if (h5::exists(root, "/result") && H5Ldelete(root, "/result", H5P_DEFAULT) < 0)
        throw OutputError(path_.string() + ": cannot replace its result");
      h5::write_attribute(root, "complete", std::int64_t{0});
      h5::write_attribute(root, "resumed", std::int64_t{1});
      file_->flush();
      return;
    }
    check_output_folder(path_);
    file_.emplace(path_, h5::File::Mode::create);
    created_ = true;
    const hid_t root = file_->id();
    file_->write_header("calibration", kCalibrationFormatVersion, params.config_toml);
    h5::write_attribute(root, "scenario_config", scenario_toml);
    h5::write_attribute(root, "complete", std::int64_t{0});
    h5::write_attribute(root, "resumed", std::int64_t{0});
    std::string keys;
    std::vector<double> lower, upper, start;
    for (const auto& q : params.parameters) {
      keys += (keys.empty() ? "" : ",") + q.key;
      lower.push_back(q.lower);
      upper.push_back(q.upper);
      start.push_back(q.start);
    }
    h5::write_attribute(root, "parameters", keys);
    h5::write_dataset(root, "/parameters/lower", lower.data(), pdims,
                      {"scenario units", "lower bound of each parameter"});
    h5::write_dataset(root, "/parameters/upper", upper.data(), pdims,
                      {"scenario units", "upper bound of each parameter"});
    h5::write_dataset(root, "/parameters/start", start.data(), pdims,
                      {"scenario units", "start of each parameter"});
    std::vector<std::int64_t> stage_index(params.stages.begin(), params.stages.end());
    h5::write_dataset(root, "/objective/stages", stage_index.data(), {stage_index.size()},
                      {"-", "the measurement's stages the objective compares"});
    const std::int64_t window = params.window;
    h5::write_dataset(root, "/objective/window", &window, {1},
                      {"-", "consecutive stages per term of the objective (objective.window)"});
    const std::vector<hsize_t> sdims{stage_count};
    parameters_.emplace(root, "/evaluations/parameters", pdims,
                        h5::Meta{"scenario units", "parameters of each evaluation"});
    objective_.emplace(
        root, "/evaluations/objective", std::vector<hsize_t>{},
        h5::Meta{"-",
                 "sum over stages (and named regions) of (velocity RMSE / measured RMS speed)^2"});
    stage_rmse_.emplace(root, "/evaluations/stage_rmse", sdims,
                        h5::Meta{"m/s", "velocity RMSE per stage (NaN: nothing compared)"});
    seconds_.emplace(root, "/evaluations/seconds", std::vector<hsize_t>{},
                     h5::Meta{"s", "wall time of the evaluation"});
    kind_.emplace(
        root, "/evaluations/kind", std::vector<hsize_t>{},
        h5::Meta{"-",
                 "0 optimiser, 1 curvature (Jacobian), 2 profile (plot), 3 Gauss-Newton step"});
    curv_parameters_.emplace(root, "/curvature/parameters", pdims,
                             h5::Meta{"scenario units", "parameters of each curvature run"});
    curv_differences_.emplace(
        root, "/curvature/differences", std::vector<hsize_t>{stage_count, grid, 2},
        h5::Meta{"m/s",
                 "measured minus simulated velocity (vx, vy, image axes) per stage and "
                 "grid point, 0 where not both"});
    curv_both_.emplace(root, "/curvature/both", std::vector<hsize_t>{stage_count, grid},
                       h5::Meta{"-", "1 where both fields cover the grid point"});
    file_->flush();
  }

  void append(Kind kind, const Evaluation& e) {
    if (kind == Kind::curvature) {
      curv_parameters_->append(e.parameters.data());
      curv_differences_->append(e.differences.data());
      curv_both_->append(e.both.data());
    }
    parameters_->append(e.parameters.data());
    stage_rmse_->append(e.stage_rmse.data());
    seconds_->append(&e.seconds);
    const auto k = static_cast<std::int64_t>(kind);
    kind_->append(&k);
    objective_->append(&e.objective);  // last: a record is finished when it has its objective
    file_->flush();
    ++appended_;
  }

  // A calibration that failed before its first evaluation leaves no file behind (a bad
  // alignment is found there).
  void discard_if_empty() {
    if (!created_ || appended_ > 0 || !file_)
      return;
    file_.reset();
    std::error_code ec;
    fs::remove(path_, ec);
  }

  void write_result(const CalibrationResult& r, const CalibrationParams& params) {
    const hid_t root = file_->id();
    const std::size_t p = r.best.size();
    h5::Handle group = h5::create_group(root, "/result");
    const std::vector<hsize_t> pdims{p};
    h5::write_dataset(root, "/result/best", r.best.data(), pdims,
                      {"scenario units", "parameters at the optimum"});
    h5::write_dataset(root, "/result/stage_rmse", r.stage_rmse.data(), {r.stage_rmse.size()},
                      {"m/s", "velocity RMSE per stage at the optimum"});
    h5::write_attribute(group.get(), "objective", r.objective);
    h5::write_attribute(group.get(), "converged", std::int64_t{r.converged ? 1 : 0});
    h5::write_attribute(group.get(), "stop_reason", r.stop_reason);
    h5::write_attribute(group.get(), "evaluations", static_cast<std::int64_t>(r.evaluations));
    h5::write_attribute(group.get(), "polish_steps", static_cast<std::int64_t>(r.polish_steps));
    if (r.converged) {
      h5::write_dataset(root, "/result/sigma", r.sigma.data(), pdims,
                        {"scenario units", "standard uncertainty of each parameter"});
      h5::write_dataset(root, "/result/sigma_residual", r.sigma_residual.data(), pdims,
                        {"scenario units",
                         "the residual's part of sigma: s^2 (J^T J)^-1, widened by the residual's "
                         "autocorrelation"});
      h5::write_dataset(root, "/result/sigma_measurement", r.sigma_measurement.data(), pdims,
                        {"scenario units",
                         "the measurement noise's part of sigma: (J^T J)^-1 J^T Sigma J (J^T J)^-1 "
                         "(NaN: the measurement gives no uncertainty)"});
      h5::write_attribute(group.get(), "measured_points",
                          static_cast<std::int64_t>(r.measured_points));
      h5::write_attribute(group.get(), "unmeasured_points",
                          static_cast<std::int64_t>(r.unmeasured_points));
      h5::write_dataset(root, "/result/correlation", r.correlation.data(), {p, p},
                        {"-", "correlation of the parameters' errors"});
      h5::write_attribute(group.get(), "residual_rms", r.residual_rms);
      h5::write_attribute(group.get(), "independence", r.independence);
      h5::write_attribute(group.get(), "autocorrelation",
                          std::vector<double>(r.autocorrelation.begin(), r.autocorrelation.end()));
      h5::write_attribute(group.get(), "best_simulation", params.best_simulation.string());
      if (!r.profile_values.empty()) {
        const hsize_t points = r.profile_values[0].size();
        std::vector<double> v, f;
        for (std::size_t k = 0; k < p; ++k) {
          v.insert(v.end(), r.profile_values[k].begin(), r.profile_values[k].end());
          f.insert(f.end(), r.profile_objective[k].begin(), r.profile_objective[k].end());
        }
        h5::write_dataset(root, "/result/profile_values", v.data(), {p, points},
                          {"scenario units", "parameter k's values, the others at the optimum"});
        h5::write_dataset(root, "/result/profile_objective", f.data(), {p, points},
                          {"-", "the objective there"});
      }
      h5::write_attribute(root, "complete", std::int64_t{1});
    }
    file_->flush();
  }

  void close() {
    if (file_)
      file_->close();
  }

 private:
  void open_stacks(hid_t root) {
    parameters_ = h5::Stack<double>::open(root, "/evaluations/parameters");
    objective_ = h5::Stack<double>::open(root, "/evaluations/objective");
    stage_rmse_ = h5::Stack<double>::open(root, "/evaluations/stage_rmse");
    seconds_ = h5::Stack<double>::open(root, "/evaluations/seconds");
    kind_ = h5::Stack<std::int64_t>::open(root, "/evaluations/kind");
    curv_parameters_ = h5::Stack<double>::open(root, "/curvature/parameters");
    curv_differences_ = h5::Stack<double>::open(root, "/curvature/differences");
    curv_both_ = h5::Stack<std::uint8_t>::open(root, "/curvature/both");
  }

  fs::path path_;
  std::optional<h5::File> file_;
  std::optional<h5::Stack<double>> parameters_, objective_, stage_rmse_, seconds_;
  std::optional<h5::Stack<std::int64_t>> kind_;
  std::optional<h5::Stack<double>> curv_parameters_, curv_differences_;
  std::optional<h5::Stack<std::uint8_t>> curv_both_;
  std::vector<Evaluation> curvature_records_;
  bool created_ = false;
  std::size_t appended_ = 0;
};

const char* stop_reason(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "success";
    case NLOPT_STOPVAL_REACHED:
      return "objective reached its stop value";
    case NLOPT_FTOL_REACHED:
      return "objective tolerance reached";
    case NLOPT_XTOL_REACHED:
      return "parameter tolerance reached (optimiser.tolerance)";
    case NLOPT_MAXEVAL_REACHED:
      return "evaluation budget spent (optimiser.max_evaluations)";
    case NLOPT_MAXTIME_REACHED:
      return "time limit reached";
    case NLOPT_ROUNDOFF_LIMITED:
      return "limited by round-off";
    default:
      return "failed";
  }
}

struct OptimiserState {
  std::function<double(const std::vector<double>&)> objective;
  std::exception_ptr error;
  nlopt_opt opt = nullptr;
};

double nlopt_objective(unsigned n, const double* x, double* /*gradient*/, void* data) {
  auto* state = static_cast<OptimiserState*>(data);
  try {
    return state->objective(std::vector<double>(x, x + n));
  } catch (...) {
    // An exception must not unwind through NLopt's C code: kept, and thrown again after it.
    state->error = std::current_exception();
    nlopt_force_stop(state->opt);
    return HUGE_VAL;
  }
}

// The plot: one line panel per parameter, the objective along its bounds through the
// optimum, a vertical line at the optimum.
void write_plot(const fs::path& path, const CalibrationParams& params, const CalibrationResult& r) {
  const config::Schema schema = sph::scenario_schema();
  std::vector<cv::Mat> figures;
  for (std::size_t k = 0; k < r.best.size(); ++k) {
    dic::LineSeries line{"objective", r.profile_values[k], r.profile_objective[k]};
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const double f : line.y) {
      if (std::isfinite(f)) {
        lo = std::min(lo, f);
        hi = std::max(hi, f);
      }
    }
    dic::LineSeries best{"optimum", {r.best[k], r.best[k]}, {lo, hi}};
    const std::vector<dic::LineSeries> series{line, best};
    const dic::LineView view = dic::fit_line_view(series, {480, 320});
    dic::FigureParams figure;
    figure.colour_bar = false;
    figure.axis_left = 80;
    figure.title = "objective along " + params.parameters[k].key;
    const config::Key* key = schema.find(params.parameters[k].key);
    figure.axes = dic::line_axes(view, short_name(params.parameters[k].key),
                                 key ? key->units : std::string(), "objective", "-");
    const dic::ColourScale unused;
    figures.push_back(dic::compose_figure({dic::render_line_panel(series, view)}, unused, figure));
  }
  cv::Mat all;
  cv::hconcat(figures, all);
  AtomicOutput out(path);
  if (!cv::imwrite(out.temp_path().string(), all, {cv::IMWRITE_PNG_COMPRESSION, 6}))
    throw OutputError("cannot write the plot '" + path.string() + "'");
  out.commit();
}

// The correlation of two facets' errors d grid steps apart along one axis: the share of
// the window's pixels they have in common, 1 − |d| step / width, and after a k × k
// integration matrix the correlation of two such means (the model by which the DIC pools
// its own σ, dic/uncertainty.h; the grid's edges, where a block is cut, are not told
// apart). Index d = 0, 1, ... up to the last non-zero one.
std::vector<double> overlap_correlation(double step, int width, int k) {
  const int half = (std::max(k, 1) - 1) / 2;
  const auto raw = [&](int a) {
    return a == 0 ? 1.0 : std::max(0.0, 1.0 - std::abs(a) * step / static_cast<double>(width));
  };
  const auto pooled = [&](int d) {
    double sum = 0;
    for (int u = -half; u <= half; ++u) {
      for (int v = -half; v <= half; ++v)
        sum += raw(d + u - v);
    }
    return sum;
  };
  std::vector<double> rho;
  const double centre = pooled(0);
  for (int d = 0; d == 0 || rho.back() > 0; ++d)
    rho.push_back(pooled(d) / centre);
  rho.pop_back();
  return rho;
}

// Jᵀ Σ J of the residual's Jacobian `j` (rows: stage, common point, component) and the
// covariance Σ of the weighted measured velocities, w σ per point, correlated between
// overlapping facets (overlap_correlation) of one stage and component; `independent` the
// same with Σ diagonal. Points without a measured σ are left out and counted.
struct MeasurementNoise {
  Eigen::MatrixXd correlated, independent;
  std::size_t points = 0, missing = 0;
};

MeasurementNoise measurement_noise_moments(const MeasurementSeries& measurement, std::size_t stages,
                                           const std::vector<std::uint8_t>& common,
                                           const std::vector<double>& weight,
                                           const std::vector<std::vector<double>>& sigma,
                                           const Eigen::MatrixXd& j) {
  const FacetLayout& layout = measurement.layout;
  const int nx = layout.nx(), ny = layout.ny();
  const std::size_t n = layout.size();
  const Eigen::Index q = j.cols();
  const auto step = [](const std::vector<double>& centres) {
    return centres.size() > 1 ? std::abs(centres[1] - centres[0])
                              : std::numeric_limits<double>::infinity();
  };
  const std::vector<double> rho_x =
      overlap_correlation(step(layout.centre_x), layout.facet_width, measurement.integration_k);
  const std::vector<double> rho_y =
      overlap_correlation(step(layout.centre_y), layout.facet_height, measurement.integration_k);
  MeasurementNoise out;
  out.correlated = Eigen::MatrixXd::Zero(q, q);
  out.independent = Eigen::MatrixXd::Zero(q, q);
  // Per point and component the row of J scaled by the point's w σ (0: not compared or no
  // σ), then Σ_i Σ_j ρ_ij g_i g_jᵀ over neighbours within the correlation's reach.
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(2 * n), q);
  const auto reach_x = static_cast<int>(rho_x.size()), reach_y = static_cast<int>(rho_y.size());
  Eigen::Index row = 0;
  for (std::size_t s = 0; s < stages; ++s) {
    g.setZero();
    for (std::size_t i = 0; i < n; ++i) {
      if (!common[s * n + i])
        continue;
      for (std::size_t c = 0; c < 2; ++c, ++row) {
        const double sd = sigma[s][2 * i + c];
        if (!std::isfinite(sd)) {
          ++out.missing;
          continue;
        }
        ++out.points;
        g.row(static_cast<Eigen::Index>(2 * i + c)) = weight[s * n + i] * sd * j.row(row);
      }
    }
    out.independent += g.transpose() * g;
    for (int iy = 0; iy < ny; ++iy) {
      for (int ix = 0; ix < nx; ++ix) {
        const auto i = static_cast<std::size_t>(iy * nx + ix);
        for (int dy = -(reach_y - 1); dy < reach_y; ++dy) {
          const int jy = iy + dy;
          if (jy < 0 || jy >= ny)
            continue;
          for (int dx = -(reach_x - 1); dx < reach_x; ++dx) {
            const int jx = ix + dx;
            if (jx < 0 || jx >= nx)
              continue;
            const double rho = rho_x[static_cast<std::size_t>(std::abs(dx))] *
                               rho_y[static_cast<std::size_t>(std::abs(dy))];
            const auto k = static_cast<std::size_t>(jy * nx + jx);
            for (std::size_t c = 0; c < 2; ++c) {
              out.correlated += rho * g.row(static_cast<Eigen::Index>(2 * i + c)).transpose() *
                                g.row(static_cast<Eigen::Index>(2 * k + c));
            }
          }
        }
      }
    }
  }
  return out;
}

}  // namespace

CalibrationResult calibrate(const MeasurementSeries& measurement,
                            const CalibrationParams& params_in) {
  const auto started = std::chrono::steady_clock::now();
  CalibrationParams params = params_in;
  validate_parameters(params.parameters);
  validate(params.comparison.alignment);
  const std::size_t p = params.parameters.size();
  if (measurement.times.empty())
    throw InputError(measurement.name + ": the measurement holds no stages");
  if (params.stages.empty()) {
    for (std::size_t s = 0; s < measurement.times.size(); ++s)
      params.stages.push_back(s);
  }
  for (const std::size_t s : params.stages) {
    if (s >= measurement.times.size())
      throw ConfigError("objective.stages: stage " + std::to_string(s) + ": " + measurement.name +
                        " has " + std::to_string(measurement.times.size()) + " stages (0 to " +
                        std::to_string(measurement.times.size() - 1) + ")");
  }
  if (!(params.max_evaluations >= 1))
    throw ConfigError("optimiser.max_evaluations: at least 1");
  if (!(params.window >= 1) || static_cast<std::size_t>(params.window) > params.stages.size())
    throw ConfigError("objective.window: " + std::to_string(params.window) +
                      " stages per window, with " + std::to_string(params.stages.size()) +
                      " stages chosen (objective.stages): from 1 to " +
                      std::to_string(params.stages.size()));
  const std::vector<std::vector<std::size_t>> windows =
      stage_windows(params.stages.size(), static_cast<std::size_t>(params.window));

  // The scenario at the start: its own errors now, and the time it covers.
  std::vector<double> start(p);
  for (std::size_t k = 0; k < p; ++k)
    start[k] = params.parameters[k].start;
  Evaluator evaluator(measurement, params, params.stages, windows, {});
  const config::Config start_config = evaluator.scenario_config(start, {});
  const sph::Scenario start_scenario = sph::build_scenario(start_config);
  for (const std::size_t s : params.stages) {
    const double t = stage_to_sim_time(params.comparison.alignment, measurement.times[s]);
    if (t < 0 || t > start_scenario.end_time) {
      std::ostringstream message;
      message << measurement.name << ": stage " << s << " at t = " << measurement.times[s]
              << " s is simulated time " << t << " s (align.time_offset "
              << params.comparison.alignment.time_offset << " s, align.time_rate "
              << params.comparison.alignment.time_rate << "), outside the scenario's [0, "
              << start_scenario.end_time << "] s (time.end); choose objective.stages";
      throw InputError(message.str());
    }
  }
  // The parts of the objective: the compared grid, or each named region. Each stage's
  // measured RMS speed in each part normalises that part's RMSE.
  const std::vector<NamedRegion>& regions = params.comparison.regions;
  for (const NamedRegion& region : regions) {
    if (region.points.size() != measurement.layout.size())
      throw ConfigError("region '" + region.name + "' does not match the grid");
  }
  const std::size_t parts = regions.empty() ? 1 : regions.size();
  auto stage_cache = std::make_shared<std::map<std::size_t, MeasuredStage>>();
  for (const std::size_t s : params.stages)
    stage_cache->emplace(s, measurement.load(s));
  // Per window and part the measured RMS speed, which normalises that part's RMSE; per
  // window the measurement's standard uncertainty per point (vx, vy interleaved, NaN where
  // the measurement gives none), both per simulated second as compare_stages gives the
  // speeds. A window's point is its stages' mean where the measurement has at least half
  // of them (window_comparison's rule, of the measurement alone).
  const double rate = params.comparison.alignment.time_rate;
  std::vector<std::vector<double>> speed;
  std::vector<std::vector<double>> measured_sigma;
  for (const std::vector<std::size_t>& window : windows) {
    const std::size_t n = measurement.layout.size();
    std::vector<double> vx(n, 0.0), vy(n, 0.0), variance(2 * n, 0.0);
    std::vector<std::size_t> count(n, 0);
    bool given = true;
    for (const std::size_t w : window) {
      const MeasuredStage& m = stage_cache->at(params.stages[w]);
      given = given && m.sigma_vx.size() == m.usable.size() && m.sigma_vy.size() == m.usable.size();
      for (std::size_t i = 0; i < n; ++i) {
        if (!m.usable[i] || (!params.comparison.region.empty() && !params.comparison.region[i]))
          continue;
        ++count[i];
        vx[i] += m.vx[i];
        vy[i] += m.vy[i];
        if (given) {
          variance[2 * i] += m.sigma_vx[i] * m.sigma_vx[i];
          variance[2 * i + 1] += m.sigma_vy[i] * m.sigma_vy[i];
        }
      }
    }
    std::vector<double> sigma(2 * n, std::numeric_limits<double>::quiet_NaN());
    std::vector<std::uint8_t> in(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (!counts_in_window(count[i], window.size()))
        continue;
      in[i] = 1;
      if (window.size() == 1) {
        // One stage: its own values (the bits of a calibration without windows).
        const MeasuredStage& m = stage_cache->at(params.stages[window.front()]);
        if (given) {
          sigma[2 * i] = m.sigma_vx[i] / rate;
          sigma[2 * i + 1] = m.sigma_vy[i] / rate;
        }
        continue;
      }
      const double inv = 1.0 / static_cast<double>(count[i]);
      vx[i] *= inv;
      vy[i] *= inv;
      if (given) {
        sigma[2 * i] = std::sqrt(variance[2 * i]) * inv / rate;
        sigma[2 * i + 1] = std::sqrt(variance[2 * i + 1]) * inv / rate;
      }
    }
    measured_sigma.push_back(std::move(sigma));
    const std::size_t first = params.stages[window.front()];
    std::vector<double> window_speed;
    for (std::size_t k = 0; k < parts; ++k) {
      double sum = 0;
      std::size_t points = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (!in[i] || (!regions.empty() && !regions[k].points[i]))
          continue;
        sum += vx[i] * vx[i] + vy[i] * vy[i];
        ++points;
      }
      if (points == 0 || !(sum > 0)) {
        throw InputError(
            measurement.name + ": stage " + std::to_string(first) +
            (window.size() > 1 ? " and the " + std::to_string(window.size() - 1) +
                                     " after it in its objective.window"
                               : std::string()) +
            (window.size() > 1 ? (points == 0 ? " hold no usable facet" : " show no motion")
                               : (points == 0 ? " holds no usable facet" : " shows no motion")) +
            (regions.empty() ? std::string(" in the compared region")
                             : " in region '" + regions[k].name + "' (region.masks, region.boxes)") +
            ": it cannot weigh a simulation (objective.stages)");
      }
      window_speed.push_back(std::sqrt(sum / static_cast<double>(points)) / rate);
    }
    speed.push_back(std::move(window_speed));
  }
  // The chosen stages held in memory: every run compares with them, and runs at once must
  // not share the measurement's file (measurement.h: one thread).
  MeasurementSeries held = measurement;
  held.load = [stage_cache](std::size_t s) { return stage_cache->at(s); };
  Evaluator eval(held, params, params.stages, windows, speed);
  std::size_t runs_at_once =
      static_cast<std::size_t>(std::max<std::int64_t>(1, params.parallel_runs));
  if (runs_at_once > 1) {
    hbool_t threadsafe = 0;
    if (H5is_library_threadsafe(&threadsafe) < 0 || !threadsafe) {
      log::warn(
          "calibrate: this HDF5 library is not thread-safe: the runs of "
          "uncertainty.parallel_runs go one after another");
      runs_at_once = 1;
    }
  }

  // Scenario TOML without the calibration's own output: what a resume must agree with.
  const std::string scenario_toml = start_config.to_toml();
  Table tables[kKinds];
  bool already_complete = false;
  CalibrationFile file(params, windows.size(), measurement.layout.size(), scenario_toml,
                       tables, already_complete);
  if (already_complete) {
    CalibrationResult r = read_calibration_result(params.output);
    r.already_complete = true;
    return r;
  }

  CalibrationResult result;
  std::vector<double> simulated_seconds;
  const auto physical = [&](const std::vector<double>& x) {
    std::vector<double> v(p);
    for (std::size_t k = 0; k < p; ++k) {
      const auto& q = params.parameters[k];
      v[k] = x[k] >= 1.0 ? q.upper : q.lower + x[k] * (q.upper - q.lower);
    }
    return v;
  };
  // Evaluations run ahead by `prefetch` below: not replayed when looked up.
  std::set<std::pair<Kind, std::vector<double>>> prefetched;
  // The recorded evaluation at `values` of `kind`, or a new one (simulated and appended).
  const auto lookup = [&](Kind kind, const std::vector<double>& values, bool first) {
    Table& table = tables[static_cast<std::size_t>(kind)];
    if (const auto it = table.find(values); it != table.end()) {
      if (prefetched.erase({kind, values}) == 0)
        ++result.replayed;
      return it->second;
    }
    if (interrupt_requested())
      throw Interrupted("interrupted: " + params.output.string() +
                        " holds every evaluation "
                        "so far; rerun with --resume to continue");
    Evaluation e = eval.evaluate(values, kind == Kind::curvature, first);
    file.append(kind, e);
    table[values] = e;
    ++result.simulated;
    simulated_seconds.push_back(e.seconds);
    return e;
  };

  // The evaluations of `kind` at `points` not yet recorded, `runs_at_once` simulations at a
  // time, then recorded in the order given: the file and every result are those of
  // running them one after another (each run is deterministic, whatever runs beside it).
  const auto prefetch = [&](Kind kind, const std::vector<std::vector<double>>& points) {
    if (runs_at_once < 2)
      return;
    Table& table = tables[static_cast<std::size_t>(kind)];
    std::vector<std::vector<double>> missing;
    for (const std::vector<double>& values : points) {
      if (table.find(values) == table.end() &&
          std::find(missing.begin(), missing.end(), values) == missing.end())
        missing.push_back(values);
    }
    for (std::size_t first = 0; first < missing.size(); first += runs_at_once) {
      if (interrupt_requested())
        throw Interrupted("interrupted: " + params.output.string() +
                          " holds every evaluation "
                          "so far; rerun with --resume to continue");
      const std::size_t last = std::min(missing.size(), first + runs_at_once);
      std::vector<std::future<Evaluation>> running;
      for (std::size_t i = first; i < last; ++i) {
        running.push_back(std::async(std::launch::async, [&, i] {
          return eval.evaluate(missing[i], kind == Kind::curvature, false, i - first);
        }));
      }
      // Every run is waited for; those before the first that failed are kept, as one
      // after another would have kept them.
      std::vector<Evaluation> done;
      std::exception_ptr error;
      for (auto& f : running) {
        try {
          Evaluation e = f.get();
          if (!error)
            done.push_back(std::move(e));
        } catch (...) {
          if (!error)
            error = std::current_exception();
        }
      }
      for (Evaluation& e : done) {
        file.append(kind, e);
        ++result.simulated;
        simulated_seconds.push_back(e.seconds);
        prefetched.insert({kind, e.parameters});
        table[e.parameters] = std::move(e);
      }
      if (error)
        std::rethrow_exception(error);
    }
  };

  double best_objective = std::numeric_limits<double>::infinity();
  std::vector<double> best_values = start;
  std::vector<double> best_rmse;
  std::int64_t count = 0;
  const auto eta = [&](std::int64_t remaining) {
    if (simulated_seconds.empty())
      return std::string("?");
    double sum = 0;
    for (const double s : simulated_seconds)
      sum += s;
    return format_duration(sum / static_cast<double>(simulated_seconds.size()) *
                           static_cast<double>(remaining));
  };
  OptimiserState state;
  state.objective = [&](const std::vector<double>& x) {
    const std::vector<double> values = physical(x);
    const std::size_t replayed = result.replayed;
    const Evaluation e = lookup(Kind::optimiser, values, count == 0);
    ++count;
    if (e.objective < best_objective) {
      best_objective = e.objective;
      best_values = values;
      best_rmse = e.stage_rmse;
    }
    char line[160];
    std::snprintf(line, sizeof line, "-> %.6g (%s %.2fs); best %.6g at ", e.objective,
                  result.replayed > replayed ? "replayed," : "simulated in", e.seconds,
                  best_objective);
    log::info("calibrate: evaluation ", count, "/", params.max_evaluations, ": ",
              describe(params.parameters, values), " ", line,
              describe(params.parameters, best_values), ", ETA at most ",
              eta(params.max_evaluations - count));
    return e.objective;
  };

  std::unique_ptr<std::remove_pointer_t<nlopt_opt>, void (*)(nlopt_opt)> opt(
      nlopt_create(NLOPT_LN_BOBYQA, static_cast<unsigned>(p)), nlopt_destroy);
  if (!opt)
    throw std::runtime_error("NLopt could not create its BOBYQA optimiser");
  state.opt = opt.get();
  nlopt_set_lower_bounds1(opt.get(), 0.0);
  nlopt_set_upper_bounds1(opt.get(), 1.0);
  nlopt_set_min_objective(opt.get(), nlopt_objective, &state);
  nlopt_set_xtol_abs1(opt.get(), params.tolerance);
  nlopt_set_maxeval(opt.get(), static_cast<int>(params.max_evaluations));
  nlopt_set_initial_step1(opt.get(), params.initial_step);
  std::vector<double> x(p);
  for (std::size_t k = 0; k < p; ++k) {
    const auto& q = params.parameters[k];
    x[k] = (q.start - q.lower) / (q.upper - q.lower);
  }
  double minimum = 0;
  const nlopt_result status = nlopt_optimize(opt.get(), x.data(), &minimum);
  if (state.error) {
    file.discard_if_empty();
    std::rethrow_exception(state.error);
  }
  if (status < 0)
    throw InputError(std::string("the optimiser failed (NLopt: ") + nlopt_get_errmsg(opt.get()) +
                     ")");
  result.evaluations = static_cast<std::size_t>(count);
  result.stop_reason = stop_reason(status);
  result.converged = status != NLOPT_MAXEVAL_REACHED && status != NLOPT_MAXTIME_REACHED;
  result.best = best_values;
  result.objective = best_objective;
  result.stage_rmse = best_rmse;

  if (result.converged) {
    const std::size_t n = measurement.layout.size(), stages = windows.size();
    // The residual vector and its Jacobian at `values`, by central differences on the
    // points every run of the stencil covers.
    struct Linearisation {
      std::vector<Evaluation> stencil;
      std::vector<std::uint8_t> common;
      std::vector<double> weight;
      std::size_t rows = 0;
      Eigen::VectorXd r0;
      Eigen::MatrixXd jacobian;
    };
    const auto linearise = [&](const std::vector<double>& values) {
      Linearisation lin;
      std::vector<double> centre(p);
      for (std::size_t k = 0; k < p; ++k) {
        const auto& q = params.parameters[k];
        centre[k] = (values[k] - q.lower) / (q.upper - q.lower);
      }
      std::vector<std::vector<double>> points{values};
      std::vector<double> spans(p);
      for (std::size_t k = 0; k < p; ++k) {
        std::vector<double> up = centre, down = centre;
        up[k] = std::min(1.0, centre[k] + params.curvature_step);
        down[k] = std::max(0.0, centre[k] - params.curvature_step);
        std::vector<double> vu = values, vd = values;
        vu[k] = physical(up)[k];
        vd[k] = physical(down)[k];
        spans[k] = vu[k] - vd[k];
        points.push_back(vu);
        points.push_back(vd);
      }
      prefetch(Kind::curvature, points);
      for (const std::vector<double>& point : points)
        lin.stencil.push_back(lookup(Kind::curvature, point, false));
      lin.common.assign(stages * n, 1);
      for (const Evaluation& e : lin.stencil) {
        for (std::size_t i = 0; i < lin.common.size(); ++i)
          lin.common[i] = lin.common[i] && e.both[i];
      }
      // Per point: its part's 1 / (V sqrt(points compared)), so that the squares sum to
      // the objective; a point in several regions, the root of the sum of their squares.
      lin.weight.assign(stages * n, 0.0);
      for (std::size_t s = 0; s < stages; ++s) {
        for (std::size_t k = 0; k < parts; ++k) {
          const auto in_part = [&](std::size_t i) {
            return lin.common[s * n + i] && (regions.empty() || regions[k].points[i]);
          };
          std::size_t c = 0;
          for (std::size_t i = 0; i < n; ++i)
            c += in_part(i);
          if (c == 0)
            continue;
          const double w = 1.0 / (speed[s][k] * std::sqrt(static_cast<double>(c)));
          for (std::size_t i = 0; i < n; ++i) {
            if (!in_part(i))
              continue;
            double& point = lin.weight[s * n + i];
            point = regions.empty() ? w : std::hypot(point, w);
          }
        }
        for (std::size_t i = 0; i < n; ++i) {
          if (!(lin.weight[s * n + i] > 0))
            lin.common[s * n + i] = 0;  // in no region: not in the objective
          lin.rows += 2 * lin.common[s * n + i];
        }
      }
      const auto residual = [&](const Evaluation& e) {
        Eigen::VectorXd r(static_cast<Eigen::Index>(lin.rows));
        Eigen::Index j = 0;
        for (std::size_t s = 0; s < stages; ++s) {
          for (std::size_t i = 0; i < n; ++i) {
            if (!lin.common[s * n + i])
              continue;
            r[j++] = lin.weight[s * n + i] * e.differences[2 * (s * n + i)];
            r[j++] = lin.weight[s * n + i] * e.differences[2 * (s * n + i) + 1];
          }
        }
        return r;
      };
      lin.r0 = residual(lin.stencil[0]);
      lin.jacobian.resize(static_cast<Eigen::Index>(lin.rows), static_cast<Eigen::Index>(p));
      for (std::size_t k = 0; k < p; ++k) {
        // Measured minus simulated: the residual's derivative is minus the simulation's.
        lin.jacobian.col(static_cast<Eigen::Index>(k)) =
            (residual(lin.stencil[1 + 2 * k]) - residual(lin.stencil[2 + 2 * k])) / spans[k];
      }
      return lin;
    };
    Linearisation lin = linearise(best_values);
    // Gauss–Newton steps from BOBYQA's optimum (a Levenberg–Marquardt polish without
    // damping): the stencil's secant slopes span the bumps of a particle run's objective
    // that can hold BOBYQA's last, small trust region. A step is kept where it lowers the
    // objective.
    for (std::int64_t step = 0; step < params.polish_steps; ++step) {
      const Eigen::MatrixXd normal = lin.jacobian.transpose() * lin.jacobian;
      if (!(normal.determinant() > 0))
        break;
      const Eigen::VectorXd delta = -normal.ldlt().solve(lin.jacobian.transpose() * lin.r0);
      std::vector<double> values = best_values;
      for (std::size_t k = 0; k < p; ++k) {
        const auto& q = params.parameters[k];
        values[k] =
            std::clamp(best_values[k] + delta[static_cast<Eigen::Index>(k)], q.lower, q.upper);
      }
      if (values == best_values)
        break;
      const Evaluation e = lookup(Kind::polish, values, false);
      log::info("calibrate: Gauss-Newton step to ", describe(params.parameters, values), " -> ",
                e.objective, e.objective < best_objective ? " (kept)" : " (not kept)");
      if (!(e.objective < best_objective))
        break;
      best_objective = e.objective;
      best_values = values;
      best_rmse = e.stage_rmse;
      ++result.polish_steps;
      lin = linearise(best_values);
    }
    result.best = best_values;
    result.objective = best_objective;
    result.stage_rmse = best_rmse;
    const std::vector<double>& weight = lin.weight;
    const std::vector<std::uint8_t>& common = lin.common;
    const std::vector<Evaluation>& stencil = lin.stencil;
    const std::size_t rows = lin.rows;
    const Eigen::VectorXd& r0 = lin.r0;
    const Eigen::MatrixXd& jacobian = lin.jacobian;
    std::vector<double> centre(p);
    for (std::size_t k = 0; k < p; ++k) {
      const auto& q = params.parameters[k];
      centre[k] = (best_values[k] - q.lower) / (q.upper - q.lower);
    }
    // Neighbouring residuals are not independent (facets overlap, the integration matrix
    // averages them, and what the simulation misses at one stage it misses at the next):
    // the residual's lag-one autocorrelation along x, y and the stages, each turned into
    // the variance inflation (1 + ρ) / (1 − ρ) of a first-order autoregressive series
    // (Bayley & Hammersley 1946), gives the grid points per independent error.
    {
      const int nx = measurement.layout.nx(), ny = measurement.layout.ny();
      const Evaluation& e = stencil[0];
      const auto value = [&](std::size_t s, int ix, int iy, int c) {
        const std::size_t i = s * n + static_cast<std::size_t>(iy * nx + ix);
        return weight[i] * e.differences[2 * i + static_cast<std::size_t>(c)];
      };
      const auto in = [&](std::size_t s, int ix, int iy) {
        return common[s * n + static_cast<std::size_t>(iy * nx + ix)] != 0;
      };
      double sum[3] = {0, 0, 0}, norm[3] = {0, 0, 0};
      for (std::size_t s = 0; s < stages; ++s) {
        for (int iy = 0; iy < ny; ++iy) {
          for (int ix = 0; ix < nx; ++ix) {
            if (!in(s, ix, iy))
              continue;
            const int next[3][3] = {{ix + 1, iy, 0}, {ix, iy + 1, 0}, {ix, iy, 1}};
            for (int d = 0; d < 3; ++d) {
              const int jx = next[d][0], jy = next[d][1];
              const std::size_t t = s + static_cast<std::size_t>(next[d][2]);
              if (jx >= nx || jy >= ny || t >= stages || !in(t, jx, jy))
                continue;
              for (int c = 0; c < 2; ++c) {
                const double a = value(s, ix, iy, c), b = value(t, jx, jy, c);
                sum[d] += a * b;
                norm[d] += 0.5 * (a * a + b * b);
              }
            }
          }
        }
      }
      result.independence = 1;
      for (int d = 0; d < 3; ++d) {
        const double rho = norm[d] > 0 ? std::clamp(sum[d] / norm[d], 0.0, 0.95) : 0.0;
        result.autocorrelation[static_cast<std::size_t>(d)] = rho;
        result.independence *= (1 + rho) / (1 - rho);
      }
    }
    const double dof = static_cast<double>(rows) - static_cast<double>(p);
    if (!(dof > 0))
      throw InputError("too few compared points at the optimum (" + std::to_string(rows / 2) +
                       ") to estimate the uncertainty of " + std::to_string(p) + " parameters");
    const double s2 = r0.squaredNorm() / dof;
    result.residual_rms = std::sqrt(s2);
    // A parameter that moves no residual is not determined by the field: infinite σ; the
    // others from the matrix of those that move.
    std::vector<Eigen::Index> moving;
    for (std::size_t k = 0; k < p; ++k) {
      if (jacobian.col(static_cast<Eigen::Index>(k)).squaredNorm() > 0)
        moving.push_back(static_cast<Eigen::Index>(k));
    }
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    result.sigma.assign(p, inf);
    result.sigma_residual.assign(p, inf);
    result.sigma_measurement.assign(p, nan);
    result.correlation.assign(p * p, nan);
    if (!moving.empty()) {
      const auto q = static_cast<Eigen::Index>(moving.size());
      Eigen::MatrixXd j(jacobian.rows(), q);
      for (Eigen::Index a = 0; a < q; ++a)
        j.col(a) = jacobian.col(moving[static_cast<std::size_t>(a)]);
      const Eigen::MatrixXd inverse =
          (j.transpose() * j).completeOrthogonalDecomposition().pseudoInverse();
      const Eigen::MatrixXd residual_part = result.independence * s2 * inverse;
      // The measurement's own noise carried through the least-squares estimate by the
      // sandwich (JᵀJ)⁻¹ Jᵀ Σ J (JᵀJ)⁻¹, the covariance A Σ Aᵀ of the linearised estimate
      // A r with A = (JᵀJ)⁻¹ Jᵀ (Seber & Wild 1989, Nonlinear Regression), Σ the
      // covariance of the weighted measured velocities. A pixel two facets share carries the same
      // noise into both: their errors correlate by the share of pixels in common, the model the
      // DIC's own k × k integration uses (docs/validation.md), carried through that
      // integration here as well. Components and stages are taken as independent.
      const MeasurementNoise noise =
          measurement_noise_moments(measurement, stages, common, weight, measured_sigma, j);
      result.measured_points = noise.points;
      result.unmeasured_points = noise.missing;
      Eigen::MatrixXd covariance = residual_part;
      Eigen::MatrixXd measurement_part;
      if (noise.points > 0) {
        measurement_part = inverse * noise.correlated * inverse;
        covariance += measurement_part;
        const Eigen::MatrixXd independent = inverse * noise.independent * inverse;
        for (Eigen::Index a = 0; a < q; ++a) {
          log::info(
              "calibrate: ",
              params.parameters[static_cast<std::size_t>(moving[static_cast<std::size_t>(a)])].key,
              ": measurement part ", std::sqrt(std::max(0.0, measurement_part(a, a))), " (",
              std::sqrt(std::max(0.0, independent(a, a))), " were the facets' errors independent)");
        }
      }
      if (noise.missing > 0)
        log::warn("calibrate: ", noise.missing, " of ", noise.missing + noise.points,
                  " compared points carry no measurement uncertainty: the measurement part "
                  "leaves them out");
      const auto root = [&](double var) { return var > 0 ? std::sqrt(var) : inf; };
      for (Eigen::Index a = 0; a < q; ++a) {
        const auto ka = static_cast<std::size_t>(moving[static_cast<std::size_t>(a)]);
        const double var = covariance(a, a);
        result.sigma[ka] = root(var);
        result.sigma_residual[ka] = root(residual_part(a, a));
        if (noise.points > 0)
          result.sigma_measurement[ka] = std::sqrt(std::max(0.0, measurement_part(a, a)));
        for (Eigen::Index b = 0; b < q; ++b) {
          const auto kb = static_cast<std::size_t>(moving[static_cast<std::size_t>(b)]);
          result.correlation[ka * p + kb] = covariance(a, b) / std::sqrt(var * covariance(b, b));
        }
      }
    }
    for (std::size_t k = 0; k < p; ++k) {
      if (!std::isfinite(result.sigma[k]))
        log::warn("calibrate: ", params.parameters[k].key,
                  " moves no compared velocity at the optimum: the measurement does not "
                  "determine it");
    }

    // The objective along each parameter's bounds through the optimum.
    if (params.profile_points >= 2) {
      const auto points = static_cast<std::size_t>(params.profile_points);
      result.profile_values.assign(p, {});
      result.profile_objective.assign(p, {});
      {
        std::vector<std::vector<double>> along;
        for (std::size_t k = 0; k < p; ++k) {
          for (std::size_t i = 0; i < points; ++i) {
            std::vector<double> y = centre;
            y[k] = static_cast<double>(i) / static_cast<double>(points - 1);
            along.push_back(physical(y));
          }
        }
        prefetch(Kind::profile, along);
      }
      for (std::size_t k = 0; k < p; ++k) {
        for (std::size_t i = 0; i < points; ++i) {
          std::vector<double> y = centre;
          y[k] = static_cast<double>(i) / static_cast<double>(points - 1);
          const std::vector<double> values = physical(y);
          const Evaluation e = lookup(Kind::profile, values, false);
          result.profile_values[k].push_back(values[k]);
          result.profile_objective[k].push_back(e.objective);
          log::info("calibrate: profile of ", params.parameters[k].key, ": ", values[k], " -> ",
                    e.objective);
        }
      }
    }
    if (!params.best_simulation.empty()) {
      log::info("calibrate: the best run into ", params.best_simulation.string());
      eval.simulate(best_values, params.best_simulation);
    }
    if (!params.plot.empty() && !result.profile_values.empty())
      write_plot(params.plot, params, result);
  }
  file.write_result(result, params);
  file.close();
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

CalibrationResult read_calibration_result(const fs::path& path) {
  h5::File file = h5::open_grainflow_file(path, "calibration", nullptr, kCalibrationFormatVersion);
  const hid_t root = file.id();
  if (!h5::exists(root, "/result"))
    throw InputError(path.string() + ": the calibration holds no result yet");
  CalibrationResult r;
  r.best = h5::read_dataset<double>(root, "/result/best").data;
  r.stage_rmse = h5::read_dataset<double>(root, "/result/stage_rmse").data;
  const h5::Handle group = h5::open_group(root, "/result");
  r.objective = h5::read_real_attribute(group.get(), "objective");
  r.converged = h5::read_integer_attribute(group.get(), "converged") == 1;
  r.stop_reason = h5::read_string_attribute(group.get(), "stop_reason");
  r.evaluations = static_cast<std::size_t>(h5::read_integer_attribute(group.get(), "evaluations"));
  r.polish_steps =
      static_cast<std::size_t>(h5::read_integer_attribute(group.get(), "polish_steps"));
  if (r.converged) {
    r.sigma = h5::read_dataset<double>(root, "/result/sigma").data;
    r.correlation = h5::read_dataset<double>(root, "/result/correlation").data;
    // Version 1 files hold the residual's part alone.
    if (h5::exists(root, "/result/sigma_measurement")) {
      r.sigma_residual = h5::read_dataset<double>(root, "/result/sigma_residual").data;
      r.sigma_measurement = h5::read_dataset<double>(root, "/result/sigma_measurement").data;
      r.measured_points =
          static_cast<std::size_t>(h5::read_integer_attribute(group.get(), "measured_points"));
      r.unmeasured_points =
          static_cast<std::size_t>(h5::read_integer_attribute(group.get(), "unmeasured_points"));
    } else {
      r.sigma_residual = r.sigma;
      r.sigma_measurement.assign(r.sigma.size(), std::numeric_limits<double>::quiet_NaN());
    }
    r.residual_rms = h5::read_real_attribute(group.get(), "residual_rms");
    r.independence = h5::read_real_attribute(group.get(), "independence");
    const std::vector<double> rho = h5::read_reals_attribute(group.get(), "autocorrelation");
    for (std::size_t d = 0; d < 3 && d < rho.size(); ++d)
      r.autocorrelation[d] = rho[d];
  }
  return r;
}

}  // namespace grainflow::compare
