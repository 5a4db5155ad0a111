#include "grainflow/compare/measurement_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "grainflow/common/error.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/integration_matrix.h"

namespace grainflow::compare {
namespace {

// Resamples at pixel positions and returns the velocities in image axes.
PointSamples resample_pixels(const ParticleField& particles, const Alignment& a,
                             const std::vector<double>& px, const std::vector<double>& py,
                             const ResampleParams& params) {
  std::vector<double> sx(px.size()), sy(px.size());
  for (std::size_t i = 0; i < px.size(); ++i) {
    const auto s = pixel_to_sim(a, px[i], py[i]);
    sx[i] = s[0];
    sy[i] = s[1];
  }
  PointSamples samples = resample(particles, sx, sy, params);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const auto v = sim_vector_to_image(a, samples.vx[i], samples.vy[i]);
    samples.vx[i] = v[0];
    samples.vy[i] = v[1];
  }
  return samples;
}

}  // namespace

SimulatedOnGrid simulate_measurement(const ParticleField& particles, const Alignment& alignment,
                                     const FacetLayout& layout,
                                     const ResampleParams& resample_params,
                                     const MeasurementFilterParams& filter) {
  validate(alignment);
  if (filter.sample_step < 1) {
    throw ConfigError("measurement filter sample step must be at least 1 px");
  }
  if (layout.size() == 0)
    throw InputError("the DIC grid holds no facets");
  const int nx = layout.nx(), ny = layout.ny();
  SimulatedOnGrid out;

  std::vector<double> cx, cy;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      cx.push_back(layout.centre_x[static_cast<std::size_t>(ix)]);
      cy.push_back(layout.centre_y[static_cast<std::size_t>(iy)]);
    }
  }
  const PointSamples raw = resample_pixels(particles, alignment, cx, cy, resample_params);
  out.raw_vx = raw.vx;
  out.raw_vy = raw.vy;
  out.raw_covered = raw.covered;

  // A lattice of samples spanning every facet window, then summed-area tables of
  // (covered, vx covered, vy covered) so each window mean costs four look-ups.
  const double half_w = 0.5 * (layout.facet_width - 1), half_h = 0.5 * (layout.facet_height - 1);
  const double x0 = *std::min_element(layout.centre_x.begin(), layout.centre_x.end()) - half_w;
  const double y0 = *std::min_element(layout.centre_y.begin(), layout.centre_y.end()) - half_h;
  const double x1 = *std::max_element(layout.centre_x.begin(), layout.centre_x.end()) + half_w;
  const double y1 = *std::max_element(layout.centre_y.begin(), layout.centre_y.end()) + half_h;
  const int step = filter.sample_step;
  const int lx = static_cast<int>(std::floor((x1 - x0) / step)) + 1;
  const int ly = static_cast<int>(std::floor((y1 - y0) / step)) + 1;
  std::vector<double> px, py;
  px.reserve(static_cast<std::size_t>(lx) * ly);
  py.reserve(px.capacity());
  for (int j = 0; j < ly; ++j) {
    for (int i = 0; i < lx; ++i) {
      px.push_back(x0 + i * step);
      py.push_back(y0 + j * step);
    }
  }
  const PointSamples lattice = resample_pixels(particles, alignment, px, py, resample_params);
  const auto sat_index = [lx](int i, int j) { return static_cast<std::size_t>(j) * (lx + 1) + i; };
  std::vector<double> sat_c(static_cast<std::size_t>(lx + 1) * (ly + 1), 0.0),
      sat_x(sat_c.size(), 0.0), sat_y(sat_c.size(), 0.0);
  for (int j = 0; j < ly; ++j) {
    for (int i = 0; i < lx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * lx + i;
      const double c = lattice.covered[k];
      const std::size_t s = sat_index(i + 1, j + 1);
      sat_c[s] =
          c + sat_c[sat_index(i, j + 1)] + sat_c[sat_index(i + 1, j)] - sat_c[sat_index(i, j)];
      const double vx = c > 0 ? lattice.vx[k] : 0.0, vy = c > 0 ? lattice.vy[k] : 0.0;
      sat_x[s] =
          c * vx + sat_x[sat_index(i, j + 1)] + sat_x[sat_index(i + 1, j)] - sat_x[sat_index(i, j)];
      sat_y[s] =
          c * vy + sat_y[sat_index(i, j + 1)] + sat_y[sat_index(i + 1, j)] - sat_y[sat_index(i, j)];
    }
  }
  const auto window_sum = [&](const std::vector<double>& sat, int i0, int j0, int i1, int j1) {
    return sat[sat_index(i1, j1)] - sat[sat_index(i0, j1)] - sat[sat_index(i1, j0)] +
           sat[sat_index(i0, j0)];
  };

  out.vx.assign(layout.size(), 0.0);
  out.vy.assign(layout.size(), 0.0);
  out.covered.assign(layout.size(), 0);
  dic::Field field(nx, ny);
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const std::size_t f = static_cast<std::size_t>(iy) * nx + ix;
      const double wx0 = layout.centre_x[static_cast<std::size_t>(ix)] - half_w;
      const double wy0 = layout.centre_y[static_cast<std::size_t>(iy)] - half_h;
      // Lattice points inside [wx0, wx0 + w - 1] x [wy0, wy0 + h - 1].
      const int i0 = std::clamp(static_cast<int>(std::ceil((wx0 - x0) / step - 1e-9)), 0, lx);
      const int j0 = std::clamp(static_cast<int>(std::ceil((wy0 - y0) / step - 1e-9)), 0, ly);
      const int i1 = std::clamp(
          static_cast<int>(std::floor((wx0 + 2 * half_w - x0) / step + 1e-9)) + 1, 0, lx);
      const int j1 = std::clamp(
          static_cast<int>(std::floor((wy0 + 2 * half_h - y0) / step + 1e-9)) + 1, 0, ly);
      const double points = static_cast<double>(i1 - i0) * (j1 - j0);
      const double c = window_sum(sat_c, i0, j0, i1, j1);
      if (points > 0 && c >= filter.min_covered_fraction * points) {
        out.covered[f] = 1;
        out.vx[f] = window_sum(sat_x, i0, j0, i1, j1) / c;
        out.vy[f] = window_sum(sat_y, i0, j0, i1, j1) / c;
      }
      field.status[f] = out.covered[f] ? dic::FacetStatus::valid : dic::FacetStatus::masked;
    }
  }
  dic::apply_integration_matrix(out.vx, field, filter.integration_k);
  dic::apply_integration_matrix(out.vy, field, filter.integration_k);
  return out;
}

SimulatedOnGrid simulate_measurement_at(const ParticleField& particles, const Alignment& alignment,
                                        const FacetLayout& layout, const MovingFacets& facets,
                                        const ResampleParams& resample_params,
                                        const MeasurementFilterParams& filter) {
  validate(alignment);
  if (filter.sample_step < 1)
    throw ConfigError("measurement filter sample step must be at least 1 px");
  const std::size_t n = layout.size();
  if (n == 0)
    throw InputError("the DIC grid holds no facets");
  if (facets.x.size() != n || facets.y.size() != n)
    throw InputError("the moving facets do not match the DIC grid");
  const bool deformed = facets.fxx.size() == n && facets.fxy.size() == n &&
                        facets.fyx.size() == n && facets.fyy.size() == n;
  const double nan = std::numeric_limits<double>::quiet_NaN();

  // The undeformed window's sample offsets, every sample_step-th pixel, centred on the
  // window so that a coarser step does not shift it.
  const auto offsets = [&](int size) {
    const int count = (size - 1) / filter.sample_step + 1;
    std::vector<double> v;
    for (int k = 0; k < count; ++k)
      v.push_back((k - 0.5 * (count - 1)) * filter.sample_step);
    return v;
  };
  std::vector<double> xi, eta;
  for (const double b : offsets(layout.facet_height)) {
    for (const double a : offsets(layout.facet_width)) {
      xi.push_back(a);
      eta.push_back(b);
    }
  }
  const std::size_t per_facet = xi.size();
  std::vector<double> cx, cy, px, py;
  std::vector<std::size_t> sampled;  // the facets with a position, in order
  for (std::size_t f = 0; f < n; ++f) {
    if (!std::isfinite(facets.x[f]) || !std::isfinite(facets.y[f]))
      continue;
    sampled.push_back(f);
    cx.push_back(facets.x[f]);
    cy.push_back(facets.y[f]);
    double a = 1, b = 0, c = 0, d = 1;
    if (deformed && std::isfinite(facets.fxx[f]) && std::isfinite(facets.fxy[f]) &&
        std::isfinite(facets.fyx[f]) && std::isfinite(facets.fyy[f])) {
      a = facets.fxx[f];
      b = facets.fxy[f];
      c = facets.fyx[f];
      d = facets.fyy[f];
    }
    for (std::size_t k = 0; k < per_facet; ++k) {
      px.push_back(facets.x[f] + a * xi[k] + b * eta[k]);
      py.push_back(facets.y[f] + c * xi[k] + d * eta[k]);
    }
  }

  SimulatedOnGrid out;
  out.raw_vx.assign(n, nan);
  out.raw_vy.assign(n, nan);
  out.raw_covered.assign(n, 0);
  out.vx.assign(n, 0.0);
  out.vy.assign(n, 0.0);
  out.covered.assign(n, 0);
  const PointSamples centres = resample_pixels(particles, alignment, cx, cy, resample_params);
  const PointSamples windows = resample_pixels(particles, alignment, px, py, resample_params);
  dic::Field field(layout.nx(), layout.ny());
  for (std::size_t s = 0; s < sampled.size(); ++s) {
    const std::size_t f = sampled[s];
    out.raw_vx[f] = centres.vx[s];
    out.raw_vy[f] = centres.vy[s];
    out.raw_covered[f] = centres.covered[s];
    double c = 0, sx = 0, sy = 0;
    for (std::size_t k = s * per_facet; k < (s + 1) * per_facet; ++k) {
      if (!windows.covered[k])
        continue;
      c += 1;
      sx += windows.vx[k];
      sy += windows.vy[k];
    }
    if (c > 0 && c >= filter.min_covered_fraction * static_cast<double>(per_facet)) {
      out.covered[f] = 1;
      out.vx[f] = sx / c;
      out.vy[f] = sy / c;
    }
  }
  for (std::size_t f = 0; f < n; ++f)
    field.status[f] = out.covered[f] ? dic::FacetStatus::valid : dic::FacetStatus::masked;
  dic::apply_integration_matrix(out.vx, field, filter.integration_k);
  dic::apply_integration_matrix(out.vy, field, filter.integration_k);
  return out;
}

}  // namespace grainflow::compare
