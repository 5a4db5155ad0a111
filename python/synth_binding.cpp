// grainflow.synthesise(): a speckle series of a known motion rendered in memory by the
// library that `grainflow synth` uses (speckle_pattern.h, motion.h, synth.h), with the
// exact displacement of every reference pixel, as the truth file holds it.

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "grainflow/dic/motion.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"
#include "grainflow/dic/synth_series.h"

namespace grainflow::python {

namespace {

struct SynthArguments {
  int frames = 2, width = 256, height = 256;
  dic::MotionParams motion;
  dic::SpeckleParams speckle;
  dic::CameraParams camera;
  std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> points;
};

void require(bool ok, const std::string& argument, const std::string& what) {
  if (!ok)
    throw py::value_error("synthesise: " + argument + " " + what);
}

// The checks of `grainflow synth`'s schema (tools/cmd_synth.cpp, speckle_keys.cpp), on
// the arguments they stand for.
void check(const SynthArguments& a) {
  require(a.frames >= 1, "frames", "must be at least 1");
  require(a.width >= 8 && a.height >= 8, "width, height", "must be at least 8 px");
  require(a.camera.bit_depth == 8 || a.camera.bit_depth == 16, "bit_depth", "must be 8 or 16");
  require(a.speckle.density > 0, "density", "must be positive");
  require(a.speckle.radius_min > 0 && a.speckle.radius_max >= a.speckle.radius_min, "radius",
          "must be (min, max) with 0 < min <= max");
  require(a.speckle.intensity_min > 0 && a.speckle.intensity_max <= 1 &&
              a.speckle.intensity_max >= a.speckle.intensity_min,
          "intensity", "must be (min, max) with 0 < min <= max <= 1");
  require(a.speckle.background >= 0 && a.speckle.background < 1, "background", "must be in [0, 1)");
  require(a.camera.noise_sigma >= 0 && a.camera.noise_sigma <= 1, "noise", "must be in [0, 1]");
  require(a.camera.full_well >= 0, "full_well", "must not be negative");
  require(a.camera.blur_sigma >= 0, "blur", "must not be negative");
  const double jacobian =
      dic::min_jacobian_over_image(dic::Motion(a.motion), a.width, a.height, a.frames - 1);
  require(jacobian > 0.05, "motion",
          "folds or crushes the material by the last frame (det(I + grad u) = " +
              std::to_string(jacobian) + "): use a smaller motion or fewer frames");
  if (a.points) {
    require(a.points->ndim() == 2 && a.points->shape(1) == 2, "points",
            "must be an array of (x, y) rows");
  }
}

py::dict synthesise(const SynthArguments& a) {
  check(a);
  const int w = a.width, h = a.height, n_frames = a.frames;
  dic::SpeckleParams speckle = a.speckle;
  speckle.width = w;
  speckle.height = h;
  dic::CameraParams camera = a.camera;
  camera.width = w;
  camera.height = h;
  const dic::Motion motion(a.motion);
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  const std::size_t n_points = a.points ? static_cast<std::size_t>(a.points->shape(0)) : 0;
  std::vector<double> points;
  if (a.points)
    points.assign(a.points->data(), a.points->data() + 2 * n_points);

  std::vector<cv::Mat> frames;
  std::vector<double> u(pixels * n_frames), v(u.size());
  std::vector<double> pu(n_points * n_frames), pv(pu.size());
  {
    py::gil_scoped_release unlocked;
    const dic::SpecklePattern pattern(speckle);
    for (int n = 0; n < n_frames; ++n) {
      frames.push_back(dic::render_frame(pattern, motion, n, camera));
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const auto d = motion.displacement(x, y, n);
          const std::size_t i = n * pixels + static_cast<std::size_t>(y) * w + x;
          u[i] = d[0];
          v[i] = d[1];
        }
      }
      for (std::size_t p = 0; p < n_points; ++p) {
        const auto d = motion.displacement(points[2 * p], points[2 * p + 1], n);
        pu[n * n_points + p] = d[0];
        pv[n * n_points + p] = d[1];
      }
    }
  }

  const bool deep = camera.bit_depth == 16;
  py::array images = deep ? py::array(py::array_t<std::uint16_t>({n_frames, h, w}))
                          : py::array(py::array_t<std::uint8_t>({n_frames, h, w}));
  const py::ssize_t bytes = deep ? 2 : 1;
  auto* out = static_cast<unsigned char*>(images.mutable_data());
  for (int n = 0; n < n_frames; ++n) {
    for (int y = 0; y < h; ++y) {
      std::memcpy(out + (static_cast<std::size_t>(n) * pixels + y * w) * bytes, frames[n].ptr(y),
                  w * bytes);
    }
  }
  py::dict result;
  result["images"] = images;
  result["u"] = to_array(std::move(u), {n_frames, h, w});
  result["v"] = to_array(std::move(v), {n_frames, h, w});
  py::dict units;
  units["images"] = "grey levels";
  units["u"] = "px";
  units["v"] = "px";
  if (a.points) {
    result["points"] = *a.points;
    result["points_u"] = to_array(std::move(pu), {n_frames, static_cast<py::ssize_t>(n_points)});
    result["points_v"] = to_array(std::move(pv), {n_frames, static_cast<py::ssize_t>(n_points)});
    units["points"] = "px";
    units["points_u"] = "px";
    units["points_v"] = "px";
  }
  result["units"] = units;
  result["motion"] = dic::motion_type_name(a.motion.type);
  return result;
}

}  // namespace

void bind_synth(py::module_& m) {
  m.def(
      "synthesise",
      [](int frames, int width, int height, const std::string& motion, double ux, double uy,
         double angle, std::optional<std::array<double, 2>> centre, std::array<double, 4> gradient,
         double amplitude, double period, const std::string& component, const std::string& along,
         double plug_velocity, double plug_width, double band_width, double density,
         std::array<double, 2> radius, std::array<double, 2> intensity, double background,
         std::uint64_t seed, int bit_depth, double contrast, double offset, double blur,
         double noise, double full_well, std::uint64_t noise_seed,
         std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> points) {
        SynthArguments a;
        a.frames = frames;
        a.width = width;
        a.height = height;
        auto& mp = a.motion;
        mp.type = dic::motion_type_from_name(motion);
        mp.ux = ux;
        mp.uy = uy;
        mp.angle_deg = angle;
        mp.centre_x = centre ? (*centre)[0] : 0.5 * (width - 1);
        mp.centre_y = centre ? (*centre)[1] : 0.5 * (height - 1);
        mp.dudx = gradient[0];
        mp.dudy = gradient[1];
        mp.dvdx = gradient[2];
        mp.dvdy = gradient[3];
        mp.amplitude = amplitude;
        mp.period = period;
        require(component == "x" || component == "y", "component", "must be 'x' or 'y'");
        require(along == "x" || along == "y", "along", "must be 'x' or 'y'");
        mp.component = component[0];
        mp.along = along[0];
        mp.plug_velocity = plug_velocity;
        mp.plug_width = plug_width;
        mp.band_width = band_width;
        a.speckle.density = density;
        a.speckle.radius_min = radius[0];
        a.speckle.radius_max = radius[1];
        a.speckle.intensity_min = intensity[0];
        a.speckle.intensity_max = intensity[1];
        a.speckle.background = background;
        a.speckle.seed = seed;
        a.camera.bit_depth = bit_depth;
        a.camera.contrast = contrast;
        a.camera.offset = offset;
        a.camera.blur_sigma = blur;
        a.camera.noise_sigma = noise;
        a.camera.full_well = full_well;
        a.camera.noise_seed = noise_seed;
        a.points = std::move(points);
        return synthesise(a);
      },
      R"(Renders a synthetic speckle series of a known motion, as `grainflow synth` does.

Frame 0 is the reference; frame n is displaced by n times the motion's per-frame rate.
Motions: translation (ux, uy), rotation (angle [deg/frame] about centre), affine
(gradient = (du/dx, du/dy, dv/dx, dv/dy) per frame about centre), sinusoid (amplitude,
period along `along`, displacing `component`), shear_band (plug_velocity, plug_width,
band_width). Camera: bit_depth 8 or 16, contrast, offset, blur [px], noise (Gaussian read
noise, share of the range), full_well (Poisson shot noise, electrons at full scale).

Returns a dict: images (frames x height x width, uint8 or uint16), u, v (frames x height
x width, float64 [px]: the exact displacement of every reference pixel), with points
(P x 2, x and y [px]) also points_u, points_v (frames x P [px]); units; motion.)",
      py::kw_only(), py::arg("frames") = 2, py::arg("width") = 256, py::arg("height") = 256,
      py::arg("motion") = "translation", py::arg("ux") = 0.0, py::arg("uy") = 0.0,
      py::arg("angle") = 0.0, py::arg("centre") = py::none(),
      py::arg("gradient") = std::array<double, 4>{0, 0, 0, 0}, py::arg("amplitude") = 0.0,
      py::arg("period") = 64.0, py::arg("component") = "x", py::arg("along") = "x",
      py::arg("plug_velocity") = 0.0, py::arg("plug_width") = 128.0, py::arg("band_width") = 16.0,
      py::arg("density") = 0.5, py::arg("radius") = std::array<double, 2>{2.0, 4.0},
      py::arg("intensity") = std::array<double, 2>{0.6, 1.0}, py::arg("background") = 0.1,
      py::arg("seed") = 1, py::arg("bit_depth") = 8, py::arg("contrast") = 1.0,
      py::arg("offset") = 0.0, py::arg("blur") = 0.0, py::arg("noise") = 0.0,
      py::arg("full_well") = 0.0, py::arg("noise_seed") = 7, py::arg("points") = py::none());
}

}  // namespace grainflow::python
