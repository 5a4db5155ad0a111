// grainflow.correlate(): one image pair through the engine's whole facet pipeline
// (dic::PairCorrelator: FFT-CC passes, subpixel fit, IC-GN, validation, the k x k
// integration matrix and the uncertainties), with the settings `grainflow correlate`
// takes, on images given as NumPy arrays.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "correlation_settings.h"
#include "grainflow/common/error.h"
#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/field.h"

namespace grainflow::python {

namespace {

std::array<int, 2> width_height(const Size& size) {
  if (const int* square = std::get_if<int>(&size))
    return {*square, *square};
  return std::get<std::array<int, 2>>(size);
}

void require(bool ok, const std::string& function, const std::string& argument,
             const std::string& what) {
  if (!ok)
    throw py::value_error(function + ": " + argument + " " + what);
}

// The range checks of `grainflow correlate`'s schema (tools/cmd_correlate.cpp), named by
// the arguments; what the libraries check themselves (a facet larger than the region, an
// even integration_k) they report as ConfigError.
void check(const std::string& function, const CorrelationSettings& a) {
  const auto require = [&](bool ok, const std::string& argument, const std::string& what) {
    python::require(ok, function, argument, what);
  };
  const auto& g = a.grid;
  const auto& c = a.correlation;
  require(
      g.facet_width >= 1 && g.facet_height >= 1 && g.facet_width <= 4096 && g.facet_height <= 4096,
      "facet", "must be 1 to 4096 px");
  require(g.step_x >= 1 && g.step_y >= 1, "step", "must be at least 1 px");
  require(g.min_active_fraction >= 0 && g.min_active_fraction <= 1, "min_fraction",
          "must be in [0, 1]");
  require(c.search_margin >= 1, "search_margin", "must be at least 1 px");
  require(c.pass_margin >= 1, "pass_margin", "must be at least 1 px");
  require(c.icgn.max_iterations >= 1 && c.icgn.max_iterations <= 1000, "max_iterations",
          "must be 1 to 1000");
  require(c.icgn.tolerance > 0, "tolerance", "must be positive");
  require(c.validation.min_zncc >= -1 && c.validation.min_zncc <= 1, "min_zncc",
          "must be in [-1, 1]");
  require(c.validation.min_peak_ratio >= 0, "min_peak_ratio", "must not be negative");
  require(c.validation.median_threshold >= 0, "median_threshold", "must not be negative");
  require(c.validation.median_epsilon > 0, "median_epsilon", "must be positive");
  require(c.integration_k >= 1 && c.integration_k <= 99 && c.integration_k % 2 == 1,
          "integration_k", "must be odd, 1 to 99");
  int previous = 0;
  for (int size : c.coarse_facets) {
    require(size > std::max(g.facet_width, g.facet_height) && (previous == 0 || size < previous),
            "coarse_facets", "must be larger than the facet and decreasing");
    previous = size;
  }
}

}  // namespace

CorrelationSettings correlation_settings(
    const std::string& function, const Size& facet, const Size& step,
    std::optional<std::array<int, 4>> roi, std::optional<py::array> mask, double min_fraction,
    int search_margin, std::vector<int> coarse_facets, int pass_margin, const std::string& subpixel,
    const std::string& refine, int max_iterations, double tolerance,
    const std::string& shape_function, double min_zncc, double min_peak_ratio, bool median_test,
    double median_threshold, double median_epsilon, bool replace_outliers, int integration_k,
    std::optional<double> noise_level, const std::string& noise_estimator, int threads) {
  CorrelationSettings a;
  const auto [fw, fh] = width_height(facet);
  const auto [sx, sy] = width_height(step);
  a.grid.facet_width = fw;
  a.grid.facet_height = fh;
  a.grid.step_x = sx;
  a.grid.step_y = sy;
  if (roi) {
    const auto& r = *roi;
    require(r[2] >= 1 && r[3] >= 1, function, "roi", "width and height must be at least 1 px");
    a.grid.roi = cv::Rect(r[0], r[1], r[2], r[3]);
  }
  a.grid.min_active_fraction = min_fraction;
  if (mask)
    a.mask = mask_image(*mask, "mask");
  auto& c = a.correlation;
  c.search_margin = search_margin;
  c.coarse_facets = std::move(coarse_facets);
  c.pass_margin = pass_margin;
  c.subpixel = dic::subpixel_method_from_name(subpixel);
  c.refinement = dic::refinement_from_name(refine);
  c.icgn.max_iterations = max_iterations;
  c.icgn.tolerance = tolerance;
  c.icgn.shape_function = dic::shape_function_from_name(shape_function);
  c.validation.min_zncc = min_zncc;
  c.validation.min_peak_ratio = min_peak_ratio;
  c.validation.median_test = median_test;
  c.validation.median_threshold = median_threshold;
  c.validation.median_epsilon = median_epsilon;
  c.validation.replace_outliers = replace_outliers;
  c.integration_k = integration_k;
  if (noise_level) {
    require(*noise_level >= 0, function, "noise_level", "must not be negative");
    c.uncertainty.noise_level = *noise_level;
  }
  c.uncertainty.estimator = dic::noise_estimator_from_name(noise_estimator);
  require(threads >= 0 && threads <= 1024, function, "threads", "must be 0 (all cores) to 1024");
  check(function, a);
  dic::set_facet_threads(threads);
  return a;
}

namespace {

template <class T>
py::array_t<T> grid_array(const std::vector<T>& values, const dic::Field& field) {
  return to_array(values, {field.ny, field.nx});
}

py::dict field_dict(const dic::Field& field, const dic::FacetGrid& grid, bool refined) {
  std::vector<double> x(field.size()), y(field.size());
  std::vector<std::uint8_t> status(field.size()), active(field.size());
  for (std::size_t i = 0; i < field.size(); ++i) {
    x[i] = grid.centre_x(i);
    y[i] = grid.centre_y(i);
    status[i] = static_cast<std::uint8_t>(field.status[i]);
    active[i] = grid.active(i) ? 1 : 0;
  }
  py::dict r;
  py::dict units;
  const auto put = [&](const char* name, py::object value, const char* unit) {
    r[name] = std::move(value);
    units[name] = unit;
  };
  put("x", grid_array(x, field), "px");
  put("y", grid_array(y, field), "px");
  put("u", grid_array(field.u, field), "px");
  put("v", grid_array(field.v, field), "px");
  put("status", grid_array(status, field), "-");
  put("active", grid_array(active, field), "-");
  put("zncc", grid_array(field.zncc, field), "-");
  put("peak_ratio", grid_array(field.peak_ratio, field), "-");
  if (refined) {
    put("dudx", grid_array(field.dudx, field), "-");
    put("dudy", grid_array(field.dudy, field), "-");
    put("dvdx", grid_array(field.dvdx, field), "-");
    put("dvdy", grid_array(field.dvdy, field), "-");
    put("iterations", grid_array(field.iterations, field), "-");
    put("shape_order", grid_array(field.shape_order, field), "-");
    put("sigma_u", grid_array(field.sigma_u, field), "px");
    put("sigma_v", grid_array(field.sigma_v, field), "px");
    r["noise_level"] = field.noise_level;
    units["noise_level"] = "grey levels";
  }
  r["units"] = units;
  r["status_legend"] = dic::status_legend();
  return r;
}

py::dict correlate(const py::array& reference, const py::array& target, CorrelationSettings a) {
  const cv::Mat f = grey_image(reference, "reference");
  const cv::Mat g = grey_image(target, "target");
  if (f.size() != g.size()) {
    throw py::value_error("correlate: reference (" + std::to_string(f.rows) + " x " +
                          std::to_string(f.cols) + ") and target (" + std::to_string(g.rows) +
                          " x " + std::to_string(g.cols) + ") differ in size");
  }
  if (!a.mask.empty() && a.mask.size() != f.size())
    throw py::value_error("correlate: mask is not of the images' size");
  dic::Field field;
  std::optional<dic::FacetGrid> grid;
  {
    py::gil_scoped_release unlocked;
    grid.emplace(f.size(), a.grid, a.mask);
    const dic::PairCorrelator correlator(*grid, a.correlation);
    field = correlator.correlate(f, g);
  }
  return field_dict(field, *grid, a.correlation.refinement == dic::Refinement::icgn);
}

}  // namespace

void bind_correlate(py::module_& m) {
  static const std::string doc =
      std::string(
          R"(Correlates a pair of grey images (2-D uint8, uint16, float32 or float64 arrays of one
size) with the engine of `grainflow correlate`, one pair of its Eulerian mode.

)") + kCorrelationSettingsDoc +
      R"(

Returns a dict of ny x nx arrays: x, y (facet centres), u, v (displacement from reference
to target, v down) [px], status (0 valid, see status_legend), active, zncc, peak_ratio;
with refine='icgn' also dudx, dudy, dvdx, dvdy, iterations, shape_order (1 or 2), sigma_u,
sigma_v [px] (NaN
where none is known) and noise_level; units (name -> unit).)";
  def_with_correlation_settings(
      m, "correlate",
      [](const py::array& reference, const py::array& target, const Size& facet, const Size& step,
         std::optional<std::array<int, 4>> roi, std::optional<py::array> mask, double min_fraction,
         int search_margin, std::vector<int> coarse_facets, int pass_margin,
         const std::string& subpixel, const std::string& refine, int max_iterations,
         double tolerance, const std::string& shape_function, double min_zncc,
         double min_peak_ratio, bool median_test, double median_threshold, double median_epsilon,
         bool replace_outliers, int integration_k, std::optional<double> noise_level,
         const std::string& noise_estimator, int threads) {
        return correlate(reference, target,
                         correlation_settings(
                             "correlate", facet, step, roi, std::move(mask), min_fraction,
                             search_margin, std::move(coarse_facets), pass_margin, subpixel, refine,
                             max_iterations, tolerance, shape_function, min_zncc, min_peak_ratio,
                             median_test, median_threshold, median_epsilon, replace_outliers,
                             integration_k, noise_level, noise_estimator, threads));
      },
      doc.c_str(), py::arg("reference"), py::arg("target"), py::kw_only());
}

}  // namespace grainflow::python
