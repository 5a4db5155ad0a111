#pragma once
// DSP vs SPH over a whole run (`grainflow compare`): for every DIC pair, the simulation's
// particle velocities at the pair's time (linear in time between snapshots, particle by
// particle; the nearest snapshot where the particles have no stable ids), resampled onto the DIC
// facets and filtered the way the DIC measured (measurement_filter.h), subtracted from the
// measurement; metrics per component and stage, profiles along lines, an HDF5 file (kind "compare",
// docs/formats.md) with an XDMF sidecar, a JSON summary, and maps (DIC | SPH | difference per row
// for vx, vy and |v|, one PNG per stage and an MP4/AVI of the series).
//
// Velocities are compared, and written, in the simulation's physical axes (metres, y up;
// OutputAxes::physical) or in image axes (x right, y down; OutputAxes::image), in m/s;
// either way the DIC run's own choice of physical y direction does not matter.
//
// Threading: run from one thread (HDF5); the resampling inside uses OpenMP.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grainflow/compare/alignment.h"
#include "grainflow/compare/measurement.h"
#include "grainflow/compare/measurement_filter.h"
#include "grainflow/compare/metrics.h"
#include "grainflow/compare/render.h"
#include "grainflow/compare/resample.h"

namespace grainflow::compare {

// A simulation as the comparison needs it: snapshot times and a loader (with velocities).
struct SimulationSeries {
  std::string name;                                   // for messages (the file)
  std::vector<double> times;                          // ascending [s]
  std::function<ParticleSnapshot(std::size_t)> load;  // snapshot k, velocities included
  std::function<WallLines(double)> walls;             // wall geometry at time t; may be empty
  double smoothing_length = 0;                        // the run's h [m]
  // False where the snapshots carry no particle ids that follow a particle from one
  // snapshot to the next: the comparison then takes the snapshot nearest in time.
  bool stable_ids = true;
};

// A straight line in image pixels along which both fields are sampled (paper A fig. 15).
struct ProfileLine {
  std::string name;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // [px]
  int samples = 101;
};

// The maps' files: pictures, or vector figures (SVG, PDF) where the build has cairo
// (dic/vector_figure.h), with the camera image under each colour map embedded as a picture.
enum class MapFormat { png, svg, pdf };
MapFormat map_format_from_name(const std::string& name);  // ConfigError naming the value
std::string map_format_name(MapFormat format);
// "stage_0007.svg": pair 7's map in the maps folder.
std::string map_file_name(std::size_t pair, MapFormat format);

struct MapParams {
  std::filesystem::path folder;       // empty: no maps
  MapFormat format = MapFormat::png;  // svg or pdf: ConfigError in a build without cairo
  std::filesystem::path video;   // empty: no video
  double video_fps = 10;
  std::optional<double> speed_max;       // colour limit of |v| (and of +-vx, vy) [m/s]
  std::optional<double> difference_max;  // symmetric limit of the differences [m/s]
  // Without difference_max: the limit is this percentile of |difference| over every
  // stage's vx, vy and |v| differences (difference_limit()), so that a few outliers at
  // the material's edge do not wash out the rest of the map.
  double difference_percentile = 98;
};

// The symmetric colour limit of difference maps: the `percent` percentile of |difference|
// (dic::magnitude_percentile), 1 where there is none or it is zero.
double difference_limit(const std::vector<double>& differences, double percent);

// The axes of the compared vector components and of the output's positions.
enum class OutputAxes {
  physical,  // the simulation's: metres, y up (the alignment's inverse applied)
  image      // the camera image's: x right, y down (px positions)
};
// "physical" or "image", the `axes` attribute of every dataset that depends on it.
const char* axes_name(OutputAxes axes);

// A named set of grid points (row-major, 1 where it belongs) with metrics of its own.
struct NamedRegion {
  std::string name;
  std::vector<std::uint8_t> points;
};

struct ComparisonParams {
  Alignment alignment;
  OutputAxes axes = OutputAxes::physical;
  ResampleParams resample;
  MeasurementFilterParams filter;  // integration_k is taken from the DIC file
  std::vector<ProfileLine> profiles;
  MapParams maps;
  // Per grid point (row-major), 1 where it is compared; empty: every point. A point
  // outside counts as covered by neither side (metrics, coverage, `both`).
  std::vector<std::uint8_t> region;
  // Named parts of the grid with metrics of their own (within `region`); they may overlap.
  std::vector<NamedRegion> regions;
};

// The grid points whose centre lies on a non-zero pixel of `mask` (the grid's pixels: the
// camera image of a grainflow DIC result or of px vector files). InputError naming the
// file when it cannot be read, holds no non-zero pixel, or does not reach every centre.
std::vector<std::uint8_t> region_from_mask(const std::filesystem::path& mask,
                                           const FacetLayout& layout);

// The grid points whose centre lies, through the alignment, inside the rectangle
// [x0, x1] x [y0, y1] of the simulation's axes [m].
std::vector<std::uint8_t> region_from_box(const Alignment& alignment, const FacetLayout& layout,
                                          double x0, double y0, double x1, double y1);

// Metrics of one named region at one stage.
struct RegionMetrics {
  std::string name;
  Metrics vx, vy, speed;
};

struct StageMetrics {
  double time = 0, sim_time = 0;
  Metrics vx, vy, speed;
  std::vector<RegionMetrics> regions;  // in the order of ComparisonParams::regions
};

struct ComparisonSummary {
  std::vector<StageMetrics> stages;
  std::size_t skipped_stages = 0;  // outside the simulated time span
  std::vector<std::filesystem::path> maps;
  double seconds = 0;
};

// One stage compared on the DIC grid, as run_comparison computes it before writing it:
// the measurement (0 where unusable, the region applied), the simulation filtered as
// measured, the points both cover, and the metrics.
struct StageComparison {
  StageMetrics metrics;
  MeasuredStage measured;
  SimulatedOnGrid simulated;
  std::vector<std::uint8_t> both;
};

// The comparison of the chosen stages (indices into dic.times) without any file: for
// work that compares many simulations with one measurement (calibration). InputError
// naming the stage when the measurement does not have it or the simulation does not
// cover its time.
std::vector<StageComparison> compare_stages(const MeasurementSeries& dic,
                                            const SimulationSeries& sim,
                                            const ComparisonParams& params,
                                            const std::vector<std::size_t>& stages);

// Writes `output` (HDF5), its .xmf and .json beside it, and the maps. InputError when the
// two do not overlap in time or in space (naming both spans); ConfigError for a bad line.
ComparisonSummary run_comparison(const MeasurementSeries& dic, const SimulationSeries& sim,
                                 const ComparisonParams& params,
                                 const std::filesystem::path& output,
                                 const std::string& config_toml);

}  // namespace grainflow::compare
