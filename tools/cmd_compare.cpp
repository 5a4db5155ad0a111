// `grainflow compare`: DSP vs SPH on the DIC grid, with error maps and metrics.

#include <cmath>
#include <iostream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/compare/comparison.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/dic/result_reader.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema compare_schema() {
  config::Schema s;
  s.required("input.dic", Kind::string, "DIC result file (grainflow correlate)").cli_alias =
      "--dic";
  s.required("input.sph", Kind::string, "SPH result file (grainflow simulate)").cli_alias = "--sph";
  s.required("output.file", Kind::string, "Comparison file (HDF5; .xmf and .json beside it)")
      .cli_alias = "-o,--output";
  s.optional("output.maps", Kind::string, "Folder for one PNG map per stage").cli_alias = "--maps";
  s.optional("output.video", Kind::string, "Video of the maps (.mp4 or .avi)").cli_alias =
      "--video";
  auto& vfps = s.real("output.video_fps", 10.0, "Frame rate of the video", "1/s");
  vfps.min = 0;
  vfps.min_exclusive = true;

  auto& scale =
      s.optional("align.scale", Kind::real,
                 "Object size of one pixel (default: the DIC run's camera.scale)", "mm/px");
  scale.min = 0;
  scale.min_exclusive = true;
  auto& origin = s.optional("align.origin", Kind::real_list,
                            "Pixel (x, y) of the simulation origin (default: the DIC run's "
                            "camera.origin)",
                            "px");
  origin.list_size = 2;
  s.choice("align.y_axis", "auto", {"auto", "up", "down"},
           "Direction of the simulation's y in the image (auto: the DIC run's camera.y_axis)");
  s.real("align.rotation", 0.0, "Simulation axes rotated on screen, counter-clockwise", "deg");
  s.real("align.time_offset", 0.0, "Simulation time at DIC stage time 0", "s").cli_alias =
      "--time-offset";

  auto& h = s.optional("resample.smoothing_length", Kind::real,
                       "Kernel h of the resampling (default: the run's h)", "m");
  h.min = 0;
  h.min_exclusive = true;
  auto& support =
      s.real("resample.min_support", 0.5, "Kernel sum below which a point has too little material");
  support.min = 0;
  support.min_exclusive = true;
  support.max = 1;
  auto& step =
      s.integer("filter.sample_step", 1, "Facet-window average: sample every n-th pixel", "px");
  step.min = 1;
  step.max = 64;
  auto& fraction =
      s.real("filter.min_fraction", 0.5, "Share of a facet window that must be material");
  fraction.min = 0;
  fraction.min_exclusive = true;
  fraction.max = 1;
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
  auto& diff_max =
      s.optional("maps.difference_max", Kind::real,
                 "Symmetric colour limit of the differences (default: from the series)", "m/s");
  diff_max.min = 0;
  diff_max.min_exclusive = true;
  return s;
}

void run_compare(const config::Config& c) {
  const dic::DicResultReader dic(c.string("input.dic"));
  if (dic.lagrangian()) {
    // Its facets move with the material; the comparison resamples SPH onto a fixed grid.
    throw InputError(c.string("input.dic") +
                     ": a Lagrangian result; compare needs the Eulerian mode's fixed grid "
                     "(correlate --mode eulerian)");
  }
  // Velocities are compared in m/s: a run correlated without a frame rate or a scale
  // holds px or frames, which no simulation can be set against.
  if (!dic.physical().fps_known || !dic.physical().scale_known) {
    const bool both = !dic.physical().fps_known && !dic.physical().scale_known;
    throw InputError(
        c.string("input.dic") + ": correlated without " +
        (both ? std::string("a frame rate or a scale")
              : !dic.physical().fps_known ? "a frame rate" : "a scale") +
        " (velocities in " + dic::velocity_unit(dic.physical()) +
        "); compare needs m/s: rerun correlate with " +
        (both ? "camera.fps and camera.scale (--fps, --scale)"
              : !dic.physical().fps_known ? "camera.fps (--fps)" : "camera.scale (--scale)"));
  }
  const compare::SimulationSeries sim = compare::open_simulation(c.string("input.sph"));
  compare::ComparisonParams p;
  const auto& physical = dic.physical();
  p.alignment.scale = c.has("align.scale") ? c.real("align.scale") * 1e-3 : physical.metres_per_px;
  p.alignment.origin_x = c.has("align.origin") ? c.reals("align.origin")[0] : physical.origin_x;
  p.alignment.origin_y = c.has("align.origin") ? c.reals("align.origin")[1] : physical.origin_y;
  const std::string y_axis = c.string("align.y_axis");
  p.alignment.y_up = y_axis == "auto" ? physical.y_up : y_axis == "up";
  p.alignment.rotation_deg = c.real("align.rotation");
  p.alignment.time_offset = c.real("align.time_offset");
  p.resample.smoothing_length = c.has("resample.smoothing_length")
                                    ? c.real("resample.smoothing_length")
                                    : sim.smoothing_length;
  p.resample.min_support = c.real("resample.min_support");
  p.filter.sample_step = static_cast<int>(c.integer("filter.sample_step"));
  p.filter.min_covered_fraction = c.real("filter.min_fraction");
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
  if (c.has("output.video"))
    p.maps.video = c.string("output.video");
  p.maps.video_fps = c.real("output.video_fps");
  if (c.has("maps.speed_max"))
    p.maps.speed_max = c.real("maps.speed_max");
  if (c.has("maps.difference_max"))
    p.maps.difference_max = c.real("maps.difference_max");

  const std::filesystem::path output = c.string("output.file");
  RunFiles files(c);
  files.input("input.dic", c.string("input.dic"));
  files.input("input.sph", c.string("input.sph"));
  files.output("output.file", output);
  files.output("the XDMF sidecar of output.file", sidecar_path(output, ".xmf"));
  files.output("the summary of output.file", sidecar_path(output, ".json"));
  if (!p.maps.folder.empty()) {
    files.output_series("a map of output.maps", (p.maps.folder / "stage_%04d.png").string(), 0,
                        static_cast<std::int64_t>(dic.pairs()));
  }
  files.output("output.video", p.maps.video);
  files.check();
  const OutputLock lock(output);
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
      "The simulated particle velocities are resampled onto the DIC facets (Shepard sum),\n"
      "averaged over each facet window and passed through the same integration matrix as\n"
      "the measurement, then subtracted (DIC - SPH). Pixels map to simulation coordinates\n"
      "through the DIC run's camera calibration unless align.* says otherwise.\n"
      "  grainflow compare --dic run.h5 --sph sim.h5 -o cmp.h5 --maps maps/";
  command.schema = compare_schema;
  command.run = run_compare;
  return command;
}

}  // namespace grainflow::tools
