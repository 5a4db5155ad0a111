// `grainflow compare`: DSP vs SPH on the DIC grid, with error maps and metrics.

#include <cmath>
#include <cstdio>
#include <iostream>

#include "alignment_keys.h"
#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/compare/comparison.h"
#include "grainflow/compare/external_measurement.h"
#include "grainflow/compare/external_simulation.h"
#include "grainflow/compare/measurement.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/dic/vector_figure.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema compare_schema() {
  config::Schema s;
  s.required("input.dic", Kind::string,
             "DIC result (grainflow correlate, .h5: Eulerian, or Lagrangian compared on its "
             "moving facets), or another tool's vector files (CSV/TXT, Tecplot, PIVlab's or "
             "Ncorr's .mat; one file, a printf pattern or a glob)")
      .cli_alias = "--dic";
  s.required("input.sph", Kind::string,
             "SPH result (grainflow simulate, .h5), or another solver's snapshots (.pvd; "
             ".vtp/.vtu or CSV files: one, a printf pattern or a glob)")
      .cli_alias = "--sph";
  s.required("output.file", Kind::string, "Comparison file (HDF5; .xmf and .json beside it)")
      .cli_alias = "-o,--output";
  s.optional("output.maps", Kind::string,
             "Folder for one map per stage (stage_NNNN.png, or .svg/.pdf with maps.format)")
      .cli_alias = "--maps";
  s.choice("maps.format", "png", {"png", "svg", "pdf"},
           "File format of the maps: png, or svg and pdf (vector figures; builds with cairo)");
  s.optional("output.video", Kind::string, "Video of the maps (.mp4 or .avi)").cli_alias =
      "--video";
  auto& vfps = s.real("output.video_fps", 10.0, "Frame rate of the video", "1/s");
  vfps.min = 0;
  vfps.min_exclusive = true;
  s.choice("output.axes", "physical", {"physical", "image"},
           "Axes of the output's vectors: the simulation's (x right, y up, through the "
           "alignment) or the image's (x right, y down)");

  // Another tool's vector files: what their columns do not say.
  s.choice("dic.units", "header", {"header", "px", "mm", "m"},
           "Unit of the vector files' x, y where the header names none in brackets");
  s.choice("dic.vector_units", "header", {"header", "m/s", "mm/s", "px/s", "m", "mm", "px"},
           "Unit of the vector files' vectors where the header names none: a velocity, or a "
           "displacement over one frame interval (with dic.fps)");
  s.optional("dic.columns", Kind::string_list,
             "The vector files' columns to read: x, y, vector x, vector y (default: by name)")
      .list_size = 4;
  s.optional("dic.y_axis", Kind::string,
             "Direction of the vector files' y axis, up or down (required for them)");
  auto& dic_scale =
      s.optional("dic.scale", Kind::real, "Object size of one pixel of px vector files", "mm/px");
  dic_scale.min = 0;
  dic_scale.min_exclusive = true;
  auto& dic_fps =
      s.optional("dic.fps", Kind::real,
                 "Frame rate, for displacement columns (u, v per frame interval)", "1/s");
  dic_fps.min = 0;
  dic_fps.min_exclusive = true;
  s.optional("dic.times", Kind::real_list, "Stage time of each vector file", "s");
  auto& dic_interval =
      s.optional("dic.interval", Kind::real, "Time between the vector files' stages", "s");
  dic_interval.min = 0;
  dic_interval.min_exclusive = true;
  s.real("dic.start_time", 0.0, "Time of the first vector file, with dic.interval", "s");
  s.choice("dic.mat_fields", "filtered", {"original", "filtered", "smoothed"},
           "PIVlab MAT files: the correlation's own vectors, those after PIVlab's validation, "
           "or after its smoothing");
  auto& window = s.optional("dic.window", Kind::real,
                            "What one vector averages (interrogation window), in the files' "
                            "coordinate unit (default: the grid step)");
  window.min = 0;
  window.min_exclusive = true;
  // Another solver's snapshots.
  s.optional("sph.times", Kind::real_list, "Time of each snapshot file (without a time column)",
             "s");
  auto& sph_interval = s.optional("sph.interval", Kind::real, "Time between snapshot files", "s");
  sph_interval.min = 0;
  sph_interval.min_exclusive = true;
  s.real("sph.start_time", 0.0, "Time of the first snapshot file, with sph.interval", "s");
  s.optional("sph.plane", Kind::string,
             "The solver axes seen by the camera: xy (default), xz or yz");
  s.optional("sph.section", Kind::string,
             "A 3-D run's section: axis=position,half_thickness (e.g. z=0.01,0.002)", "m");
  auto& spacing = s.optional("sph.spacing", Kind::real,
                             "Initial particle spacing, where the snapshots carry no volumes "
                             "(and h = 1.2 spacing without resample.smoothing_length)",
                             "m");
  spacing.min = 0;
  spacing.min_exclusive = true;

  add_alignment_keys(s);

  add_grid_keys(s);
  add_named_region_keys(s);
  s.optional("profiles.lines", Kind::real_list,
             "Profile lines x0, y0, x1, y1 (4 numbers per line) in pixels", "px");
  auto& samples = s.integer("profiles.samples", 101, "Samples along each profile line");
  samples.min = 2;
  samples.max = 100000;
  auto& speed_max =
      s.optional("maps.speed_max", Kind::real,
                 "Colour limit of the velocity maps (default: from the series)", "m/s");
  speed_max.min = 0;
  speed_max.min_exclusive = true;
  auto& diff_max = s.optional("maps.difference_max", Kind::real,
                              "Symmetric colour limit of the differences (default: "
                              "maps.difference_percentile of |DIC - SPH| over the series)",
                              "m/s");
  diff_max.min = 0;
  diff_max.min_exclusive = true;
  auto& percentile = s.real("maps.difference_percentile", 98.0,
                            "Percentile of |DIC - SPH| (vx, vy, |v|, every stage) that sets the "
                            "difference maps' limits without maps.difference_max",
                            "%");
  percentile.min = 50;
  percentile.max = 100;
  return s;
}

// grainflow's own files are HDF5; anything else is another tool's.
bool is_grainflow_file(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".h5" || ext == ".hdf5" || ext == ".H5";
}

// The keys that describe other tools' files make no sense with grainflow's own.
void refuse_keys(const config::Config& c, std::initializer_list<const char*> keys,
                 const std::string& input) {
  for (const char* key : keys) {
    if (c.has(key))
      c.fail(key, "describes another tool's files; " + input + " is grainflow's own");
  }
}

compare::MeasurementSeries open_measurement(const config::Config& c) {
  const std::string input = c.string("input.dic");
  if (is_grainflow_file(input)) {
    refuse_keys(c,
                {"dic.columns", "dic.y_axis", "dic.scale", "dic.fps", "dic.times", "dic.interval",
                 "dic.window"},
                input);
    return compare::open_dic_result(input);
  }
  compare::ExternalMeasurementParams p;
  const std::string units = c.string("dic.units");
  p.units = units == "px"   ? compare::LengthUnit::px
            : units == "mm" ? compare::LengthUnit::mm
            : units == "m"  ? compare::LengthUnit::m
                            : compare::LengthUnit::unknown;
  if (c.string("dic.vector_units") != "header")
    p.vector_units = c.string("dic.vector_units");
  if (c.has("dic.columns"))
    p.columns = c.strings("dic.columns");
  if (c.has("dic.y_axis")) {
    const std::string y = c.string("dic.y_axis");
    if (y != "up" && y != "down")
      c.fail("dic.y_axis", "'" + y + "': expected up or down");
    p.y_up = y == "up";
  }
  if (c.has("dic.scale"))
    p.scale = c.real("dic.scale") * 1e-3;
  if (c.has("dic.fps"))
    p.fps = c.real("dic.fps");
  if (c.has("dic.times"))
    p.times = c.reals("dic.times");
  if (c.has("dic.interval"))
    p.interval = c.real("dic.interval");
  p.start_time = c.real("dic.start_time");
  if (c.has("dic.window"))
    p.window = c.real("dic.window");
  p.mat_fields = c.string("dic.mat_fields");
  return compare::open_external_measurement(input, p);
}

compare::SimulationSeries open_simulation_series(const config::Config& c) {
  const std::string input = c.string("input.sph");
  if (is_grainflow_file(input)) {
    refuse_keys(c, {"sph.times", "sph.interval", "sph.plane", "sph.spacing"}, input);
    if (c.has("sph.section"))
      return compare::open_simulation(input, compare::parse_section(c.string("sph.section")));
    return compare::open_simulation(input);
  }
  compare::ExternalSimulationParams p;
  if (c.has("sph.section"))
    p.section = compare::parse_section(c.string("sph.section"));
  if (c.has("sph.plane")) {
    const std::string plane = c.string("sph.plane");
    if (plane != "xy" && plane != "xz" && plane != "yz")
      c.fail("sph.plane", "'" + plane + "': expected xy, xz or yz");
    p.plane = {plane[0] - 'x', plane[1] - 'x'};
  } else if (p.section) {
    // The two axes the section does not cut, in order.
    p.plane = p.section->axis == 0   ? std::array<int, 2>{1, 2}
              : p.section->axis == 1 ? std::array<int, 2>{0, 2}
                                     : std::array<int, 2>{0, 1};
  }
  if (c.has("sph.times"))
    p.times = c.reals("sph.times");
  if (c.has("sph.interval"))
    p.interval = c.real("sph.interval");
  p.start_time = c.real("sph.start_time");
  if (c.has("sph.spacing"))
    p.spacing = c.real("sph.spacing");
  if (c.has("resample.smoothing_length"))
    p.smoothing_length = c.real("resample.smoothing_length");
  return compare::open_external_simulation(input, p);
}

void run_compare(const config::Config& c) {
  // Maps in a format this build cannot write are refused before any input is read.
  const compare::MapFormat map_format = compare::map_format_from_name(c.string("maps.format"));
  if (c.has("output.maps") && map_format != compare::MapFormat::png &&
      !dic::vector_figures_available()) {
    c.fail("maps.format",
           dic::vector_figures_missing(std::filesystem::path(c.string("output.maps")) /
                                       compare::map_file_name(0, map_format)));
  }
  compare::MeasurementSeries dic = open_measurement(c);
  const compare::SimulationSeries sim = open_simulation_series(c);
  compare::ComparisonParams p;
  p.alignment = alignment_from_keys(c, dic);
  grid_params_from_keys(c, dic, sim.smoothing_length, p);
  named_regions_from_keys(c, dic, p);
  p.axes = c.string("output.axes") == "image" ? compare::OutputAxes::image
                                              : compare::OutputAxes::physical;
  if (c.has("profiles.lines")) {
    const auto& v = c.reals("profiles.lines");
    if (v.size() % 4 != 0)
      c.fail("profiles.lines", "needs 4 numbers (x0, y0, x1, y1) per line");
    for (std::size_t i = 0; i + 3 < v.size(); i += 4) {
      p.profiles.push_back({"line" + std::to_string(i / 4), v[i], v[i + 1], v[i + 2], v[i + 3],
                            static_cast<int>(c.integer("profiles.samples"))});
    }
  }
  if (c.has("output.maps"))
    p.maps.folder = c.string("output.maps");
  p.maps.format = map_format;
  if (c.has("output.video"))
    p.maps.video = c.string("output.video");
  p.maps.video_fps = c.real("output.video_fps");
  if (c.has("maps.speed_max"))
    p.maps.speed_max = c.real("maps.speed_max");
  if (c.has("maps.difference_max"))
    p.maps.difference_max = c.real("maps.difference_max");
  p.maps.difference_percentile = c.real("maps.difference_percentile");

  const std::filesystem::path output = c.string("output.file");
  RunFiles files(c);
  files.input("input.dic", c.string("input.dic"));
  files.input("input.sph", c.string("input.sph"));
  if (c.has("region.mask"))
    files.input("region.mask", c.string("region.mask"));
  if (c.has("region.masks")) {
    for (const std::string& entry : c.strings("region.masks")) {
      const auto eq = entry.find('=');
      if (eq != std::string::npos)
        files.input("region.masks", entry.substr(eq + 1));
    }
  }
  files.output("output.file", output);
  files.output("the XDMF sidecar of output.file", sidecar_path(output, ".xmf"));
  files.output("the summary of output.file", sidecar_path(output, ".json"));
  if (!p.maps.folder.empty()) {
    files.output_series("a map of output.maps",
                        (p.maps.folder / ("stage_%04d." + c.string("maps.format"))).string(), 0,
                        static_cast<std::int64_t>(dic.times.size()));
  }
  files.output("output.video", p.maps.video);
  files.check();
  const OutputLock lock({output, sidecar_path(output, ".xmf"), sidecar_path(output, ".json"),
                         std::filesystem::path(p.maps.video)});
  const auto summary = compare::run_comparison(dic, sim, p, output, c.to_toml());
  double rmse = 0, bias = 0, coverage = 0;
  int n = 0;
  for (const auto& stage : summary.stages) {
    if (!std::isfinite(stage.vy.rmse))
      continue;
    rmse += stage.vy.rmse;
    bias += stage.vy.bias;
    coverage += stage.vy.coverage;
    ++n;
  }
  std::filesystem::path json = output;
  json.replace_extension(".json");
  std::cout << "compared " << summary.stages.size() << " stages";
  if (n > 0) {
    std::cout << ": mean vy RMSE " << rmse / n << " m/s, bias " << bias / n << " m/s, coverage "
              << coverage / n;
  }
  std::cout << "\nwrote " << output.string() << ", " << json.string();
  if (!summary.maps.empty()) {
    const bool video = !p.maps.video.empty();
    const std::size_t pictures = summary.maps.size() - (video ? 1 : 0);
    if (pictures > 0)
      std::cout << ", " << pictures << " maps in " << p.maps.folder.string();
    if (video)
      std::cout << ", " << p.maps.video.string();
  }
  std::cout << "\n";
}

}  // namespace

Subcommand make_compare_command() {
  Subcommand command;
  command.name = "compare";
  command.summary = "Compare a DIC result with an SPH run on the DIC grid (error maps, metrics)";
  command.description =
      "The simulated particle velocities are resampled onto the DIC facets (moving least\n"
      "squares), averaged over each facet window and passed through the same integration\n"
      "matrix as the measurement, then subtracted (DIC - SPH). Pixels map to simulation\n"
      "coordinates through the DIC run's camera calibration unless align.* says otherwise.\n"
      "  grainflow compare --dic run.h5 --sph sim.h5 -o cmp.h5 --maps maps/\n"
      "A Lagrangian result (correlate --mode lagrangian) is compared at its facets'\n"
      "mid-positions and the middle of each stage interval (no maps or profiles).\n"
      "Other tools' data (docs/formats.md, \"Data from other tools\"): vector files per stage\n"
      "and another solver's snapshots, e.g.\n"
      "  grainflow compare --dic 'piv_%04d.csv' --dic.y_axis up --dic.interval 0.001 \\\n"
      "      --sph run/PartFluid.pvd --sph.plane xz --sph.spacing 0.002 -o cmp.h5";
  command.schema = compare_schema;
  command.run = run_compare;
  return command;
}

}  // namespace grainflow::tools
