// `grainflow correlate`: facet correlation of an image series into displacement, velocity
// and strain-rate fields (Eulerian mode). Reads the configuration, builds the library's
// parameter structs, runs the pairs and writes the result file.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <optional>
#include <utility>
#include <vector>

#include "correlate_tracking.h"
#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/fft_correlator.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/result_file.h"
#include "grainflow/dic/tracking_file.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema correlate_schema() {
  config::Schema s;
  s.required("input.images", Kind::string,
             "Image series: printf pattern (img_%04d.tif), glob (frames/*.png), multi-page TIFF, "
             "video, or a camera file (Photron .cihx/.cih/.mraw, Phantom .cine)")
      .cli_alias = "--images";
  s.integer("input.start", 0,
            "First frame (pattern number, 0: the lowest on disk; or position in "
            "glob/pages/video/camera file)")
      .min = 0;
  s.integer("input.end", -1, "Last frame, inclusive (-1: to the last one)").min = -1;
  s.integer("input.stride", 1, "Use every n-th frame").min = 1;
  s.boolean("input.allow_gaps", false,
            "Skip missing frames inside a pattern's range and unreadable glob matches (each is "
            "reported); without it they are an error");
  s.optional("input.mask", Kind::string, "Mask image, non-zero = material").cli_alias = "--mask";

  auto& roi =
      s.optional("roi.rect", Kind::real_list, "Region of interest x, y, width, height", "px");
  roi.list_size = 4;
  roi.cli_alias = "--roi";
  s.optional("roi.polygon", Kind::real_list, "Region polygon x0, y0, x1, y1, ...", "px");

  auto& fw = s.integer("facet.width", 32, "Facet width", "px");
  fw.min = 1;
  fw.max = 4096;
  auto& fh = s.integer("facet.height", 32, "Facet height", "px");
  fh.min = 1;
  fh.max = 4096;
  auto& fraction =
      s.real("facet.min_fraction", 0.5, "Share of material pixels for a facet to be active");
  fraction.min = 0;
  fraction.max = 1;
  auto& sx = s.integer("grid.step_x", 16, "Horizontal distance between facet centres", "px");
  sx.min = 1;
  auto& sy = s.integer("grid.step_y", 16, "Vertical distance between facet centres", "px");
  sy.min = 1;

  auto& margin = s.integer("correlation.search_margin", 16,
                           "Largest displacement searched either side in the first pass", "px");
  margin.min = 1;
  s.optional("correlation.coarse_facets", Kind::real_list,
             "Square facet sizes of coarse-to-fine passes before the final one, largest first",
             "px");
  auto& pass_margin =
      s.integer("correlation.pass_margin", 4, "Search margin of every pass after the first", "px");
  pass_margin.min = 1;
  auto& noise = s.optional(
      "correlation.noise_level", Kind::real,
      "Noise standard deviation of every image, for the uncertainties sigma_u, sigma_v of the "
      "Eulerian mode (unset: estimated per pair by correlation.noise_estimator)",
      "grey levels");
  noise.min = 0;
  s.choice("correlation.noise_estimator", "residual", {"residual", "image"},
           "Noise estimate per pair: the median residual of the converged IC-GN facets "
           "(calibrated), or Immerkaer's estimator on each image (counts fine texture as "
           "noise: overestimates on speckle)");
  s.choice("subpixel.method", "gaussian", {"gaussian", "parabolic", "gaussian_2d"},
           "Subpixel fit of the correlation peak")
      .cli_alias = "--subpixel";
  s.choice("refine.method", "icgn", {"icgn", "none"},
           "Refinement after the peak fit (IC-GN removes peak locking)")
      .cli_alias = "--refine";
  auto& iterations = s.integer("refine.max_iterations", 20, "IC-GN iteration limit");
  iterations.min = 1;
  iterations.max = 1000;
  auto& tolerance = s.real("refine.tolerance", 1e-3, "IC-GN convergence limit on |dp|", "px");
  tolerance.min = 0;
  tolerance.min_exclusive = true;
  s.choice("refine.shape_function", "first", {"first", "second", "auto"},
           "IC-GN shape function: first order (affine), second order (removes the bias "
           "u''w^2/24 of curved fields), or auto (second order where an F test of the "
           "first-order residual says the field curves)")
      .cli_alias = "--shape-function";
  auto& f_limit = s.real("refine.curvature_f_limit", 4.0,
                         "auto: F statistic of the second-order terms above which a facet is "
                         "refined at second order");
  f_limit.min = 1;

  auto& zncc = s.real("validation.min_zncc", 0.6, "Correlation below which a facet is rejected");
  zncc.min = -1;
  zncc.max = 1;
  s.real("validation.min_peak_ratio", 1.0, "Highest/second peak ratio limit (1: off)").min = 0;
  s.boolean("validation.median_test", true, "Normalised median test (Westerweel & Scarano)");
  s.real("validation.median_threshold", 2.0, "Median test threshold").min = 0;
  auto& epsilon = s.real("validation.median_epsilon", 0.1, "Median test noise level", "px");
  epsilon.min = 0;
  epsilon.min_exclusive = true;
  s.boolean("validation.replace", false,
            "Replace outliers by the mean of their valid neighbours (flagged replaced)");
  s.real("validation.split_limit", 0.0,
         "Split-facet test of IC-GN facets: halves that part from the facet's warp by more than "
         "this (and validation.split_sigmas) flag it discontinuity (0: off; Eulerian mode)",
         "px")
      .min = 0;
  auto& split_sigmas =
      s.real("validation.split_sigmas", 6.0,
             "Split-facet test: standard uncertainties of the facet the halves may part by");
  split_sigmas.min = 0;
  auto& k = s.integer("smoothing.integration_k", 1,
                      "Integration matrix: k x k average of valid neighbours (odd; 1: off)");
  k.min = 1;
  k.max = 99;
  auto& window =
      s.integer("strain.half_window", 1, "Strain plane fit over (2m+1) x (2m+1) grid points: m");
  window.min = 1;
  window.max = 50;

  s.choice("pairs.scheme", "sliding", {"sliding", "disjoint", "fixed"},
           "Frame pairs: (1+2),(2+3) sliding; (1+2),(3+4) disjoint; all against a reference")
      .cli_alias = "--pairs";
  auto& delta = s.integer("pairs.delta", 1, "Frames between the two images of a pair");
  delta.min = 1;
  s.integer("pairs.reference", 0, "Reference frame of the fixed scheme (series position)").min = 0;

  auto& fps = s.optional("camera.fps", Kind::real,
                         "Frame rate of the recording (unset: a camera file's own, else times in "
                         "frames, velocities per frame)",
                         "1/s");
  fps.min = 0;
  fps.min_exclusive = true;
  fps.cli_alias = "--fps";
  auto& scale =
      s.optional("camera.scale", Kind::real,
                 "Object size of one pixel (unset: positions and velocities in px)", "mm/px");
  scale.min = 0;
  scale.min_exclusive = true;
  scale.cli_alias = "--scale";
  auto& origin = s.optional("camera.origin", Kind::real_list,
                            "Pixel position of the physical origin x, y (default 0, 0)", "px");
  origin.list_size = 2;
  s.choice("camera.y_axis", "down", {"down", "up"}, "Direction of physical y");
  s.real("camera.start_time", 0.0,
         "Time of the first frame (needs camera.fps; unset with a camera file: its time from the "
         "trigger)",
         "s");

  s.required("output.file", Kind::string, "Result file (HDF5; an .xmf sidecar is written beside)")
      .cli_alias = "-o,--output";
  s.boolean("output.csv", false, "Also write one CSV file per pair (name_pair_NNNN.csv)");
  s.boolean("output.compress", false, "Deflate-compress the field stacks");
  auto& threads =
      s.integer("run.threads", 0, "Threads for the facet loops (0: OpenMP's default, all cores)");
  threads.min = 0;
  threads.max = 1024;  // beyond any machine; 10^5 threads crashed in the OpenMP runtime
  auto& max_image = s.real("run.max_image_mb", 1024,
                           "Largest frame read, decoded as 4-byte grey levels; a frame whose "
                           "header declares more is refused before it is decoded",
                           "MB");
  max_image.min = 0;
  max_image.min_exclusive = true;
  add_tracking_keys(s);
  s.boolean("run.resume", false,
            "Continue output.file after its last finished pair (a killed or interrupted run "
            "with the same configuration); without the file, start it");
  s.string("run.fft_wisdom", "",
           "FFTW wisdom file: plans are read from it and measured ones added, so that repeated "
           "runs use the same plans and give bit-identical results (empty: off)");
  return s;
}

// "32x16" or "32" -> (32, 16) / (32, 32).
std::pair<std::string, std::string> split_size(const std::string& text, const std::string& option) {
  const auto x = text.find_first_of("xX");
  auto number = [&](const std::string& part) {
    if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos) {
      throw CLI::ValidationError(option, "'" + text + "': expected W or WxH in pixels");
    }
    return part;
  };
  if (x == std::string::npos)
    return {number(text), number(text)};
  return {number(text.substr(0, x)), number(text.substr(x + 1))};
}

void add_shorthands(CLI::App& app, std::vector<config::Override>& overrides) {
  app.add_option_function<std::string>(
         "--facet",
         [&overrides](const std::string& value) {
           const auto [w, h] = split_size(value, "--facet");
           overrides.push_back({"facet.width", w, "--facet"});
           overrides.push_back({"facet.height", h, "--facet"});
         },
         "Facet size W or WxH (sets facet.width, facet.height)")
      ->group("Shorthands");
  app.add_option_function<std::string>(
         "--step",
         [&overrides](const std::string& value) {
           const auto [x, y] = split_size(value, "--step");
           overrides.push_back({"grid.step_x", x, "--step"});
           overrides.push_back({"grid.step_y", y, "--step"});
         },
         "Grid step S or SXxSY (sets grid.step_x, grid.step_y)")
      ->group("Shorthands");
  app.add_flag_callback(
         "--csv",
         [&overrides] {
           overrides.push_back({"output.csv", "true", "--csv"});
         },
         "Also write one CSV file per pair (sets output.csv)")
      ->group("Shorthands");
  app.add_flag_callback(
         "--allow-gaps",
         [&overrides] {
           overrides.push_back({"input.allow_gaps", "true", "--allow-gaps"});
         },
         "Skip missing frames and unreadable glob matches, each reported (sets "
         "input.allow_gaps)")
      ->group("Shorthands");
  app.add_flag_callback(
         "--resume",
         [&overrides] {
           overrides.push_back({"run.resume", "true", "--resume"});
         },
         "Continue an interrupted run in its output file (sets run.resume)")
      ->group("Shorthands");
}

// Keys that do not change what a run computes: a resumed run may set them otherwise.
const std::vector<std::string> kRunOnlyKeys = {"run.threads",          "run.resume",
                                               "run.fft_wisdom",       "run.max_image_mb",
                                               "run.checkpoint_every", "output.file"};

struct Setup {
  dic::ImageSeriesParams series;
  std::optional<std::string> mask;
  dic::FacetGridParams grid;
  dic::CorrelationParams correlation;
  dic::PairingParams pairing;
  dic::PhysicalParams physical;
  dic::StrainParams strain;
};

Setup read_setup(const config::Config& c) {
  Setup s;
  s.series.source = c.string("input.images");
  s.series.start = static_cast<int>(c.integer("input.start"));
  s.series.end = static_cast<int>(c.integer("input.end"));
  s.series.stride = static_cast<int>(c.integer("input.stride"));
  s.series.allow_gaps = c.boolean("input.allow_gaps");
  s.series.max_image_mb = c.real("run.max_image_mb");
  if (s.series.end >= 0 && s.series.end < s.series.start) {
    c.fail("input.end", "must not be before input.start");
  }
  if (c.has("input.mask"))
    s.mask = c.string("input.mask");

  s.grid.facet_width = static_cast<int>(c.integer("facet.width"));
  s.grid.facet_height = static_cast<int>(c.integer("facet.height"));
  s.grid.step_x = static_cast<int>(c.integer("grid.step_x"));
  s.grid.step_y = static_cast<int>(c.integer("grid.step_y"));
  s.grid.min_active_fraction = c.real("facet.min_fraction");
  if (c.has("roi.rect")) {
    const auto& r = c.reals("roi.rect");
    if (r[2] < 1 || r[3] < 1)
      c.fail("roi.rect", "width and height must be at least 1 px");
    s.grid.roi = cv::Rect(static_cast<int>(r[0]), static_cast<int>(r[1]), static_cast<int>(r[2]),
                          static_cast<int>(r[3]));
  }
  if (c.has("roi.polygon")) {
    const auto& p = c.reals("roi.polygon");
    if (p.size() % 2 != 0 || p.size() < 6)
      c.fail("roi.polygon", "needs at least 3 pairs x, y");
    for (std::size_t i = 0; i + 1 < p.size(); i += 2)
      s.grid.polygon.emplace_back(p[i], p[i + 1]);
  }

  auto& cp = s.correlation;
  cp.search_margin = static_cast<int>(c.integer("correlation.search_margin"));
  cp.pass_margin = static_cast<int>(c.integer("correlation.pass_margin"));
  if (c.has("correlation.coarse_facets")) {
    int previous = 0;
    for (double size : c.reals("correlation.coarse_facets")) {
      const int n = static_cast<int>(size);
      if (n != size || n <= std::max(s.grid.facet_width, s.grid.facet_height) ||
          (previous > 0 && n >= previous)) {
        c.fail("correlation.coarse_facets",
               "sizes must be whole pixels, larger than the facet and decreasing");
      }
      cp.coarse_facets.push_back(n);
      previous = n;
    }
  }
  cp.subpixel = dic::subpixel_method_from_name(c.string("subpixel.method"));
  cp.refinement = dic::refinement_from_name(c.string("refine.method"));
  cp.icgn.max_iterations = static_cast<int>(c.integer("refine.max_iterations"));
  cp.icgn.tolerance = c.real("refine.tolerance");
  cp.icgn.shape_function = dic::shape_function_from_name(c.string("refine.shape_function"));
  cp.icgn.curvature_f_limit = c.real("refine.curvature_f_limit");
  if (c.has("correlation.noise_level"))
    cp.uncertainty.noise_level = c.real("correlation.noise_level");
  cp.uncertainty.estimator =
      dic::noise_estimator_from_name(c.string("correlation.noise_estimator"));
  cp.validation.min_zncc = c.real("validation.min_zncc");
  cp.validation.min_peak_ratio = c.real("validation.min_peak_ratio");
  cp.validation.median_test = c.boolean("validation.median_test");
  cp.validation.median_threshold = c.real("validation.median_threshold");
  cp.validation.median_epsilon = c.real("validation.median_epsilon");
  cp.validation.replace_outliers = c.boolean("validation.replace");
  cp.validation.split_limit = c.real("validation.split_limit");
  cp.validation.split_sigmas = c.real("validation.split_sigmas");
  cp.integration_k = static_cast<int>(c.integer("smoothing.integration_k"));
  if (cp.integration_k % 2 == 0)
    c.fail("smoothing.integration_k", "must be odd");
  s.strain.half_window = static_cast<int>(c.integer("strain.half_window"));

  s.pairing.scheme = dic::pairing_scheme_from_name(c.string("pairs.scheme"));
  s.pairing.delta = static_cast<int>(c.integer("pairs.delta"));
  s.pairing.reference = static_cast<int>(c.integer("pairs.reference"));

  // Without a frame rate or a scale the run counts in frames and pixels, and says so
  // in the units it writes, rather than passing 1 frame/s or 1 mm/px off as measured.
  s.physical.fps_known = c.has("camera.fps");
  s.physical.scale_known = c.has("camera.scale");
  s.physical.fps = s.physical.fps_known ? c.real("camera.fps") : 1.0;
  s.physical.stride = s.series.stride;
  s.physical.metres_per_px = s.physical.scale_known ? c.real("camera.scale") * 1e-3 : 1.0;
  if (c.has("camera.origin")) {
    s.physical.origin_x = c.reals("camera.origin")[0];
    s.physical.origin_y = c.reals("camera.origin")[1];
  }
  s.physical.y_up = c.string("camera.y_axis") == "up";
  s.physical.start_time = c.real("camera.start_time");
  return s;
}

// The shortest and longest interval between consecutive times (0, 0 for fewer than two).
std::pair<double, double> interval_range(const std::vector<double>& times) {
  if (times.size() < 2)
    return {0, 0};
  double shortest = times[1] - times[0], longest = shortest;
  for (std::size_t k = 2; k < times.size(); ++k) {
    shortest = std::min(shortest, times[k] - times[k - 1]);
    longest = std::max(longest, times[k] - times[k - 1]);
  }
  return {shortest, longest};
}

std::string seconds(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// A camera file's header knows the frame rate and when its frames were taken: they are the
// defaults of camera.fps and camera.start_time, so that a run on a .cihx or .cine counts in
// seconds from the trigger without being told the rate again, and in the file's own rate
// rather than one copied by hand. A value given on the command line or in a file wins.
void take_camera_timing(const config::Config& c, const dic::ImageSeries& series,
                        dic::PhysicalParams& physical) {
  const auto& camera = series.camera();
  if (camera) {
    const std::string header = series.files().front();  // files() is a copy
    const bool fps_from_file = !physical.fps_known;
    if (fps_from_file) {
      physical.fps = camera->fps;
      physical.fps_known = true;
      log::info("correlate: ", camera->fps, " fps from '", header, "'");
    } else if (physical.fps != camera->fps) {
      log::warn("correlate: camera.fps = ", physical.fps, " (", c.origin("camera.fps").describe(),
                ") instead of the ", camera->fps, " fps that '", header, "' records");
    }
    const config::Origin& origin = c.origin("camera.start_time");
    if (!origin.command_line && origin.file.empty()) {
      physical.start_time = fps_from_file
                                ? camera->times.front()
                                : static_cast<double>(camera->frame_numbers.front()) / physical.fps;
    }
    // A cine's time block says when each frame was taken: with the header's rate (no
    // camera.fps given) those stamps are the clock of times and velocities, so that a dropped
    // frame or a changed rate does not scale the velocities of its pairs. A rate given by the
    // user is the clock it asks for; stamps that disagree with it are reported.
    if (camera->times_recorded && fps_from_file) {
      // A stamp that does not advance would give a pair no time to move in (an infinite
      // velocity) or one backwards in time: the clock is broken, and the run says where.
      for (std::size_t k = 1; k < camera->times.size(); ++k) {
        if (!(camera->times[k] > camera->times[k - 1])) {
          throw InputError("Phantom cine '" + header + "': the time stamp of frame " +
                           std::to_string(k) + " (" + seconds(camera->times[k]) +
                           " s) is not after that of frame " + std::to_string(k - 1) + " (" +
                           seconds(camera->times[k - 1]) +
                           " s): give camera.fps (--fps) to time the frames by the rate");
        }
      }
      physical.frame_times = camera->times;
      const auto [shortest, longest] = interval_range(camera->times);
      log::info("correlate: times and velocities from the time stamps of '", header, "' (",
                camera->times.size() > 1
                    ? "frames " + seconds(shortest) + " to " + seconds(longest) + " s apart"
                    : std::string("one frame"),
                ")");
    } else {
      log::info("correlate: times and velocities from the frame rate, ", physical.fps, " fps");
      if (camera->times_recorded) {
        const double dt = physical.stride / physical.fps;
        for (std::size_t k = 1; k < camera->times.size(); ++k) {
          const double step = camera->times[k] - camera->times[k - 1];
          if (std::abs(step - dt) > 0.01 * dt) {
            log::warn("correlate: the time stamps of '", header, "' are ", step,
                      " s apart at frame ", k, ", not ", dt,
                      " s (1/fps x stride): times and velocities assume ", physical.fps,
                      " fps (camera.fps given); without it they follow the stamps");
            break;
          }
        }
      }
    }
  }
  if (!physical.fps_known && physical.start_time != 0)
    c.fail("camera.start_time", "is in seconds and needs camera.fps (--fps)");
}

// One warning for a run that writes pixels or frames instead of metres and seconds.
void warn_missing_units(const dic::PhysicalParams& physical) {
  if (physical.fps_known && physical.scale_known)
    return;
  std::string missing;
  if (!physical.fps_known && !physical.scale_known)
    missing = "no frame rate (camera.fps, --fps) and no scale (camera.scale, --scale)";
  else if (!physical.fps_known)
    missing = "no frame rate (camera.fps, --fps)";
  else
    missing = "no scale (camera.scale, --scale)";
  log::warn("correlate: ", missing, " given: positions in ", dic::length_unit(physical),
            ", times in ", physical.fps_known ? "s" : "frames", ", velocities in ",
            dic::velocity_unit(physical), ", strain rates in ", dic::rate_unit(physical));
}

// Checks that need the image size, each naming its key.
void check_against_image(const config::Config& c, const Setup& s, cv::Size image) {
  cv::Rect region(0, 0, image.width, image.height);
  if (s.grid.roi) {
    const cv::Rect inside = *s.grid.roi & region;
    if (inside != *s.grid.roi) {
      c.fail("roi.rect", "reaches outside the " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + " px images");
    }
    region = inside;
  }
  if (s.grid.facet_width > region.width) {
    c.fail("facet.width",
           "larger than the region of interest (" + std::to_string(region.width) + " px wide)");
  }
  if (s.grid.facet_height > region.height) {
    c.fail("facet.height",
           "larger than the region of interest (" + std::to_string(region.height) + " px high)");
  }
  const int largest = s.correlation.coarse_facets.empty()
                          ? std::max(s.grid.facet_width, s.grid.facet_height)
                          : s.correlation.coarse_facets.front();
  const int window = dic::search_window_size(largest, s.correlation.search_margin);
  if (window > image.width || window > image.height) {
    c.fail("correlation.search_margin",
           "the search window (" + std::to_string(window) +
               " px: facet plus twice the margin, rounded up to an FFT size) " +
               "is larger than the images (" + std::to_string(image.width) + "x" +
               std::to_string(image.height) + " px)");
  }
}

void run_correlate(const config::Config& c) {
  Setup setup = read_setup(c);
  const auto threads = c.integer("run.threads");
  if (threads > 0)  // 0 leaves OpenMP's default (all cores, or OMP_NUM_THREADS)
    dic::set_facet_threads(static_cast<int>(threads));

  dic::ImageSeries series(setup.series);
  take_camera_timing(c, series, setup.physical);
  warn_missing_units(setup.physical);
  check_against_image(c, setup, series.frame_size());
  cv::Mat mask;
  if (setup.mask)
    mask = dic::load_mask(*setup.mask, series.frame_size());
  std::optional<dic::FacetGrid> grid;
  try {
    grid.emplace(series.frame_size(), setup.grid, mask);
  } catch (const InputError& error) {
    throw InputError(std::string(error.what()) +
                     (setup.mask ? " (mask '" + *setup.mask + "')" : std::string()));
  }
  // Every output is checked against every input and locked before any is written.
  const std::filesystem::path output = c.string("output.file");
  RunFiles files(c);
  for (const std::string& frame : series.files())
    files.input("frame of input.images", frame);
  if (setup.mask)
    files.input("input.mask", *setup.mask);
  files.output("output.file", output);
  files.output("the XDMF sidecar of output.file", sidecar_path(output, ".xmf"));
  const bool lagrangian = lagrangian_mode(c);
  if (c.boolean("output.csv")) {
    const std::size_t count =
        lagrangian ? static_cast<std::size_t>(series.size())
                   : dic::make_pairs(static_cast<int>(series.size()), setup.pairing).size();
    for (std::size_t k = 0; k < count; ++k) {
      files.output("a CSV file of output.csv",
                   lagrangian ? dic::stage_csv_path(output, k) : dic::pair_csv_path(output, k));
    }
  }
  if (lagrangian)
    files.output("the tracking state of output.file",
                 dic::TrackingResultWriter::state_path(output));
  files.output("run.fft_wisdom", c.string("run.fft_wisdom"));
  files.check();
  const OutputLock lock({output, sidecar_path(output, ".xmf")});

  // Plans from a wisdom file first, then (Eulerian), when resuming, those stored in the
  // result file, so that the correlators made below repeat the first run's plans.
  const std::filesystem::path wisdom_file = c.string("run.fft_wisdom");
  if (!wisdom_file.empty())
    dic::import_fft_wisdom_file(wisdom_file);
  if (lagrangian) {
    if (setup.correlation.validation.split_limit > 0)
      log::warn("correlate: validation.split_limit is not used in Lagrangian mode");
    run_tracking(c, series, *grid, setup.correlation, setup.physical, setup.strain, kRunOnlyKeys);
    return;
  }
  dic::ResultFileInfo info;
  info.config_toml = c.to_toml();
  info.images = setup.series.source;
  info.physical = setup.physical;
  info.compress = c.boolean("output.compress");
  info.pair_csv = c.boolean("output.csv");

  std::optional<dic::DicResultWriter> writer;
  if (c.boolean("run.resume") && std::filesystem::exists(output)) {
    writer.emplace(dic::DicResultWriter::resume(
        output, *grid, info,
        {&c, kRunOnlyKeys, dic::make_pairs(static_cast<int>(series.size()), setup.pairing)}));
    if (writer->complete()) {
      std::cout << output.string() << " is complete (" << writer->pairs_written()
                << " pairs): nothing to resume\n";
      return;
    }
  }
  dic::EulerianAnalysis analysis(series, *grid, setup.correlation, setup.pairing, setup.physical,
                                 setup.strain);
  if (!wisdom_file.empty())
    dic::export_fft_wisdom_file(wisdom_file);
  if (!writer) {
    info.fft_wisdom = dic::export_fft_wisdom();
    writer.emplace(output, *grid, info);
  }

  const std::size_t first = writer->pairs_written(), pairs = analysis.pairs().size();
  log::info("correlate: ", series.size(), " frames of ", series.frame_size().width, "x",
            series.frame_size().height, " px, ", grid->nx(), "x", grid->ny(), " facets (",
            grid->active_count(), " active), ", pairs, " pairs",
            first > 0 ? ", resuming after pair " + std::to_string(first - 1) : std::string());
  Progress progress("correlate", static_cast<std::int64_t>(pairs - first), "pairs");
  std::size_t valid = 0, total = 0;
  for (std::size_t k = first; k < pairs; ++k) {
    if (interrupt_requested()) {
      throw Interrupted("interrupted after " + std::to_string(k) + " pairs; " + output.string() +
                        " holds them; rerun with --resume to continue");
    }
    const dic::PairResult result = analysis.run(k);
    writer->append(result);
    valid += result.field.count(dic::FacetStatus::valid);
    total += grid->active_count();
    progress.update(static_cast<std::int64_t>(k + 1 - first),
                    std::to_string(result.field.count(dic::FacetStatus::valid)) + " valid");
  }
  writer->finish();
  progress.finish();
  const double share =
      total > 0 ? 100.0 * static_cast<double>(valid) / static_cast<double>(total) : 0.0;
  std::cout << "wrote " << output.string() << " (" << writer->pairs_written() << " pairs";
  if (first > 0)
    std::cout << ", " << pairs - first << " of them now";
  std::cout << ", " << grid->nx() << "x" << grid->ny() << " facets, " << std::fixed
            << std::setprecision(1) << share << " % of active facets valid)";
  if (!writer->xdmf_path().empty())
    std::cout << " and " << writer->xdmf_path().string();
  std::cout << "\n";
}

}  // namespace

Subcommand make_correlate_command() {
  Subcommand command;
  command.name = "correlate";
  command.summary = "Correlate an image series into displacement, velocity and strain-rate fields";
  command.description =
      "Facets of WxH pixels on a grid of step SXxSY are matched between frame pairs by\n"
      "FFT zero-normalised cross-correlation, a subpixel peak fit and IC-GN refinement,\n"
      "then validated (correlation, peak ratio, normalised median test). Velocities are\n"
      "displacement * scale * fps / delta. Example:\n"
      "  grainflow correlate --images 'img_%04d.tif' --facet 32 --step 16 --fps 4000 \\\n"
      "      --scale 0.1 -o run.h5\n"
      "A Photron (.cihx, .cih with its .mraw) or Phantom (.cine) recording is read directly;\n"
      "its header gives the frame rate and the times from the trigger.\n"
      "A killed or interrupted run continues where it stopped with the same command line\n"
      "and --resume. With --mode lagrangian the facets of the first frame follow the\n"
      "material through the series instead (reference updates, lost and recovered facets,\n"
      "accumulated displacement and strain); see the tracking.* keys.";
  command.schema = correlate_schema;
  command.add_shorthands = add_shorthands;
  command.run = run_correlate;
  return command;
}

}  // namespace grainflow::tools
