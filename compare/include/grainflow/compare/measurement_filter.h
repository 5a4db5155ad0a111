#pragma once
// The simulated field as the DIC engine would have measured it. A facet reports one
// displacement for its whole window, so the SPH field is first averaged over each facet
// window (a box filter over material only), then passed through the same k x k
// integration matrix (paper A, fig. 13) as the measurement. Only after that are the two
// comparable point by point; subtracting the raw SPH field would charge the DIC with the
// spatial resolution it never claimed.
//
// Threading: pure functions; the resampling inside runs with OpenMP.

#include <cstdint>
#include <vector>

#include "grainflow/compare/alignment.h"
#include "grainflow/compare/resample.h"

namespace grainflow::compare {

// An Eulerian DIC facet grid: facet centres at centre_x[ix], centre_y[iy] [px].
struct FacetLayout {
  std::vector<double> centre_x, centre_y;
  int facet_width = 32, facet_height = 32;  // [px]
  int nx() const { return static_cast<int>(centre_x.size()); }
  int ny() const { return static_cast<int>(centre_y.size()); }
  std::size_t size() const { return centre_x.size() * centre_y.size(); }
};

struct MeasurementFilterParams {
  int integration_k = 1;              // the DIC run's integration matrix (odd)
  int sample_step = 1;                // the facet-window average samples every n-th pixel
  double min_covered_fraction = 0.5;  // share of the window that must be material
};

// Per facet (row-major, iy * nx + ix), velocities in image axes [m/s].
struct SimulatedOnGrid {
  std::vector<double> raw_vx, raw_vy;  // resampled at the facet centre; NaN where not covered
  std::vector<std::uint8_t> raw_covered;
  std::vector<double> vx, vy;  // window-averaged, then the integration matrix
  std::vector<std::uint8_t> covered;
};

SimulatedOnGrid simulate_measurement(const ParticleField& particles, const Alignment& alignment,
                                     const FacetLayout& layout, const ResampleParams& resample,
                                     const MeasurementFilterParams& filter);

// Lagrangian facets at one stage: where each facet of the grid (row-major, the layout's
// ny x nx sites) stands now and how its window is deformed. A facet with a NaN position
// is not sampled.
struct MovingFacets {
  std::vector<double> x, y;  // window centre [px]
  // The window's deformation gradient (image axes): the window's pixel offset xi from its
  // centre lies at (x, y) + F xi. Empty: undeformed.
  std::vector<double> fxx, fxy, fyx, fyy;
};

// The same filter at moving facets: the SPH field resampled over each facet's deformed
// window (every sample_step-th pixel of the undeformed facet, mapped through F), averaged
// over the material there, then the k x k integration matrix over the grid's neighbours,
// as the tracker applies it to its velocities. raw_* are the resampled values at the
// window centres.
SimulatedOnGrid simulate_measurement_at(const ParticleField& particles, const Alignment& alignment,
                                        const FacetLayout& layout, const MovingFacets& facets,
                                        const ResampleParams& resample,
                                        const MeasurementFilterParams& filter);

}  // namespace grainflow::compare
