#pragma once
// The correlation settings of `grainflow correlate` as keyword arguments, shared by
// grainflow.correlate() (one pair) and grainflow.correlate_series() (a series), so that
// both take the same names with the same defaults and range checks.

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <opencv2/core.hpp>

#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"

namespace grainflow::python {

namespace py = pybind11;

using Size = std::variant<int, std::array<int, 2>>;

struct CorrelationSettings {
  dic::FacetGridParams grid;
  dic::CorrelationParams correlation;
  cv::Mat mask;
};

// The settings from the keyword arguments below (in their order), range-checked as
// `grainflow correlate`'s schema checks them; ValueError naming `function` and the
// argument. Sets the facet threads.
CorrelationSettings correlation_settings(
    const std::string& function, const Size& facet, const Size& step,
    std::optional<std::array<int, 4>> roi, std::optional<py::array> mask, double min_fraction,
    int search_margin, std::vector<int> coarse_facets, int pass_margin, const std::string& subpixel,
    const std::string& refine, int max_iterations, double tolerance,
    const std::string& shape_function, double min_zncc, double min_peak_ratio, bool median_test,
    double median_threshold, double median_epsilon, bool replace_outliers, int integration_k,
    std::optional<double> noise_level, const std::string& noise_estimator, int threads);

// What the docstrings of both functions say about the settings.
inline constexpr const char* kCorrelationSettingsDoc =
    R"(facet: W or (W, H) [px]; step: S or (SX, SY) [px]; roi: (x, y, w, h) [px]; mask: 2-D array,
non-zero = material; subpixel: gaussian, parabolic or gaussian_2d; refine: icgn or none;
shape_function: IC-GN's first, second or auto (second order where the field curves);
validation: min_zncc, min_peak_ratio, median_test, median_threshold, median_epsilon [px],
replace_outliers; integration_k: the k x k integration matrix (odd, 1: off); noise_level:
the images' noise [grey levels] for sigma_u, sigma_v (None: estimated per pair by
noise_estimator, residual or image); threads: facet threads (0: all cores).)";

// Binds `f` as `name` with the leading arguments given, then the settings' keyword
// arguments with their defaults (those of `grainflow correlate`), in the order of
// correlation_settings(); f takes them in that order after its own.
template <class Func, class... Leading>
void def_with_correlation_settings(py::module_& m, const char* name, Func&& f, const char* doc,
                                   Leading&&... leading) {
  m.def(name, std::forward<Func>(f), doc, std::forward<Leading>(leading)..., py::arg("facet") = 32,
        py::arg("step") = 16, py::arg("roi") = py::none(), py::arg("mask") = py::none(),
        py::arg("min_fraction") = 0.5, py::arg("search_margin") = 16,
        py::arg("coarse_facets") = std::vector<int>{}, py::arg("pass_margin") = 4,
        py::arg("subpixel") = "gaussian", py::arg("refine") = "icgn",
        py::arg("max_iterations") = 20, py::arg("tolerance") = 1e-3,
        py::arg("shape_function") = "first", py::arg("min_zncc") = 0.6,
        py::arg("min_peak_ratio") = 1.0, py::arg("median_test") = true,
        py::arg("median_threshold") = 2.0, py::arg("median_epsilon") = 0.1,
        py::arg("replace_outliers") = false, py::arg("integration_k") = 1,
        py::arg("noise_level") = py::none(), py::arg("noise_estimator") = "residual",
        py::arg("threads") = 0);
}

}  // namespace grainflow::python
