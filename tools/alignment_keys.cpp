#include "alignment_keys.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "grainflow/common/error.h"
#include "grainflow/common/log.h"

namespace grainflow::tools {

using config::Kind;

void add_alignment_keys(config::Schema& s) {
  auto& scale = s.optional(
      "align.scale", Kind::real,
      "Object size of one pixel, along both axes (default: the DIC run's camera.scale)", "mm/px");
  scale.min = 0;
  scale.min_exclusive = true;
  for (const char* axis : {"x", "y"}) {
    auto& one = s.optional(std::string("align.scale_") + axis, Kind::real,
                           std::string("Object size of one pixel along the simulation's ") + axis +
                               " axis (default: align.scale)",
                           "mm/px");
    one.min = 0;
    one.min_exclusive = true;
  }
  auto& origin = s.optional("align.origin", Kind::real_list,
                            "Pixel (x, y) of the simulation origin (default: the DIC run's "
                            "camera.origin)",
                            "px");
  origin.list_size = 2;
  s.optional("align.points", Kind::real_list,
             "Control points x, y [px], X, Y [m] of the simulation, four numbers each, at least "
             "three points: the mapping (align.model) fitted to them instead of align.scale, "
             "align.scale_x, align.scale_y, align.origin, align.rotation");
  s.choice("align.model", "similarity", {"similarity", "affine"},
           "Mapping fitted to align.points: similarity (one scale, rotation, y direction) or "
           "affine (two scales, rotation, shear; three points not on a line)");
  s.choice("align.y_axis", "auto", {"auto", "up", "down"},
           "Direction of the simulation's y in the image (auto: the DIC run's camera.y_axis)");
  s.real("align.rotation", 0.0, "Simulation axes rotated on screen, counter-clockwise", "deg");
  s.real("align.time_offset", 0.0, "Simulation time at DIC stage time 0", "s").cli_alias =
      "--time-offset";
  auto& rate = s.real("align.time_rate", 1.0,
                      "Simulation seconds per DIC stage second: t_sim = align.time_offset + "
                      "align.time_rate * t_stage");
  rate.min = 0;
  rate.min_exclusive = true;
}

namespace {

// To the digits a calibration carries (a rotation of −1e-14 deg prints as 0).
double shown(double value, double unit) {
  return std::abs(value) < 0.5 * unit ? 0.0 : value;
}

compare::Registration registration_from_keys(const config::Config& c, const std::string& y_axis) {
  const auto set = [&](const char* key) {
    const config::Origin& o = c.origin(key);
    return o.command_line || !o.file.empty();
  };
  for (const char* key :
       {"align.scale", "align.scale_x", "align.scale_y", "align.origin", "align.rotation"}) {
    if (set(key))
      c.fail(key, std::string(key) + " and align.points: give one of the two");
  }
  const auto& v = c.reals("align.points");
  if (v.size() % 4 != 0)
    c.fail("align.points",
           "needs four numbers per point (x, y [px], X, Y [m]), not " + std::to_string(v.size()));
  std::vector<compare::ControlPoint> points;
  for (std::size_t k = 0; k + 3 < v.size(); k += 4)
    points.push_back({v[k], v[k + 1], v[k + 2], v[k + 3]});
  const std::optional<bool> up =
      y_axis == "auto" ? std::nullopt : std::optional<bool>(y_axis == "up");
  const std::string model_name = c.string("align.model");
  const auto model = model_name == "affine" ? compare::RegistrationModel::affine
                                            : compare::RegistrationModel::similarity;
  compare::Registration reg;
  try {
    reg = compare::register_control_points(points, up, model);
  } catch (const InputError& error) {
    throw InputError("align.points (align.model " + model_name + "): " + error.what());
  }
  const compare::Alignment& a = reg.alignment;
  char line[320];
  if (model == compare::RegistrationModel::affine) {
    std::snprintf(line, sizeof line,
                  "%zu control points (affine): x %.5g mm/px, y %.5g mm/px, shear %.4f, origin "
                  "(%.2f, %.2f) px, rotation %.3f deg, y %s; residual RMS %.3f px, largest %.3f px",
                  points.size(), a.scale_x * 1e3, a.scale_y * 1e3, shown(a.shear, 1e-4),
                  shown(a.origin_x, 0.01), shown(a.origin_y, 0.01), shown(a.rotation_deg, 1e-3),
                  a.y_up ? "up" : "down", reg.rms_residual, reg.max_residual);
  } else {
    std::snprintf(line, sizeof line,
                  "%zu control points: %.5g mm/px, origin (%.2f, %.2f) px, rotation %.3f deg, "
                  "y %s; residual RMS %.3f px, largest %.3f px",
                  points.size(), a.scale_x * 1e3, shown(a.origin_x, 0.01), shown(a.origin_y, 0.01),
                  shown(a.rotation_deg, 1e-3), a.y_up ? "up" : "down", reg.rms_residual,
                  reg.max_residual);
  }
  log::info("alignment from ", line);
  return reg;
}

}  // namespace

compare::Alignment alignment_from_keys(const config::Config& c, compare::MeasurementSeries& dic) {
  compare::Alignment a;
  const auto& physical = dic.physical;
  const std::string y_axis = c.string("align.y_axis");
  if (c.has("align.points")) {
    a = registration_from_keys(c, y_axis).alignment;
  } else {
    const bool both_axes = c.has("align.scale_x") && c.has("align.scale_y");
    if (!both_axes && !c.has("align.scale") && !(physical.metres_per_px > 0)) {
      throw ConfigError(dic.name +
                        ": px coordinates and no pixel size: give --dic.scale or "
                        "--align.scale (mm/px)");
    }
    compare::set_scale(
        a, c.has("align.scale") ? c.real("align.scale") * 1e-3 : physical.metres_per_px);
    if (c.has("align.scale_x"))
      a.scale_x = c.real("align.scale_x") * 1e-3;
    if (c.has("align.scale_y"))
      a.scale_y = c.real("align.scale_y") * 1e-3;
    a.origin_x = c.has("align.origin") ? c.reals("align.origin")[0] : physical.origin_x;
    a.origin_y = c.has("align.origin") ? c.reals("align.origin")[1] : physical.origin_y;
    a.y_up = y_axis == "auto" ? physical.y_up : y_axis == "up";
    a.rotation_deg = c.real("align.rotation");
  }
  // px vector files without dic.scale: the alignment's (mean) scale is also their
  // calibration (the comparison's XDMF geometry).
  if (!(dic.physical.metres_per_px > 0))
    dic.physical.metres_per_px = compare::mean_scale(a);
  a.time_offset = c.real("align.time_offset");
  a.time_rate = c.real("align.time_rate");
  return a;
}

void add_grid_keys(config::Schema& s) {
  auto& h = s.optional("resample.smoothing_length", Kind::real,
                       "Kernel h of the resampling (default: the run's h)", "m");
  h.min = 0;
  h.min_exclusive = true;
  s.choice("resample.method", "mls", {"mls", "shepard"},
           "Particles onto the DIC grid: moving least squares (exact for linear fields, at "
           "free surfaces too) or the Shepard sum");
  auto& support =
      s.real("resample.min_support", 0.5, "Kernel sum below which a point has too little material");
  support.min = 0;
  support.min_exclusive = true;
  support.max = 1;
  auto& step =
      s.integer("filter.sample_step", 1, "Facet-window average: sample every n-th pixel", "px");
  step.min = 1;
  step.max = 64;
  auto& fraction =
      s.real("filter.min_fraction", 0.5, "Share of a facet window that must be material");
  fraction.min = 0;
  fraction.min_exclusive = true;
  fraction.max = 1;
  s.optional("region.mask", Kind::string,
             "Image whose non-zero pixels are the region compared (the DIC grid's pixels): "
             "facets centred elsewhere count for neither side");
}

void grid_params_from_keys(const config::Config& c, const compare::MeasurementSeries& dic,
                           double default_h, compare::ComparisonParams& p) {
  p.resample.smoothing_length =
      c.has("resample.smoothing_length") ? c.real("resample.smoothing_length") : default_h;
  p.resample.min_support = c.real("resample.min_support");
  p.resample.method = c.string("resample.method") == "shepard" ? compare::ResampleMethod::shepard
                                                               : compare::ResampleMethod::mls;
  p.filter.sample_step = static_cast<int>(c.integer("filter.sample_step"));
  p.filter.min_covered_fraction = c.real("filter.min_fraction");
  if (c.has("region.mask"))
    p.region = compare::region_from_mask(c.string("region.mask"), dic.layout);
}

void add_named_region_keys(config::Schema& s) {
  s.optional("region.masks", Kind::string_list,
             "Named regions with metrics of their own, name=mask.png each: the mask's non-zero "
             "pixels (the DIC grid's pixels)");
  s.optional("region.boxes", Kind::string_list,
             "Named rectangles with metrics of their own, name=x0,y0,x1,y1 each, in the "
             "simulation's axes",
             "m");
}

namespace {

// "name=rest": the name checked (ConfigError naming the key and the entry).
std::pair<std::string, std::string> named_entry(const config::Config& c, const char* key,
                                                const std::string& entry,
                                                std::vector<std::string>& names) {
  const auto eq = entry.find('=');
  if (eq == std::string::npos || eq == 0)
    c.fail(key, "'" + entry + "': expected name=" +
                    (std::string(key) == "region.boxes" ? "x0,y0,x1,y1" : "mask.png"));
  const std::string name = entry.substr(0, eq);
  for (const char ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-')
      c.fail(key, "'" + entry + "': a region name is letters, digits, '_' and '-'");
  }
  if (std::find(names.begin(), names.end(), name) != names.end())
    c.fail(key, "'" + entry + "': region '" + name + "' is given twice");
  names.push_back(name);
  return {name, entry.substr(eq + 1)};
}

}  // namespace

void named_regions_from_keys(const config::Config& c, const compare::MeasurementSeries& dic,
                             compare::ComparisonParams& p) {
  std::vector<std::string> names;
  if (c.has("region.masks")) {
    for (const std::string& entry : c.strings("region.masks")) {
      const auto [name, file] = named_entry(c, "region.masks", entry, names);
      p.regions.push_back({name, compare::region_from_mask(file, dic.layout)});
    }
  }
  if (!c.has("region.boxes"))
    return;
  // On the command line the box's commas split it into list entries: an entry with '='
  // starts a box, the three after it complete it.
  std::vector<std::string> tokens;
  for (const std::string& entry : c.strings("region.boxes")) {
    std::size_t start = 0;
    while (start <= entry.size()) {
      const std::size_t comma = std::min(entry.find(',', start), entry.size());
      tokens.push_back(entry.substr(start, comma - start));
      start = comma + 1;
    }
  }
  for (std::size_t k = 0; k < tokens.size();) {
    std::string text = tokens[k];
    std::size_t end = k + 1;
    while (end < tokens.size() && tokens[end].find('=') == std::string::npos)
      text += "," + tokens[end++];
    const auto [name, numbers] = named_entry(c, "region.boxes", text, names);
    std::vector<double> v;
    std::size_t start = 0;
    bool ok = true;
    while (ok && start <= numbers.size()) {
      const std::size_t comma = std::min(numbers.find(',', start), numbers.size());
      const std::string number = numbers.substr(start, comma - start);
      char* stop = nullptr;
      const double value = std::strtod(number.c_str(), &stop);
      ok = !number.empty() && stop == number.c_str() + number.size() && std::isfinite(value);
      v.push_back(value);
      start = comma + 1;
    }
    if (!ok || v.size() != 4)
      c.fail("region.boxes", "'" + text + "': expected name=x0,y0,x1,y1 (four numbers, m)");
    if (!(v[2] > v[0]) || !(v[3] > v[1]))
      c.fail("region.boxes", "'" + text + "': needs x0 < x1 and y0 < y1");
    auto points = compare::region_from_box(p.alignment, dic.layout, v[0], v[1], v[2], v[3]);
    if (std::find(points.begin(), points.end(), 1) == points.end())
      c.fail("region.boxes", "'" + text + "': no grid point lies in it");
    p.regions.push_back({name, std::move(points)});
    k = end;
  }
}

}  // namespace grainflow::tools
