// grainflow.correlate_series(): a series of images in memory through the engine's
// Eulerian series path (dic::EulerianAnalysis: frame pairs, the pair correlator,
// velocity with the camera's frame rate and scale, strain rates by the local plane fit),
// as `grainflow correlate` runs it, and optionally into a result file that `grainflow
// plot`, `export` and `compare` read like one the program wrote.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <Python.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "arrays.h"
#include "bindings.h"
#include "correlation_settings.h"
#include "grainflow/common/error.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/result_file.h"

namespace grainflow::python {

namespace {

struct SeriesArguments {
  std::optional<double> fps;                    // [1/s]
  std::optional<double> scale;                  // [mm/px], as camera.scale
  std::optional<std::array<double, 2>> origin;  // [px]
  std::string y_axis = "down";
  double start_time = 0;  // [s], or frames without fps
  std::string pairs = "sliding";
  int delta = 1, reference = 0;
  int strain_half_window = 1;
  std::optional<std::filesystem::path> output;
};

void require(bool ok, const std::string& argument, const std::string& what) {
  if (!ok)
    throw py::value_error("correlate_series: " + argument + " " + what);
}

// A 3-D array (frames x rows x columns) or a sequence of 2-D arrays, each as grey levels.
std::vector<cv::Mat> frame_list(const py::object& frames) {
  std::vector<cv::Mat> out;
  if (py::isinstance<py::array>(frames)) {
    const auto stack = py::reinterpret_borrow<py::array>(frames);
    if (stack.ndim() != 3) {
      throw py::value_error(
          "correlate_series: frames: expected a 3-D array (frames x rows x "
          "columns) or a list of 2-D arrays, got " +
          std::to_string(stack.ndim()) + " dimensions");
    }
    for (py::ssize_t i = 0; i < stack.shape(0); ++i) {
      const py::array frame = stack[py::int_(i)];
      out.push_back(grey_image(frame, "frames[" + std::to_string(i) + "]"));
    }
  } else {
    std::size_t i = 0;
    for (const py::handle item : frames) {
      out.push_back(grey_image(py::array::ensure(item), "frames[" + std::to_string(i) + "]"));
      ++i;
    }
  }
  require(out.size() >= 2, "frames", "must hold at least 2 frames");
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (out[i].size() != out[0].size()) {
      throw py::value_error("correlate_series: frames[" + std::to_string(i) + "] is " +
                            std::to_string(out[i].rows) + " x " + std::to_string(out[i].cols) +
                            ", frames[0] is " + std::to_string(out[0].rows) + " x " +
                            std::to_string(out[0].cols));
    }
  }
  return out;
}

// The run's settings under `grainflow correlate`'s keys, stored in the result file as the
// program stores its resolved configuration (what readers take from it: the integration
// matrix, the frame range).
std::string settings_toml(const CorrelationSettings& a, const SeriesArguments& s,
                          const dic::PhysicalParams& physical, std::size_t frames) {
  const auto& g = a.grid;
  const auto& c = a.correlation;
  std::ostringstream t;
  t.precision(17);
  t << "# correlated by grainflow.correlate_series() from " << frames
    << " frames in memory\n[input]\nimages = \"\"\nstart = 0\nend = -1\nstride = 1\n"
    << "allow_gaps = false\n\n[facet]\nwidth = " << g.facet_width << "\nheight = " << g.facet_height
    << "\nmin_fraction = " << g.min_active_fraction << "\n\n[grid]\nstep_x = " << g.step_x
    << "\nstep_y = " << g.step_y << "\n\n[correlation]\nsearch_margin = " << c.search_margin
    << "\npass_margin = " << c.pass_margin << "\n\n[subpixel]\nmethod = \""
    << dic::subpixel_method_name(c.subpixel) << "\"\n\n[refine]\nmethod = \""
    << dic::refinement_name(c.refinement) << "\"\nmax_iterations = " << c.icgn.max_iterations
    << "\ntolerance = " << c.icgn.tolerance << "\nshape_function = \""
    << dic::shape_function_name(c.icgn.shape_function)
    << "\"\n\n[validation]\nmin_zncc = " << c.validation.min_zncc
    << "\nmin_peak_ratio = " << c.validation.min_peak_ratio
    << "\nmedian_test = " << (c.validation.median_test ? "true" : "false")
    << "\nmedian_threshold = " << c.validation.median_threshold
    << "\nmedian_epsilon = " << c.validation.median_epsilon
    << "\nreplace = " << (c.validation.replace_outliers ? "true" : "false")
    << "\n\n[smoothing]\nintegration_k = " << c.integration_k
    << "\n\n[strain]\nhalf_window = " << s.strain_half_window << "\n\n[pairs]\nscheme = \""
    << s.pairs << "\"\ndelta = " << s.delta << "\nreference = " << s.reference << "\n\n[camera]\n";
  if (physical.fps_known)
    t << "fps = " << physical.fps << "\n";
  if (physical.scale_known)
    t << "scale = " << physical.metres_per_px * 1e3 << "\n";
  t << "origin = [" << physical.origin_x << ", " << physical.origin_y << "]\ny_axis = \""
    << s.y_axis << "\"\nstart_time = " << physical.start_time << "\n";
  return t.str();
}

template <class T>
py::array_t<T> stack(std::vector<T>&& values, std::size_t pairs, const dic::FacetGrid& grid) {
  return to_array(std::move(values),
                  {static_cast<py::ssize_t>(pairs), static_cast<py::ssize_t>(grid.ny()),
                   static_cast<py::ssize_t>(grid.nx())});
}

py::dict series_dict(const std::vector<dic::PairResult>& results, const dic::FacetGrid& grid,
                     const dic::PhysicalParams& physical) {
  const std::size_t n = results.size(), cells = grid.size();
  const std::string length = dic::length_unit(physical), time = dic::time_unit(physical),
                    velocity = dic::velocity_unit(physical), rate = dic::rate_unit(physical);
  py::dict r, units;
  const auto put = [&](const char* name, py::object value, const std::string& unit) {
    r[name] = std::move(value);
    units[name] = unit;
  };
  std::vector<double> time_values, dt;
  std::vector<std::int64_t> frame_a, frame_b;
  for (const auto& result : results) {
    time_values.push_back(result.kinematics.time);
    dt.push_back(result.kinematics.dt);
    frame_a.push_back(result.pair.first);
    frame_b.push_back(result.pair.second);
  }
  const auto count = static_cast<py::ssize_t>(n);
  put("time", to_array(std::move(time_values), {count}), time);
  put("dt", to_array(std::move(dt), {count}), time);
  put("frame_a", to_array(std::move(frame_a), {count}), "-");
  put("frame_b", to_array(std::move(frame_b), {count}), "-");

  std::vector<double> x(cells), y(cells), x_m, y_m;
  for (std::size_t i = 0; i < cells; ++i) {
    x[i] = grid.centre_x(i);
    y[i] = grid.centre_y(i);
  }
  dic::physical_coordinates(grid, physical, x_m, y_m);
  const std::vector<py::ssize_t> plane{static_cast<py::ssize_t>(grid.ny()),
                                       static_cast<py::ssize_t>(grid.nx())};
  put("x", to_array(std::move(x), plane), "px");
  put("y", to_array(std::move(y), plane), "px");
  put("x_m", to_array(std::move(x_m), plane), length);
  put("y_m", to_array(std::move(y_m), plane), length);

  // One [pairs, ny, nx] stack per quantity, gathered from the pairs.
  const auto gather = [&](auto member) {
    using Value = typename std::decay_t<decltype(member(results.front()))>::value_type;
    std::vector<Value> out;
    out.reserve(n * cells);
    for (const auto& result : results) {
      const auto& v = member(result);
      out.insert(out.end(), v.begin(), v.end());
    }
    return stack(std::move(out), n, grid);
  };
  put("u", gather([](const dic::PairResult& p) -> const auto& { return p.field.u; }), "px");
  put("v", gather([](const dic::PairResult& p) -> const auto& { return p.field.v; }), "px");
  put("vx", gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.vx; }),
      velocity);
  put("vy", gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.vy; }),
      velocity);
  put("sigma_u", gather([](const dic::PairResult& p) -> const auto& { return p.field.sigma_u; }),
      "px");
  put("sigma_v", gather([](const dic::PairResult& p) -> const auto& { return p.field.sigma_v; }),
      "px");
  put("sigma_vx",
      gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.sigma_vx; }),
      velocity);
  put("sigma_vy",
      gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.sigma_vy; }),
      velocity);
  put("exx",
      gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.strain.exx; }),
      rate);
  put("eyy",
      gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.strain.eyy; }),
      rate);
  put("exy",
      gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.strain.exy; }),
      rate);
  put("vorticity",
      gather([](const dic::PairResult& p) -> const auto& { return p.kinematics.strain.vorticity; }),
      rate);
  put("zncc", gather([](const dic::PairResult& p) -> const auto& { return p.field.zncc; }), "-");
  std::vector<std::uint8_t> status, defined;
  for (const auto& result : results) {
    for (dic::FacetStatus s : result.field.status)
      status.push_back(static_cast<std::uint8_t>(s));
    const auto& d = result.kinematics.strain.defined;
    defined.insert(defined.end(), d.begin(), d.end());
  }
  put("status", stack(std::move(status), n, grid), "-");
  put("strain_defined", stack(std::move(defined), n, grid), "-");
  r["units"] = units;
  r["status_legend"] = dic::status_legend();
  r["fps"] = physical.fps_known ? py::object(py::float_(physical.fps)) : py::none();
  r["metres_per_px"] =
      physical.scale_known ? py::object(py::float_(physical.metres_per_px)) : py::none();
  return r;
}

py::dict correlate_series(const py::object& frames, const SeriesArguments& s,
                          const CorrelationSettings& a) {
  require(!s.fps || *s.fps > 0, "fps", "must be positive");
  require(!s.scale || *s.scale > 0, "scale", "must be positive [mm/px]");
  require(s.y_axis == "down" || s.y_axis == "up", "y_axis", "must be 'down' or 'up'");
  require(s.delta >= 1, "delta", "must be at least 1 frame");
  require(s.reference >= 0, "reference", "must not be negative");
  require(s.strain_half_window >= 1 && s.strain_half_window <= 50, "strain_half_window",
          "must be 1 to 50");
  dic::PairingParams pairing;
  pairing.scheme = dic::pairing_scheme_from_name(s.pairs);
  pairing.delta = s.delta;
  pairing.reference = s.reference;
  // As `grainflow correlate`: without a frame rate or a scale, times in frames and
  // lengths in px, and the units say so.
  dic::PhysicalParams physical;
  physical.fps_known = s.fps.has_value();
  physical.scale_known = s.scale.has_value();
  physical.fps = s.fps.value_or(1.0);
  physical.metres_per_px = s.scale ? *s.scale * 1e-3 : 1.0;
  if (s.origin) {
    physical.origin_x = (*s.origin)[0];
    physical.origin_y = (*s.origin)[1];
  }
  physical.y_up = s.y_axis == "up";
  physical.start_time = s.start_time;
  dic::StrainParams strain;
  strain.half_window = s.strain_half_window;

  std::vector<cv::Mat> images = frame_list(frames);
  if (!a.mask.empty() && a.mask.size() != images.front().size())
    throw py::value_error("correlate_series: mask is not of the frames' size");
  const std::size_t frame_count = images.size();
  std::vector<dic::PairResult> results;
  std::optional<dic::FacetGrid> grid;
  {
    py::gil_scoped_release unlocked;
    dic::ImageSeries series = dic::ImageSeries::from_frames(std::move(images), "frames");
    grid.emplace(series.frame_size(), a.grid, a.mask);
    dic::EulerianAnalysis analysis(series, *grid, a.correlation, pairing, physical, strain);
    std::optional<dic::DicResultWriter> writer;
    if (s.output) {
      dic::ResultFileInfo info;
      info.config_toml = settings_toml(a, s, physical, frame_count);
      info.physical = physical;  // info.images stays empty: the frames are in no file
      writer.emplace(*s.output, *grid, info);
    }
    for (std::size_t k = 0; k < analysis.pairs().size(); ++k) {
      {
        // Ctrl-C between pairs; the file keeps the finished ones, marked incomplete.
        py::gil_scoped_acquire locked;
        if (PyErr_CheckSignals() != 0)
          throw py::error_already_set();
      }
      results.push_back(analysis.run(k));
      if (writer)
        writer->append(results.back());
    }
    if (writer)
      writer->finish();
  }
  py::dict r = series_dict(results, *grid, physical);
  r["output"] = s.output ? py::object(py::str(s.output->string())) : py::none();
  return r;
}

}  // namespace

void bind_series(py::module_& m) {
  static const std::string doc =
      std::string(
          R"(Correlates a series of grey images in memory with the Eulerian mode of `grainflow
correlate`: frame pairs (pairs: sliding, disjoint or fixed; delta frames apart; reference:
the fixed scheme's frame), velocity = displacement * scale * fps / delta, strain rates and
vorticity by the local plane fit over (2 strain_half_window + 1)^2 facets.

frames: a 3-D array (frames x rows x columns) or a list of 2-D arrays (uint8, uint16,
float32 or float64, one size); fps [1/s] and scale [mm/px] as camera.fps and camera.scale
(without them, as the program: times in frames, lengths in px, and the units say so);
origin (x, y) [px] and y_axis ('down' or 'up') of the physical axes; start_time: the first
frame's time [s]. output: a result file (HDF5, with its .xmf sidecar) written pair by pair
as `grainflow correlate -o` writes it, which `grainflow plot`, `export` and `compare` read;
it names no source images, so plot and compare draw on grey.
)") + kCorrelationSettingsDoc +
      R"(

Returns a dict: time, dt [s or frame], frame_a, frame_b per pair; x, y [px] and x_m, y_m
(physical, in m or px) of the ny x nx facet centres; pairs x ny x nx stacks u, v [px],
vx, vy [m/s, or as units says], sigma_u, sigma_v, sigma_vx, sigma_vy, exx, eyy, exy,
vorticity [1/s], zncc, status (0 valid), strain_defined; units (name -> unit), fps and
metres_per_px (None where not given), status_legend and output.)";
  def_with_correlation_settings(
      m, "correlate_series",
      [](const py::object& frames, std::optional<double> fps, std::optional<double> scale,
         std::optional<std::array<double, 2>> origin, const std::string& y_axis, double start_time,
         const std::string& pairs, int delta, int reference, int strain_half_window,
         std::optional<std::filesystem::path> output, const Size& facet, const Size& step,
         std::optional<std::array<int, 4>> roi, std::optional<py::array> mask, double min_fraction,
         int search_margin, std::vector<int> coarse_facets, int pass_margin,
         const std::string& subpixel, const std::string& refine, int max_iterations,
         double tolerance, const std::string& shape_function, double min_zncc,
         double min_peak_ratio, bool median_test, double median_threshold, double median_epsilon,
         bool replace_outliers, int integration_k, std::optional<double> noise_level,
         const std::string& noise_estimator, int threads) {
        SeriesArguments s{fps,
                          scale,
                          origin,
                          y_axis,
                          start_time,
                          pairs,
                          delta,
                          reference,
                          strain_half_window,
                          std::move(output)};
        return correlate_series(
            frames, s,
            correlation_settings("correlate_series", facet, step, roi, std::move(mask),
                                 min_fraction, search_margin, std::move(coarse_facets), pass_margin,
                                 subpixel, refine, max_iterations, tolerance, shape_function,
                                 min_zncc, min_peak_ratio, median_test, median_threshold,
                                 median_epsilon, replace_outliers, integration_k, noise_level,
                                 noise_estimator, threads));
      },
      doc.c_str(), py::arg("frames"), py::kw_only(), py::arg("fps") = py::none(),
      py::arg("scale") = py::none(), py::arg("origin") = py::none(), py::arg("y_axis") = "down",
      py::arg("start_time") = 0.0, py::arg("pairs") = "sliding", py::arg("delta") = 1,
      py::arg("reference") = 0, py::arg("strain_half_window") = 1, py::arg("output") = py::none());
}

}  // namespace grainflow::python
