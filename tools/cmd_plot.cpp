// `grainflow plot`: pictures of a DIC result file (kind "dic"): for one stage, or every
// stage, the camera image under a semi-transparent colour map of one quantity with
// quiver arrows and a colour bar, as PNG files and/or one MP4/AVI video; axes in mm (px
// for an unscaled result) and a scale bar. Of an SPH result file (kind "sph"): one
// snapshot's particles as discs coloured by a per-particle quantity, with its walls
// (compare/snapshot_plot.h). Of a CSV time series: chosen columns as lines; of a
// comparison: one profile line at a stage, measured and simulated speed
// (compare/series_plot.h).
//
// A stage is one entry of the result stacks (one frame pair), numbered from 0 like the
// per-pair CSV files. It is drawn over the first frame of its pair, found through the
// series the run read (DicResultReader::series(): the `images` attribute and the
// input.start/end/stride of the stored configuration). A relative source is tried from
// the working directory, then from the result file's folder, then as a file name inside
// that folder. A frame that cannot be read is replaced by a mid-grey background with a
// warning, or is an error with plot.require_images.

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <tuple>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/compare/external_simulation.h"
#include "grainflow/compare/series_plot.h"
#include "grainflow/compare/snapshot_plot.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/plot.h"
#include "grainflow/dic/result_reader.h"
#include "grainflow/dic/vector_figure.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

namespace fs = std::filesystem;
using config::Kind;

const std::vector<std::string> kQuantities{
    "speed", "u",         "v",       "vx",      "vy",       "exx",      "eyy",
    "exy",   "vorticity", "sigma_u", "sigma_v", "sigma_vx", "sigma_vy", "E_xx",
    "E_yy",  "E_xy",      "eng_xx",  "eng_yy",  "eng_shear"};
// Fields only a Lagrangian (tracked) result holds.
bool tracking_only(const std::string& quantity) {
  return quantity.rfind("E_", 0) == 0 || quantity.rfind("eng_", 0) == 0;
}
// The standard uncertainties (dic/uncertainty.h): fields of Eulerian results since file
// format 3, of tracking files (sigma_vx, sigma_vy since their format 3); magnitudes, drawn
// on a perceptual map.
bool uncertainty(const std::string& quantity) {
  return quantity.rfind("sigma_", 0) == 0;
}

config::Schema plot_schema() {
  config::Schema s;
  s.required("input.file", Kind::string,
             "DIC result file written by grainflow correlate, or SPH result file written by "
             "grainflow simulate (.h5)");
  auto& stage = s.integer("plot.stage", 0, "Stage (frame pair) to draw, from 0");
  stage.min = 0;
  stage.cli_alias = "--stage";
  auto& snapshot = s.optional("plot.snapshot", Kind::integer,
                              "Snapshot of an SPH result to draw, from 0 (default: the last)");
  snapshot.min = 0;
  snapshot.cli_alias = "--snapshot";
  s.optional("sph.section", Kind::string,
             "A 3-D SPH run's section: axis=position,half_thickness (e.g. z=0.01,0.002)", "m");
  s.optional("plot.series", Kind::string_list,
             "Columns of a CSV time series to draw as lines (default: kinetic_energy)")
      .cli_alias = "--series";
  s.string("plot.x", "time", "The CSV column along the x axis of a line plot");
  s.optional("plot.profile", Kind::string,
             "Profile line of a comparison (compare --profiles.lines: line0, ...) to draw at "
             "plot.stage: the measured and the simulated speed along it")
      .cli_alias = "--profile";
  auto& size = s.integer("plot.size", 800, "Longer side of an SPH snapshot's picture", "px");
  size.min = 64;
  size.max = 8192;
  s.boolean("plot.all", false, "Draw every stage (output.file is then a printf pattern)");
  s.string("plot.quantity", "speed",
           "Quantity in colour: speed |v|, displacement u/v, velocity vx/vy, strain rate, "
           "vorticity, the standard uncertainty sigma_u/sigma_v [px] (of a Lagrangian result: of "
           "the accumulated displacement) or sigma_vx/sigma_vy; of a Lagrangian result also "
           "Green-Lagrange E_* and engineering eng_* strain; of an SPH snapshot speed, vx, vy, vz, "
           "p, q, sxx, syy, sxy, szz, sxz, syz, density, eps_p, volumetric_strain or material")
      .cli_alias = "--quantity";
  std::vector<std::string> maps{"auto"};
  for (const auto& name : dic::colormap_names())
    maps.push_back(name);
  s.choice("plot.colormap", "auto", maps,
           "Colour map; auto: viridis for speed, the blue-white-red diverging map for signed "
           "quantities")
      .cli_alias = "--colormap";
  auto& limits = s.optional("plot.limits", Kind::real_list,
                            "Colour limits lo, hi (default: over all drawn stages; symmetric "
                            "about zero for the diverging map)");
  limits.list_size = 2;
  limits.cli_alias = "--limits";
  auto& alpha = s.real("plot.alpha", 0.6, "Opacity of the colour map over the image");
  alpha.min = 0;
  alpha.max = 1;
  alpha.cli_alias = "--alpha";
  s.choice("plot.interpolation", "cell", {"cell", "bilinear"},
           "Colour per facet step cell, or bilinear between facet centres");
  auto& every = s.integer("plot.arrows_every", 4, "Quiver arrow at every n-th facet (0: none)");
  every.min = 0;
  every.cli_alias = "--arrows-every";
  s.real("plot.arrow_scale", 0.0,
         "Arrow length per pixel of displacement (0: longest arrow 0.9 of the arrow spacing)")
      .min = 0;
  auto& stretch = s.real("plot.stretch", 0.5,
                         "Grey contrast stretch: share of darkest and brightest pixels that "
                         "saturate",
                         "%");
  stretch.min = 0;
  stretch.max = 49;
  s.boolean("plot.axes", true,
            "Axes with tick labels along the left and bottom edges, in mm (px for a result "
            "without a scale)");
  s.boolean("plot.scale_bar", true, "A scale bar in the picture's lower-right corner (with axes)");
  s.boolean("plot.require_images", false,
            "Fail when a source frame cannot be read (default: grey background and a warning)");
  s.optional("output.file", Kind::string,
             "Picture: .png, or .svg/.pdf (vector, where built with cairo); with plot.all a "
             "printf pattern such as frames/stage_%04d.png")
      .cli_alias = "-o,--output";
  s.optional("output.video", Kind::string, "Video of every stage: .mp4 (mp4v) or .avi").cli_alias =
      "--video";
  auto& fps = s.real("output.video_fps", 10.0, "Frames per second of the video", "1/s");
  fps.min = 0;
  fps.min_exclusive = true;
  s.choice("output.video_codec", "auto", {"auto", "mp4v", "mjpg", "ffv1"},
           "Video codec; auto: mp4v for .mp4, MJPG for .avi");
  return s;
}

void add_shorthands(CLI::App& app, std::vector<config::Override>& overrides) {
  app.add_flag_callback(
         "--all",
         [&overrides] {
           overrides.push_back({"plot.all", "true", "--all"});
         },
         "Draw every stage (sets plot.all)")
      ->group("Shorthands");
}

// What one stage shows, read from the result file.
struct Stage {
  dic::PanelData data;
  double time = 0;
  std::int64_t frame_a = 0, frame_b = 0;
};

// The stages of a result file as panel data.
class ResultReader {
 public:
  explicit ResultReader(const fs::path& path) : file_(path) {
    const auto& x = file_.x();
    const auto& y = file_.y();
    const int nx = file_.nx(), ny = file_.ny();
    if (nx < 1 || ny < 1 || x.size() != file_.size() || y.size() != file_.size()) {
      throw InputError(path.string() + ": the facet grid is empty or inconsistent");
    }
    grid_.nx = nx;
    grid_.ny = ny;
    grid_.x0 = x.front();
    grid_.y0 = y.front();
    grid_.step_x = nx > 1 ? x[1] - x[0] : file_.facet_width();
    grid_.step_y = ny > 1 ? y[static_cast<std::size_t>(nx)] - y[0] : file_.facet_height();
    if (!(grid_.step_x > 0) || !(grid_.step_y > 0)) {
      throw InputError(path.string() + ": facet centres are not on a regular grid");
    }
    // The image size is not stored; the facets' extent is what a grey background needs.
    extent_ =
        cv::Size(static_cast<int>(std::ceil(x.back() + 0.5 * (file_.facet_width() - 1) + 1)),
                 static_cast<int>(std::ceil(y.back() + 0.5 * (file_.facet_height() - 1) + 1)));
  }

  std::size_t stages() const { return file_.pairs(); }
  bool lagrangian() const { return file_.lagrangian(); }
  bool complete() const { return file_.complete(); }
  cv::Size extent() const { return extent_; }
  const std::string& images() const { return file_.images(); }
  const dic::ImageSeriesParams& series() const { return file_.series(); }
  const fs::path& path() const { return file_.path(); }
  const dic::PhysicalParams& physical() const { return file_.physical(); }

  h5::Meta meta(const std::string& quantity) const {
    return file_.meta(quantity == "speed" ? "vx" : quantity);
  }

  Stage read(std::size_t index, const std::string& quantity) const {
    if (tracking_only(quantity) && !file_.lagrangian()) {
      throw InputError(path().string() + ": '" + quantity +
                       "' is a field of Lagrangian results; this one is Eulerian");
    }
    if (uncertainty(quantity) && !file_.has_field(quantity)) {
      const bool velocity = quantity == "sigma_vx" || quantity == "sigma_vy";
      if (file_.lagrangian()) {
        throw InputError(path().string() + ": no '" + quantity +
                         (velocity ? "': the tracking file was written before it stored the "
                                     "velocity's uncertainty (format 3)"
                                   : "': the tracking file was written before uncertainties "
                                     "were stored"));
      }
      throw InputError(path().string() + ": no '" + quantity +
                       "': the file was written before uncertainties were stored (format 3)");
    }
    Stage s;
    s.time = file_.time()[index];
    s.frame_a = file_.frame_a()[index];
    s.frame_b = file_.frame_b()[index];
    s.data = read_panel(index, quantity, nullptr);
    s.data.grid = grid_;
    // Seeded generations below the reference grid's rows, each padded to its width: a
    // tracked panel draws every facet where its material is, whatever row holds it.
    for (const auto& generation : file_.generations()) {
      if (!generation.holds(index))
        continue;
      const dic::PanelData part = read_panel(index, quantity, &generation);
      append_rows(s.data, part, generation);
    }
    return s;
  }

 private:
  // One generation's panel data (the reference grid's when `generation` is null).
  dic::PanelData read_panel(std::size_t index, const std::string& quantity,
                            const dic::DicResultReader::Generation* generation) const {
    const auto field = [&](const std::string& name) {
      return generation ? file_.field(name, index, *generation) : file_.field(name, index);
    };
    dic::PanelData data;
    const auto status = generation ? file_.status(index, *generation) : file_.status(index);
    data.valid.resize(status.size());
    for (std::size_t i = 0; i < status.size(); ++i) {
      data.valid[i] = status[i] == dic::FacetStatus::valid ||
                      status[i] == dic::FacetStatus::replaced ||
                      status[i] == dic::FacetStatus::recovered;
    }
    if (file_.lagrangian()) {
      // Drawn where the material went, over the stage's own frame; the arrows show the
      // last stage's motion (velocity * dt, back in pixels).
      data.x = field("x");
      data.y = field("y");
      data.fxx = field("fxx");
      data.fxy = field("fxy");
      data.fyx = field("fyx");
      data.fyy = field("fyy");
      data.facet_width = file_.facet_width();
      data.facet_height = file_.facet_height();
      const double to_px = file_.dt()[index] / file_.physical().metres_per_px;
      const double flip = file_.physical().y_up ? -1.0 : 1.0;
      data.arrow_u = field("vx");
      data.arrow_v = field("vy");
      for (std::size_t i = 0; i < data.arrow_u.size(); ++i) {
        data.arrow_u[i] *= to_px;
        data.arrow_v[i] *= flip * to_px;
      }
    } else {
      data.arrow_u = field("u");
      data.arrow_v = field("v");
    }
    if (quantity == "speed") {
      const auto vx = field("vx"), vy = field("vy");
      data.values.resize(vx.size());
      for (std::size_t i = 0; i < vx.size(); ++i)
        data.values[i] = std::hypot(vx[i], vy[i]);
    } else {
      data.values = field(quantity);
    }
    const std::size_t n = status.size();
    if (data.values.size() != n || data.arrow_u.size() != n || data.arrow_v.size() != n) {
      throw InputError(path().string() + ": stage " + std::to_string(index) + " of '" + quantity +
                       "' does not match the facet grid");
    }
    return data;
  }

  // Appends `part` (a generation's nx x ny facets at columns ix0 ..) to `data` as ny more
  // rows of data's width; the padding is invalid.
  static void append_rows(dic::PanelData& data, const dic::PanelData& part,
                          const dic::DicResultReader::Generation& generation) {
    const int width = data.grid.nx;
    const auto pad = [&](std::vector<double>& to, const std::vector<double>& from) {
      for (int r = 0; r < generation.ny; ++r) {
        for (int c = 0; c < width; ++c) {
          const int k = c - generation.ix0;
          to.push_back(k >= 0 && k < generation.nx
                           ? from[static_cast<std::size_t>(r) * generation.nx + k]
                           : std::nan(""));
        }
      }
    };
    for (auto member : {&dic::PanelData::values, &dic::PanelData::arrow_u, &dic::PanelData::arrow_v,
                        &dic::PanelData::x, &dic::PanelData::y, &dic::PanelData::fxx,
                        &dic::PanelData::fxy, &dic::PanelData::fyx, &dic::PanelData::fyy}) {
      pad(data.*member, part.*member);
    }
    for (int r = 0; r < generation.ny; ++r) {
      for (int c = 0; c < width; ++c) {
        const int k = c - generation.ix0;
        data.valid.push_back(k >= 0 && k < generation.nx
                                 ? part.valid[static_cast<std::size_t>(r) * generation.nx + k]
                                 : 0);
      }
    }
    data.grid.ny += generation.ny;
  }

  dic::DicResultReader file_;
  dic::GridGeometry grid_;
  cv::Size extent_;
};

// The source frames of the result, or none when they cannot be opened.
class SourceFrames {
 public:
  SourceFrames(const ResultReader& result, bool required) : required_(required) {
    // The series exactly as correlate read it (start, end, stride), so that the stage's
    // frame numbers, positions in that series, address the same files.
    dic::ImageSeriesParams params = result.series();
    if (result.images().empty()) {
      if (required_)
        throw InputError(result.path().string() +
                         " names no source images (correlated from "
                         "frames in memory)");
      log::info("plot: ", result.path().string(),
                " names no source images (correlated from frames in memory): drawing on a "
                "grey background");
      return;
    }
    std::string failure;
    for (const fs::path& candidate : candidates(result)) {
      params.source = candidate.string();
      try {
        series_.emplace(params);
        return;
      } catch (const Error& error) {
        if (failure.empty())
          failure = error.what();
      }
    }
    fail_or_warn("cannot open the source images '" + result.images() + "' of " +
                 result.path().string() + ": " + failure);
  }

  // The source images found (none when they could not be opened).
  std::vector<std::string> files() const {
    return series_ ? series_->files() : std::vector<std::string>{};
  }

  // Frame `position` of the series as stored, or an empty Mat (grey background).
  cv::Mat frame(std::int64_t position) {
    if (!series_)
      return {};
    if (position < 0 || position >= series_->size()) {
      fail_or_warn("frame " + std::to_string(position) + " is outside the source series (" +
                   std::to_string(series_->size()) + " frames)");
      return {};
    }
    try {
      return series_->read(static_cast<int>(position));
    } catch (const InputError& error) {
      fail_or_warn(error.what());
      return {};
    }
  }

 private:
  void fail_or_warn(const std::string& message) {
    if (required_)
      throw InputError(message);
    log::warn(message, "; drawing on a grey background");
  }

  static std::vector<fs::path> candidates(const ResultReader& result) {
    const fs::path source = result.images();
    std::vector<fs::path> list{source};
    if (source.is_relative() && result.path().has_parent_path()) {
      list.push_back(result.path().parent_path() / source);
      list.push_back(result.path().parent_path() / source.filename());
    }
    return list;
  }

  bool required_ = false;
  std::optional<dic::ImageSeries> series_;
};

bool is_printf_pattern(const std::string& text) {
  static const std::regex one_integer(R"(^([^%]|%%)*%0?[0-9]*d([^%]|%%)*$)");
  return std::regex_match(text, one_integer);
}

fs::path stage_path(const std::string& pattern, std::size_t stage) {
  std::vector<char> buffer(pattern.size() + 32);
  std::snprintf(buffer.data(), buffer.size(), pattern.c_str(), static_cast<int>(stage));
  return fs::path(buffer.data());
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (auto& ch : ext)
    ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

void write_png(const fs::path& path, const cv::Mat& image) {
  AtomicOutput out(path);
  // zlib's default level: a third smaller than OpenCV's fast default on speckle images.
  if (!cv::imwrite(out.temp_path().string(), image, {cv::IMWRITE_PNG_COMPRESSION, 6})) {
    throw OutputError("cannot write " + path.string());
  }
  out.commit();
}

// Pictures are PNG, or SVG/PDF where the build has cairo.
void check_picture_extension(const config::Config& c, const std::string& output) {
  const std::string ext = lower_extension(output);
  if (dic::vector_format(output)) {
    if (!dic::vector_figures_available())
      c.fail("output.file", dic::vector_figures_missing(output));
    return;
  }
  if (ext != ".png")
    c.fail("output.file", "'" + output + "': pictures are written as .png, .svg or .pdf");
}

// The FOURCC for output.video: mp4v in .mp4; MJPG (default), FFV1 or mp4v in .avi.
std::string video_fourcc(const config::Config& c) {
  const std::string ext = lower_extension(c.string("output.video"));
  const std::string codec = c.string("output.video_codec");
  if (ext == ".mp4") {
    if (codec != "auto" && codec != "mp4v") {
      c.fail("output.video_codec", "'" + codec + "' cannot go into an .mp4 file; use mp4v");
    }
    return "mp4v";
  }
  if (ext != ".avi")
    c.fail("output.video", "the video must be an .mp4 or .avi file");
  return codec == "auto" || codec == "mjpg" ? "MJPG" : codec == "ffv1" ? "FFV1" : "mp4v";
}

class Video {
 public:
  Video(const fs::path& path, const std::string& fourcc, double fps)
      : out_(path),
        fourcc_(cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3])),
        codec_(fourcc),
        fps_(fps) {}

  void write(const cv::Mat& figure) {
    // Encoders want even frame sizes; pad the figure's right and bottom edge.
    cv::Mat frame = figure;
    if (figure.cols % 2 != 0 || figure.rows % 2 != 0) {
      cv::copyMakeBorder(figure, frame, 0, figure.rows % 2, 0, figure.cols % 2,
                         cv::BORDER_REPLICATE);
    }
    if (!writer_.isOpened()) {
      size_ = frame.size();
      if (!writer_.open(out_.temp_path().string(), cv::CAP_ANY, fourcc_, fps_, size_, true)) {
        throw OutputError("cannot open a " + codec_ + " video writer for " +
                          out_.final_path().string() + " (OpenCV built without that codec?)");
      }
    }
    if (frame.size() != size_)
      cv::resize(frame, frame, size_);
    writer_.write(frame);
  }

  void commit() {
    writer_.release();
    out_.commit();
  }

 private:
  AtomicOutput out_;
  cv::VideoWriter writer_;
  int fourcc_ = 0;
  std::string codec_;
  double fps_ = 10;
  cv::Size size_;
};

std::string quantity_label(const std::string& quantity) {
  return quantity == "speed" ? "|v|" : quantity;
}

// `time` in the run's time unit: seconds, or frames for a run without a frame rate.
std::string format_time(double time, const dic::PhysicalParams& physical) {
  char text[64];
  const double seconds = time;
  if (!physical.fps_known) {
    std::snprintf(text, sizeof text, "%.4g frames", time);
  } else if (std::abs(seconds) < 1.0 && seconds != 0) {
    std::snprintf(text, sizeof text, "%.4g ms", seconds * 1e3);
  } else {
    std::snprintf(text, sizeof text, "%.4g s", seconds);
  }
  return text;
}

// Axes in mm through the run's calibration; in px where it had no scale.
dic::PanelAxes image_axes(const dic::PhysicalParams& physical, bool scale_bar) {
  dic::PanelAxes axes;
  axes.origin_x = physical.origin_x;
  axes.origin_y = physical.origin_y;
  axes.y_up = physical.y_up;
  axes.scale_bar = scale_bar;
  if (physical.scale_known) {
    axes.units_per_px = physical.metres_per_px * 1e3;
    axes.unit = "mm";
  }
  return axes;
}

// The kind of a grainflow result ("sph", "compare", ...), or "" for anything else (which
// goes the DIC way, whose reader names what it is instead).
std::string result_kind(const fs::path& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error))
    return "";
  try {
    const h5::File file = h5::open_grainflow_file(path, "");
    return h5::read_string_attribute(file.id(), "grainflow_kind");
  } catch (const Error&) {
    return "";
  }
}

std::string join(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& name : names)
    list += (list.empty() ? "" : ", ") + name;
  return list;
}

// The one picture a snapshot or a line plot is drawn into: output.file, of a picture
// format; every stage or a video is refused (`what`: what the input is drawn as).
fs::path single_picture(const config::Config& c, const fs::path& input, const std::string& what) {
  if (c.boolean("plot.all") || c.has("output.video"))
    c.fail(c.has("output.video") ? "output.video" : "plot.all", input.string() + what);
  if (!c.has("output.file"))
    c.fail("output.file", "nothing to write: give -o FILE.png");
  const fs::path output = c.string("output.file");
  check_picture_extension(c, output.string());
  return output;
}

// One snapshot of an SPH result: discs coloured by the quantity, the walls, axes in mm.
void run_snapshot_plot(const config::Config& c, const fs::path& input) {
  const std::string quantity = c.string("plot.quantity");
  const fs::path output =
      single_picture(c, input, " is an SPH result: plot draws one snapshot of it (--snapshot N)");
  const std::optional<compare::PlaneSection> section =
      c.has("sph.section") ? std::optional(compare::parse_section(c.string("sph.section")))
                           : std::nullopt;
  const std::size_t count = compare::snapshot_count(input);
  if (count == 0)
    throw InputError(input.string() + ": holds no snapshot");
  std::size_t index = count - 1;
  if (c.has("plot.snapshot")) {
    index = static_cast<std::size_t>(c.integer("plot.snapshot"));
    if (index >= count) {
      c.fail("plot.snapshot", "snapshot " + std::to_string(index) +
                                  " does not exist: " + input.string() + " holds snapshots 0 to " +
                                  std::to_string(count - 1));
    }
  }
  const compare::SnapshotField field =
      compare::read_snapshot_field(input, index, quantity, section);
  const compare::SnapshotView view =
      compare::fit_view(field, static_cast<int>(c.integer("plot.size")));

  const std::string map_name = c.string("plot.colormap");
  dic::ColourScale scale;
  scale.map = map_name != "auto"                            ? dic::colormap_from_name(map_name)
              : compare::snapshot_quantity_signed(quantity) ? dic::Colormap::diverging
                                                            : dic::Colormap::viridis;
  if (c.has("plot.limits")) {
    const auto& limits = c.reals("plot.limits");
    if (!(limits[1] > limits[0]))
      c.fail("plot.limits", "needs lo < hi");
    scale.lower = limits[0];
    scale.upper = limits[1];
  } else {
    std::tie(scale.lower, scale.upper) = dic::automatic_limits(
        field.values, std::vector<std::uint8_t>(field.values.size(), 1), scale.map);
  }

  dic::FigureParams figure;
  figure.label = field.label;
  figure.units = field.units;
  if (c.boolean("plot.axes")) {
    figure.axes = compare::snapshot_axes(view);
    figure.axes->scale_bar = c.boolean("plot.scale_bar");
  }
  char time[48];
  std::snprintf(time, sizeof time, "%.4g ms", field.time * 1e3);
  figure.title = input.filename().string() + "  snapshot " + std::to_string(index) +
                 "  t = " + time + (section ? "  section " + c.string("sph.section") : "");

  RunFiles files(c);
  files.input("input.file", input);
  files.output("output.file", output);
  files.check();
  const OutputLock lock(output);
  log::info("plot: ", field.label, " of ", field.x.size(), " particles, snapshot ", index, " of ",
            input.string(), ", ", dic::colormap_name(scale.map), " from ", scale.lower, " to ",
            scale.upper, " ", field.units);
  if (dic::vector_format(output)) {
    dic::write_vector_figure(output, {compare::snapshot_vector_panel(field, view, scale)}, scale,
                             figure);
  } else {
    write_png(output, dic::compose_figure({compare::render_snapshot_panel(field, view, scale)},
                                          scale, figure));
  }
  std::cout << "wrote " << output.string() << "\n";
}

// One line plot (a CSV time series, a comparison's profile) to output.file: PNG, or SVG
// and PDF with the lines, legend and axes as vector paths.
void write_line_plot(const config::Config& c, const fs::path& input,
                     const compare::SeriesColumns& data, const std::string& title,
                     const std::string& y_name) {
  const fs::path output = single_picture(c, input, " is drawn as one line plot");
  const int longer = static_cast<int>(c.integer("plot.size"));
  const dic::LineView view = dic::fit_line_view(data.series, {longer, longer * 9 / 16});
  dic::FigureParams figure;
  figure.colour_bar = false;
  figure.axis_left = 80;
  figure.title = title;
  if (c.boolean("plot.axes"))
    figure.axes = dic::line_axes(view, data.x_name, data.x_unit, y_name, data.y_unit);
  RunFiles files(c);
  files.input("input.file", input);
  files.output("output.file", output);
  files.check();
  const OutputLock lock(output);
  const dic::ColourScale unused;
  if (dic::vector_format(output)) {
    dic::write_vector_figure(output, {dic::line_vector_panel(data.series, view)}, unused, figure);
  } else {
    write_png(output,
              dic::compose_figure({dic::render_line_panel(data.series, view)}, unused, figure));
  }
  std::cout << "wrote " << output.string() << "\n";
}

// Columns of a CSV time series (simulate's output.series) as lines over plot.x.
void run_series_plot(const config::Config& c, const fs::path& input) {
  const std::vector<std::string> columns =
      c.has("plot.series") ? c.strings("plot.series") : std::vector<std::string>{"kinetic_energy"};
  const compare::SeriesColumns data =
      compare::read_series_columns(input, c.string("plot.x"), columns);
  write_line_plot(c, input, data, input.filename().string(),
                  columns.size() == 1 ? data.series[0].name : "");
}

// A comparison's profile line at plot.stage: the measured and the simulated speed along it.
void run_profile_plot(const config::Config& c, const fs::path& input) {
  if (!c.has("plot.profile")) {
    c.fail("plot.profile", input.string() +
                               " is a comparison: plot draws one of its profile lines "
                               "(--profile NAME, e.g. line0)");
  }
  const std::string line = c.string("plot.profile");
  const auto stage = static_cast<std::size_t>(c.integer("plot.stage"));
  const compare::ProfileColumns data = compare::read_profile_series(input, line, stage);
  std::ostringstream title;
  title << input.filename().string() << "  " << line << ", stage " << stage << " of " << data.stages
        << ", t = " << data.time * 1e3 << " ms";
  write_line_plot(c, input, data.columns, title.str(), "speed");
}

void run_plot(const config::Config& c) {
  const fs::path input = c.string("input.file");
  if (lower_extension(input) == ".csv") {
    run_series_plot(c, input);
    return;
  }
  const std::string kind = result_kind(input);
  if (kind == "sph") {
    run_snapshot_plot(c, input);
    return;
  }
  if (kind == "compare") {
    run_profile_plot(c, input);
    return;
  }
  if (c.has("plot.profile"))
    c.fail("plot.profile",
           "is for comparisons (grainflow compare); " + input.string() + " is not one");
  const std::string quantity = c.string("plot.quantity");
  if (std::find(kQuantities.begin(), kQuantities.end(), quantity) == kQuantities.end()) {
    c.fail("plot.quantity",
           "'" + quantity + "' is no quantity of a DIC result (known: " + join(kQuantities) + ")");
  }
  for (const char* key : {"plot.snapshot", "sph.section"}) {
    if (c.has(key))
      c.fail(key, "is for SPH results; " + input.string() + " is not one");
  }
  const bool all = c.boolean("plot.all");
  const std::optional<std::string> output =
      c.has("output.file") ? std::optional(c.string("output.file")) : std::nullopt;
  const std::optional<std::string> video =
      c.has("output.video") ? std::optional(c.string("output.video")) : std::nullopt;
  if (!output && !video) {
    c.fail("output.file", "nothing to write: give -o FILE.png and/or --video FILE.mp4");
  }
  if (output && all && !is_printf_pattern(*output)) {
    c.fail("output.file",
           "with --all the output must be a printf pattern with one integer "
           "conversion, such as frames/stage_%04d.png");
  }
  if (output)
    check_picture_extension(c, *output);
  const std::string fourcc = video ? video_fourcc(c) : std::string();

  dic::PanelParams panel;
  panel.alpha = c.real("plot.alpha");
  panel.interpolation = c.string("plot.interpolation") == "bilinear" ? dic::Interpolation::bilinear
                                                                     : dic::Interpolation::cell;
  panel.arrows_every = static_cast<int>(c.integer("plot.arrows_every"));
  panel.arrow_scale = c.real("plot.arrow_scale");
  panel.stretch_percent = c.real("plot.stretch");
  dic::validate(panel);

  const std::string map_name = c.string("plot.colormap");
  const dic::Colormap map = map_name != "auto" ? dic::colormap_from_name(map_name)
                                               : (quantity == "speed" || uncertainty(quantity)
                                                      ? dic::Colormap::viridis
                                                      : dic::Colormap::diverging);

  const ResultReader result(input);
  const std::size_t count = result.stages();
  if (!result.complete()) {
    log::warn(input.string(), ": the run did not finish (or is still going); drawing its ", count,
              " finished stage", count == 1 ? "" : "s");
  }
  if (count == 0)
    throw InputError(input.string() + ": the result file holds no stage yet");
  // A video shows every stage; single pictures are of plot.stage unless plot.all.
  const auto chosen = static_cast<std::size_t>(c.integer("plot.stage"));
  const bool single = output && !all;
  if (single && chosen >= count) {
    c.fail("plot.stage", "stage " + std::to_string(chosen) + " does not exist: " + input.string() +
                             " holds stages 0 to " + std::to_string(count - 1));
  }
  std::vector<std::size_t> stages;
  if (all || video) {
    for (std::size_t k = 0; k < count; ++k)
      stages.push_back(k);
  } else {
    stages.push_back(chosen);
  }

  // One colour scale for every drawn stage, so that frames of a video compare.
  dic::ColourScale scale{map, 0, 1};
  if (c.has("plot.limits")) {
    const auto& limits = c.reals("plot.limits");
    if (!(limits[1] > limits[0]))
      c.fail("plot.limits", "needs lo < hi");
    scale.lower = limits[0];
    scale.upper = limits[1];
    if (dic::is_diverging(map) &&
        std::abs(limits[0] + limits[1]) > 1e-9 * (limits[1] - limits[0])) {
      log::warn("plot.limits ", limits[0], ", ", limits[1],
                " are not symmetric: white marks their middle, not zero");
    }
  } else {
    std::vector<double> values;
    std::vector<std::uint8_t> valid;
    for (std::size_t k : stages) {
      const Stage s = result.read(k, quantity);
      values.insert(values.end(), s.data.values.begin(), s.data.values.end());
      valid.insert(valid.end(), s.data.valid.begin(), s.data.valid.end());
    }
    std::tie(scale.lower, scale.upper) = dic::automatic_limits(values, valid, map);
  }

  dic::FigureParams figure;
  figure.label = quantity_label(quantity);
  figure.units = result.meta(quantity).units;
  if (c.boolean("plot.axes"))
    figure.axes = image_axes(result.physical(), c.boolean("plot.scale_bar"));
  SourceFrames frames(result, c.boolean("plot.require_images"));
  RunFiles files(c);
  files.input("input.file", input);
  for (const std::string& frame : frames.files())
    files.input("a source image of input.file", frame);
  if (output && all)
    files.output_series("a picture of output.file", *output, 0, static_cast<std::int64_t>(count));
  else if (output)
    files.output("output.file", *output);
  if (video)
    files.output("output.video", *video);
  files.check();
  const OutputLock lock(
      {output ? fs::path(*output) : fs::path(), video ? fs::path(*video) : fs::path()});
  std::unique_ptr<Video> writer;
  if (video) {
    writer = std::make_unique<Video>(*video, fourcc, c.real("output.video_fps"));
  }

  log::info("plot: ", quantity_label(quantity), " of ", stages.size(), " stage",
            stages.size() == 1 ? "" : "s", " of ", input.string(), ", ", dic::colormap_name(map),
            " from ", scale.lower, " to ", scale.upper, " ", figure.units);
  const bool vector = output && dic::vector_format(*output).has_value();
  std::optional<Progress> progress;
  if (stages.size() > 1)
    progress.emplace("plot", static_cast<std::int64_t>(stages.size()), "stages");
  fs::path last;
  for (std::size_t n = 0; n < stages.size(); ++n) {
    if (interrupt_requested()) {
      throw Interrupted("interrupted after " + std::to_string(n) + " stages");
    }
    const std::size_t k = stages[n];
    const Stage s = result.read(k, quantity);
    // A pair is drawn over its first frame (the facets' grid), a tracked stage over its
    // own frame (where the facets are now).
    const cv::Mat image = frames.frame(result.lagrangian() ? s.frame_b : s.frame_a);
    figure.title = input.filename().string() + "  stage " + std::to_string(k) + "  frames " +
                   std::to_string(s.frame_a) + "-" + std::to_string(s.frame_b) +
                   "  t = " + format_time(s.time, result.physical());
    cv::Mat picture;
    if (writer || !vector) {
      picture = dic::compose_figure(
          {dic::render_field_panel(image, s.data, scale, panel, result.extent())}, scale, figure);
    }
    if (output && (all || k == chosen)) {
      last = all ? stage_path(*output, k) : fs::path(*output);
      if (vector) {
        // The camera image under its colour map stays a picture; arrows, axes and the
        // colour bar are drawn as paths.
        dic::write_vector_figure(
            last, {dic::field_vector_panel(image, s.data, scale, panel, result.extent())}, scale,
            figure);
      } else {
        write_png(last, picture);
      }
    }
    if (writer)
      writer->write(picture);
    if (progress)
      progress->update(static_cast<std::int64_t>(n + 1));
  }
  if (writer)
    writer->commit();
  if (progress)
    progress->finish();
  if (output) {
    std::cout << "wrote " << (all ? std::to_string(stages.size()) + " pictures like " : "")
              << last.string() << "\n";
  }
  if (video)
    std::cout << "wrote " << *video << " (" << stages.size() << " frames)\n";
}

}  // namespace

Subcommand make_plot_command() {
  Subcommand command;
  command.name = "plot";
  command.summary =
      "Draw a DIC result (colour map, arrows, colour bar over the camera image) or an SPH "
      "snapshot";
  command.description =
      "Draws one stage (frame pair) of a `grainflow correlate` result over its first frame:\n"
      "a semi-transparent colour map of one quantity (invalid facets transparent), quiver\n"
      "arrows of the displacement and a colour bar with units. A Lagrangian result is drawn\n"
      "over each stage's own frame with every facet cell where the material carried it and\n"
      "deformed with it, the outlines of every n-th facet traced. --all writes every stage,\n"
      "--video one MP4/AVI of the whole series on one colour scale. Examples:\n"
      "  grainflow plot run.h5 --stage 12 --quantity speed -o stage12.png\n"
      "  grainflow plot run.h5 --all --quantity u -o frames/stage_%04d.png --video run.mp4\n"
      "  grainflow plot track.h5 --stage 30 --quantity E_xy -o strain30.png\n"
      "Axes in mm (px without a scale) and a scale bar: --plot.axes false, --plot.scale_bar\n"
      "false leave them out. An SPH result (grainflow simulate) is drawn as one snapshot's\n"
      "particles coloured by a per-particle quantity, with the walls:\n"
      "  grainflow plot sim.h5 --snapshot 4 --quantity p -o p4.png\n"
      "  grainflow plot sim3d.h5 --snapshot 2 --sph.section z=0.01,0.002 -o section.png\n"
      "A CSV time series (simulate's output.series) is drawn as lines over plot.x:\n"
      "  grainflow plot sim.csv --series runout,height -o shape.png";
  command.schema = plot_schema;
  command.positional_key = "input.file";
  command.add_shorthands = add_shorthands;
  command.run = run_plot;
  return command;
}

}  // namespace grainflow::tools
