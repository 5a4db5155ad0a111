#pragma once
// A measured velocity series on a fixed grid as the comparison sees it, whichever tool
// measured it: grainflow's own DIC result (open_dic_result) or another tool's vector
// files (external_measurement.h). The grid is in image pixels (x right, y down); the
// velocities a stage loads are in image axes in m/s, each point flagged usable or not.
//
// Threading: the loaders read files; use a series from one thread (HDF5).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grainflow/compare/measurement_filter.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/image_series.h"

namespace grainflow::compare {

struct MeasuredStage {
  std::vector<double> vx, vy;        // image axes [m/s], row-major ny x nx; 0 where unusable
  std::vector<std::uint8_t> usable;  // 1 where the tool measured the point
  // The standard uncertainty of vx, vy [m/s] where the tool gives one (grainflow's DIC
  // result: sigma_vx, sigma_vy), NaN where not; empty when the tool gives none.
  std::vector<double> sigma_vx, sigma_vy;
};

struct MeasurementSeries {
  std::string name;       // for messages: the file or the file pattern
  FacetLayout layout;     // grid points [px] and the window each vector stands for
  int integration_k = 1;  // the k x k smoothing the measurement applied (odd)
  // The measurement's pixel <-> metre calibration: the default alignment and the
  // physical axes of the XDMF geometry.
  dic::PhysicalParams physical;
  std::vector<double> times;  // stage times [s], ascending
  std::function<MeasuredStage(std::size_t)> load;
  // The camera images behind the maps, where the measurement names them: the series and
  // the position in it of each stage's first frame.
  std::optional<dic::ImageSeriesParams> images;
  std::vector<std::int64_t> frame_a;
};

// grainflow's own Eulerian DIC result. InputError naming the file when it is not one,
// when it is Lagrangian (its facets move; the comparison needs a fixed grid), or when it
// was correlated without a frame rate or a scale (velocities not in m/s).
MeasurementSeries open_dic_result(const std::filesystem::path& path);

}  // namespace grainflow::compare
