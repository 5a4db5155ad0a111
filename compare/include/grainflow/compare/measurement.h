#pragma once
// A measured velocity series on a fixed grid as the comparison sees it, whichever tool
// measured it: grainflow's own DIC result (open_dic_result) or another tool's vector
// files (external_measurement.h). The grid is in image pixels (x right, y down); the
// velocities a stage loads are in image axes in m/s, each point flagged usable or not.
// A Lagrangian (tracking) result's grid holds its facets' reference positions, and each
// stage says where they stand then (MeasuredStage::facets).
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
  // Where the points stand at this stage, for a measurement whose points move with the
  // material (a Lagrangian result); empty for a fixed grid.
  MovingFacets facets;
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
  // True where the points move with the material (each stage's MeasuredStage::facets).
  bool moving = false;
  // The index in the measurement's own file of each stage, where it is not the position
  // in `times` (a Lagrangian result's stage 0 holds no velocity and is left out).
  std::vector<std::int64_t> file_stages;
};

// grainflow's own DIC result, Eulerian or Lagrangian. InputError naming the file when it is
// not one, or when it was correlated without a frame rate or a scale (velocities not in
// m/s).
//
// A Lagrangian stage k > 0 holds the velocity from stage k-1 to stage k (docs/formats.md):
// a chord, exact to second order at the middle of the interval, so it is compared at
// the mid-time (t[k-1] + t[k])/2 and at the facets' mid-positions, with the windows
// deformed by the mean of the two stages' deformation gradients. Facets tracked at both
// stages are usable (the tracker gives no velocity elsewhere); seeded generations are not
// read. The velocity's uncertainty is the tracker's own (`sigma_vx`, `sigma_vy`, tracking
// files of format 3); an older file's is derived by the same rule
// (dic::tracked_velocity_uncertainty) from its per-reference uncertainties: within one
// reference period both positions are measured against one image, so
// σ_v = |Δt|⁻¹ scale √(σ_ref,k² + σ_ref,k−1²), treating their errors as independent; where
// the reference moved to stage k-1, stage k is measured from it and σ_v = |Δt|⁻¹ scale
// σ_ref,k.
MeasurementSeries open_dic_result(const std::filesystem::path& path);

}  // namespace grainflow::compare
