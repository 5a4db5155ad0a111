#pragma once
// The per-facet result of one correlation: a structured grid of ny x nx facets stored as
// structure-of-arrays, row-major (index = iy * nx + ix), with a status flag per facet.
// A facet that failed is flagged, its numbers are left at zero: readers must test the
// status, never the value.
//
// Threading: a plain value type; concurrent reads are safe, writes to distinct facets
// from different threads are safe (the correlators rely on that).

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace grainflow::dic {

// Stable numeric codes: they are written to files (docs/formats.md).
enum class FacetStatus : std::uint8_t {
  valid = 0,
  masked = 1,           // not enough material inside the facet (ROI, polygon, mask)
  no_texture = 2,       // zero grey-level variance: nothing to correlate
  low_correlation = 3,  // ZNCC or peak ratio below its limit, or no reliable match (peak
                        // beyond the search range, facet carried out of the image, IC-GN
                        // not converged)
  outlier = 4,          // rejected by the normalised median test
  replaced = 5,         // an outlier replaced by interpolation from valid neighbours
  lost = 6,             // Lagrangian tracking: facet deleted after excessive distortion
  recovered = 7,        // Lagrangian tracking: rebuilt from overlapping neighbours
  discontinuity = 8,    // straddles a velocity discontinuity: its halves disagree with
                        // its warp (ValidationParams::split_limit)
};

std::string status_name(FacetStatus status);
// "0 valid, 1 masked, ..." for file attributes and help texts.
std::string status_legend();

struct Field {
  Field() = default;
  Field(int nx_, int ny_);

  int nx = 0, ny = 0;
  double spacing_x = 1, spacing_y = 1;         // grid step between facet centres [px]
  std::vector<double> u, v;                    // displacement of the facet centre [px]
  std::vector<double> dudx, dudy, dvdx, dvdy;  // facet deformation from IC-GN [-]
  std::vector<float> zncc;                     // final zero-normalised correlation [-]
  std::vector<float> peak_ratio;               // highest / second correlation peak [-]
  std::vector<std::int32_t> iterations;        // IC-GN iterations (0: not refined)
  std::vector<std::uint8_t> shape_order;       // IC-GN shape function, 1 or 2 (0: no iteration)
  std::vector<FacetStatus> status;
  // Standard uncertainty of u and v from the IC-GN Hessian and the image noise
  // (uncertainty.h) [px]; NaN where there is none (no IC-GN, a facet that is not valid,
  // a replaced outlier).
  std::vector<double> sigma_u, sigma_v;
  // The noise standard deviation per image the uncertainty was computed with [grey
  // levels] (estimated or given); NaN when none.
  double noise_level = std::numeric_limits<double>::quiet_NaN();

  std::size_t size() const { return status.size(); }
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * nx + ix; }
  // A facet whose displacement can be used downstream (valid, or replaced on request).
  bool usable(std::size_t i) const {
    return status[i] == FacetStatus::valid || status[i] == FacetStatus::replaced ||
           status[i] == FacetStatus::recovered;
  }
  std::size_t count(FacetStatus s) const;
};

}  // namespace grainflow::dic
