#include "grainflow/compare/external_measurement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "ncorr_mat.h"
#include "pivlab_mat.h"
#include "text_table.h"

namespace fs = std::filesystem;

namespace grainflow::compare {
namespace {

// Pixels of the virtual camera per grid step, for mm or m coordinates.
constexpr double kPixelsPerStep = 8;

std::string unit_name(LengthUnit u) {
  switch (u) {
    case LengthUnit::px:
      return "px";
    case LengthUnit::mm:
      return "mm";
    case LengthUnit::m:
      return "m";
    case LengthUnit::unknown:
      break;
  }
  return "";
}

LengthUnit parse_length(const std::string& unit) {
  if (unit == "px" || unit == "pixel" || unit == "pixels")
    return LengthUnit::px;
  if (unit == "mm")
    return LengthUnit::mm;
  if (unit == "m")
    return LengthUnit::m;
  return LengthUnit::unknown;
}

// Metres per unit; px through the scale.
double metres_per(LengthUnit u, const ExternalMeasurementParams& params, const std::string& where) {
  switch (u) {
    case LengthUnit::mm:
      return 1e-3;
    case LengthUnit::m:
      return 1.0;
    case LengthUnit::px:
      if (!params.scale)
        throw ConfigError(where +
                          " is in px: give the object size of a pixel (--dic.scale, mm/px)");
      return *params.scale;
    case LengthUnit::unknown:
      break;
  }
  throw ConfigError(where + " names no unit: give --dic.units px|mm|m");
}

// A DICe solution file (DICe_solution_N.txt: SUBSET_ID, COORDINATE_X, COORDINATE_Y,
// DISPLACEMENT_X, DISPLACEMENT_Y, SIGMA, ...): pixels in image axes, the displacement
// from the reference image, SIGMA its predicted standard deviation [px], −1 where the
// point failed.
bool is_dice(const detail::Table& t) {
  return t.find({"subset_id"}) >= 0 && t.find({"coordinate_x"}) >= 0 &&
         t.find({"displacement_x"}) >= 0 && t.find({"sigma"}) >= 0;
}

// The columns of one file and how their values become image pixels and m/s.
struct Columns {
  int x = -1, y = -1, vx = -1, vy = -1, valid = -1, status = -1;
  int sigma_x = -1, sigma_y = -1;  // optional: the vectors' standard uncertainty
  bool dice = false;               // a negative sigma marks a failed point
  LengthUnit coordinates = LengthUnit::unknown;
  double to_metres_per_second = 1;  // vector value -> m/s
};

Columns find_columns(const detail::Table& t, const ExternalMeasurementParams& params) {
  const std::string file = t.path.string();
  Columns c;
  if (!params.columns.empty() && params.columns.size() != 4)
    throw ConfigError("dic.columns needs 4 names (x, y, vector x, vector y), not " +
                      std::to_string(params.columns.size()));
  const auto column = [&](std::size_t k, std::initializer_list<std::string_view> names) {
    if (params.columns.empty())
      return t.find(names);
    const std::string name = detail::lower(params.columns[k]);
    const int found = t.find({name});
    if (found < 0)
      throw InputError(file + ": no column '" + name + "' (dic.columns)");
    return found;
  };
  c.dice = is_dice(t);
  c.x = column(0, {"x", "coordinate_x"});
  c.y = column(1, {"y", "coordinate_y"});
  if (c.x < 0 || c.y < 0) {
    throw InputError(file + ": no '" + std::string(c.x < 0 ? "x" : "y") +
                     "' column (the header names: " +
                     [&] {
                       std::string names;
                       for (const auto& n : t.names)
                         names += (names.empty() ? "" : ", ") + n;
                       return names;
                     }() +
                     ")");
  }
  c.vx = column(2, {"vx"});
  c.vy = column(3, {"vy"});
  if (c.vx < 0 || c.vy < 0) {
    c.vx = t.find({"u", "displacement_x"});
    c.vy = t.find({"v", "displacement_y"});
  }
  if (c.vx < 0 || c.vy < 0) {
    throw InputError(file + ": no velocity columns (vx, vy) or displacement columns (u, v)");
  }
  c.valid = t.find({"valid", "isvalid", "is valid"});
  c.status = t.find({"status"});

  const auto unit_of = [&](int k) { return t.units[static_cast<std::size_t>(k)]; };
  const auto coordinate_unit = [&](int k) {
    if (!unit_of(k).empty())
      return unit_of(k);
    return c.dice && params.units == LengthUnit::unknown ? std::string("px")
                                                         : unit_name(params.units);
  };
  const std::string xu = coordinate_unit(c.x), yu = coordinate_unit(c.y);
  if (xu != yu)
    throw InputError(file + ": x is in '" + xu + "', y in '" + yu + "'");
  c.coordinates = parse_length(xu);
  if (c.coordinates == LengthUnit::unknown) {
    if (xu.empty())
      throw ConfigError(file + ": the header gives no unit for x and y: give --dic.units px|mm|m");
    throw InputError(file + ": x is in '" + xu + "', not px, mm or m");
  }

  const std::string& vx_name = t.names[static_cast<std::size_t>(c.vx)];
  const std::string& vy_name = t.names[static_cast<std::size_t>(c.vy)];
  if (unit_of(c.vx) != unit_of(c.vy)) {
    throw InputError(file + ": " + vx_name + " is in '" + unit_of(c.vx) + "', " + vy_name +
                     " in '" + unit_of(c.vy) + "'");
  }
  // sigma_<vector x>, sigma_<vector y>: in the vectors' unit (grainflow's pair CSV has
  // sigma_u [px] beside u [px], sigma_vx [m/s] beside vx [m/s]).
  c.sigma_x = t.find({"sigma_" + vx_name});
  c.sigma_y = t.find({"sigma_" + vy_name});
  if (c.dice && params.columns.empty())
    c.sigma_x = c.sigma_y = t.find({"sigma"});  // one for both components
  if ((c.sigma_x >= 0) != (c.sigma_y >= 0)) {
    throw InputError(file + ": sigma_" + (c.sigma_x >= 0 ? vx_name : vy_name) + " without sigma_" +
                     (c.sigma_x >= 0 ? vy_name : vx_name));
  }
  for (const int k : {c.sigma_x, c.sigma_y}) {
    if (k >= 0 && !unit_of(k).empty() && unit_of(k) != unit_of(c.vx)) {
      throw InputError(file + ": " + t.names[static_cast<std::size_t>(k)] + " is in '" +
                       unit_of(k) + "', the vectors in '" + unit_of(c.vx) + "'");
    }
  }
  std::string vu = unit_of(c.vx).empty() ? detail::lower(params.vector_units) : unit_of(c.vx);
  if (vu.empty() && c.dice)
    vu = "px";
  if (vu.empty()) {
    throw ConfigError(file + ": the header gives no unit for " + vx_name + ", " + vy_name +
                      ": give --dic.vector_units (m/s, mm/s, px/s; or m, mm, px for "
                      "displacements over one frame interval)");
  }
  const std::string where = file + ": column " + vx_name;
  const std::size_t slash = vu.find('/');
  const LengthUnit length = parse_length(vu.substr(0, slash));
  const std::string per = slash == std::string::npos ? "" : vu.substr(slash + 1);
  if (length == LengthUnit::unknown || (per != "" && per != "s" && per != "frame")) {
    throw InputError(where + " is in '" + vu +
                     "', not a velocity (m/s, mm/s, px/s) or a "
                     "displacement (m, mm, px, px/frame)");
  }
  c.to_metres_per_second = metres_per(length, params, where);
  if (per != "s") {
    if (!params.fps)
      throw ConfigError(where + " holds displacements: give the frame rate (--dic.fps)");
    c.to_metres_per_second *= *params.fps;
  }
  return c;
}

// Distinct values (within a tolerance) of a coordinate, ascending, and the check that
// they are evenly spaced.
std::vector<double> grid_axis(std::vector<double> v, const std::string& what) {
  std::sort(v.begin(), v.end());
  const double span = v.back() - v.front();
  const double tolerance = 1e-6 * (span > 0 ? span : 1.0);
  std::vector<double> axis;
  for (const double x : v) {
    if (axis.empty() || x - axis.back() > tolerance)
      axis.push_back(x);
  }
  if (axis.size() >= 2) {
    const double step = (axis.back() - axis.front()) / static_cast<double>(axis.size() - 1);
    for (std::size_t i = 1; i < axis.size(); ++i) {
      const double d = axis[i] - axis[i - 1];
      if (std::abs(d - step) > 1e-3 * step) {
        std::ostringstream m;
        m << what << " values are not evenly spaced (step " << d << " at " << axis[i - 1] << ", "
          << step << " on average): compare needs a regular grid";
        throw InputError(m.str());
      }
    }
  }
  return axis;
}

struct Grid {
  std::vector<double> file_x, file_y;  // the axis values in the file's unit, ascending
  double step = 0;                     // the smaller grid step, file unit
};

std::size_t axis_index(const std::vector<double>& axis, double v) {
  const double step =
      axis.size() > 1 ? (axis.back() - axis.front()) / static_cast<double>(axis.size() - 1) : 1.0;
  const double f = (v - axis.front()) / step;
  const double r = std::round(f);
  if (std::abs(f - r) > 1e-3 || r < 0 || r >= static_cast<double>(axis.size()))
    return std::numeric_limits<std::size_t>::max();
  return static_cast<std::size_t>(r);
}

// Metres per Ncorr unit, 0 for pixels; InputError for a unit that is not a length.
double ncorr_metres_per_unit(const std::string& units, const std::string& where) {
  const std::string u = detail::lower(units);
  if (u.empty() || u == "pixels" || u == "pixel" || u == "px")
    return 0;
  if (u == "m")
    return 1;
  if (u == "cm")
    return 1e-2;
  if (u == "mm")
    return 1e-3;
  if (u == "um" || u == "micron" || u == "microns")
    return 1e-6;
  if (u == "in" || u == "inch" || u == "inches")
    return 0.0254;
  throw InputError(where + ": dispinfo.units '" + units +
                   "' is not a length grainflow knows (pixels, m, cm, mm, um, in)");
}

// Ncorr's displacements from the reference image of points fixed in the reference image:
// a Lagrangian measurement (measurement.h). Stage j is the motion from image j to image
// j + 1 (image 0 the reference, with no displacement), at the points' mid-positions and
// the mid-time; a point is usable where it is in the region of interest at both images.
MeasurementSeries open_ncorr(const fs::path& path, const ExternalMeasurementParams& params) {
  const std::string file = path.string();
  const auto result = std::make_shared<const detail::NcorrResult>(detail::read_ncorr_mat(path));
  const std::size_t images = result->frames.size() + 1;  // with the reference
  if (params.y_up.value_or(false))
    throw ConfigError(file + ": Ncorr's displacements are in image axes (y down), not " +
                      "--dic.y_axis up");
  if (params.mat_fields != "filtered")
    throw ConfigError("dic.mat_fields is for PIVlab's MAT files; " + file + " is Ncorr's");
  const double unit = ncorr_metres_per_unit(result->units, file);
  double scale = unit * result->pixtounits;
  if (unit > 0 && params.scale)
    throw ConfigError(file + ": the file gives its scale (" + std::to_string(result->pixtounits) +
                      " " + result->units + " per pixel); --dic.scale is for pixel data");
  if (unit == 0) {
    if (!params.scale)
      throw ConfigError(file + ": the displacements are in pixels: give the object size of a " +
                        "pixel (--dic.scale, mm/px)");
    scale = *params.scale;
  }
  // The images' times: the reference's first.
  std::vector<double> times;
  if (!params.times.empty()) {
    if (params.times.size() != images)
      throw ConfigError("dic.times holds " + std::to_string(params.times.size()) + " times; " +
                        file + " needs " + std::to_string(images) +
                        " (the reference image's, then one per current image)");
    times = params.times;
  } else if (params.interval) {
    for (std::size_t k = 0; k < images; ++k)
      times.push_back(params.start_time + static_cast<double>(k) * *params.interval);
  } else {
    throw ConfigError(file + ": give the images' times (--dic.times, the reference image's " +
                      "first, or --dic.interval and --dic.start_time, the reference's time)");
  }
  for (std::size_t k = 1; k < times.size(); ++k) {
    if (!(times[k] > times[k - 1]))
      throw ConfigError("dic.times: the image times must increase (" +
                        std::to_string(times[k - 1]) + " then " + std::to_string(times[k]) + ")");
  }
  if (!result->roi_read)
    log::warn(file,
              ": no roi_ref_formatted mask could be read; points whose displacement is "
              "exactly 0 are taken as outside the region of interest");

  MeasurementSeries m;
  m.name = file;
  const double step = result->spacing + 1.0;
  for (int c = 0; c < result->cols; ++c)
    m.layout.centre_x.push_back(c * step);
  for (int r = 0; r < result->rows; ++r)
    m.layout.centre_y.push_back(r * step);
  const double window = params.window.value_or(result->radius > 0 ? 2 * result->radius + 1 : step);
  if (!(window > 0))
    throw ConfigError("dic.window must be positive");
  m.layout.facet_width = m.layout.facet_height = std::max(1, static_cast<int>(std::lround(window)));
  m.integration_k = 1;
  m.physical.fps_known = m.physical.scale_known = true;
  m.physical.metres_per_px = scale;
  m.physical.origin_x = m.physical.origin_y = 0;
  m.physical.y_up = true;
  m.moving = true;
  for (std::size_t j = 0; j + 1 < images; ++j) {
    m.times.push_back(0.5 * (times[j] + times[j + 1]));
    m.file_stages.push_back(static_cast<std::int64_t>(j + 1));
  }
  const std::size_t n = static_cast<std::size_t>(result->rows) * result->cols;
  m.load = [result, times, scale, n, cols = result->cols, step](std::size_t j) {
    const detail::NcorrFrame& now = result->frames.at(j);
    const detail::NcorrFrame* before = j > 0 ? &result->frames[j - 1] : nullptr;
    const double to_velocity = scale / (times[j + 1] - times[j]);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    MeasuredStage stage;
    stage.vx.assign(n, 0.0);
    stage.vy.assign(n, 0.0);
    stage.usable.assign(n, 0);
    stage.facets.x.assign(n, nan);
    stage.facets.y.assign(n, nan);
    for (std::size_t i = 0; i < n; ++i) {
      if (!now.inside[i] || (before && !before->inside[i]))
        continue;
      const double u0 = before ? before->u[i] : 0.0, v0 = before ? before->v[i] : 0.0;
      stage.usable[i] = 1;
      stage.vx[i] = (now.u[i] - u0) * to_velocity;
      stage.vy[i] = (now.v[i] - v0) * to_velocity;
      stage.facets.x[i] =
          static_cast<double>(i % static_cast<std::size_t>(cols)) * step + 0.5 * (u0 + now.u[i]);
      stage.facets.y[i] =
          static_cast<double>(i / static_cast<std::size_t>(cols)) * step + 0.5 * (v0 + now.v[i]);
    }
    return stage;
  };
  return m;
}

}  // namespace

MeasurementSeries open_external_measurement(const std::string& pattern,
                                            const ExternalMeasurementParams& params) {
  const std::vector<fs::path> files = detail::expand_file_series(pattern);
  if (detail::is_mat_file(files[0]) && detail::is_ncorr_mat(files[0])) {
    if (files.size() > 1)
      throw InputError(pattern + ": names " + std::to_string(files.size()) +
                       " files; an Ncorr analysis is one MAT file (" + files[0].string() + ")");
    return open_ncorr(files[0], params);
  }
  // The stages' tables: a text file of one table each, read when its stage is loaded; or
  // files that hold several stages (MAT files, every frame; Tecplot files of several zones,
  // every zone), all read here (a MAT file is read whole, as MATLAB reads it).
  const bool mat = detail::is_mat_file(files[0]);
  if (!mat && !params.mat_fields.empty() && params.mat_fields != "filtered")
    throw ConfigError("dic.mat_fields is for MAT files; " + files[0].string() + " is not one");
  const auto tables_of = [&](const fs::path& f) {
    if (detail::is_mat_file(f) != mat) {
      throw InputError(pattern + ": '" + f.string() + "' and '" + files[0].string() +
                       "' are not files of one kind");
    }
    return mat ? detail::read_pivlab_mat(f, params.mat_fields) : detail::read_tables(f);
  };
  std::shared_ptr<const std::vector<detail::Table>> held;
  std::vector<detail::Table> first_tables = tables_of(files[0]);
  if (mat || first_tables.size() > 1) {
    auto all = std::make_shared<std::vector<detail::Table>>(std::move(first_tables));
    for (std::size_t k = 1; k < files.size(); ++k) {
      for (detail::Table& t : tables_of(files[k]))
        all->push_back(std::move(t));
    }
    held = std::move(all);
  }
  const std::size_t stages = held ? held->size() : files.size();
  const auto read_stage = [files, held](std::size_t k) {
    return held ? held->at(k) : detail::read_table(files.at(k));
  };
  // The grid from the first stage; every other must hold points of the same grid.
  const detail::Table first = held ? held->front() : std::move(first_tables.front());
  if (!params.y_up && !is_dice(first))
    throw ConfigError(pattern +
                      ": declare the direction of the file's y axis (--dic.y_axis up|down)");
  const bool y_up = params.y_up.value_or(false);  // DICe: image axes, y down

  MeasurementSeries m;
  m.name = files.size() == 1 ? files[0].string() : pattern;
  if (!params.times.empty()) {
    if (params.times.size() != stages) {
      throw ConfigError("dic.times holds " + std::to_string(params.times.size()) +
                        " times for the " + std::to_string(stages) +
                        (mat    ? " frames"
                         : held ? " zones"
                                : " files") +
                        " of '" + pattern + "'");
    }
    m.times = params.times;
  } else if (params.interval) {
    for (std::size_t k = 0; k < stages; ++k)
      m.times.push_back(params.start_time + static_cast<double>(k) * *params.interval);
  } else if (held && std::all_of(held->begin(), held->end(),
                                 [](const detail::Table& t) { return t.time.has_value(); })) {
    // Tecplot zones with their SOLUTIONTIME (grainflow's export writes the stage time), in
    // seconds unless the file counts in frames (vectors per frame: a run without a frame
    // rate, whose times are frame numbers).
    const auto& units = held->front().units;
    if (std::any_of(units.begin(), units.end(), [](const std::string& u) {
          return u.size() >= 6 && u.compare(u.size() - 6, 6, "/frame") == 0;
        })) {
      throw ConfigError(pattern +
                        ": the zones' SOLUTIONTIME counts frames (the vectors are per frame): "
                        "give the stage times (--dic.times, or --dic.interval and "
                        "--dic.start_time)");
    }
    for (const detail::Table& t : *held)
      m.times.push_back(*t.time);
  } else {
    throw ConfigError(pattern +
                      ": give the stage times (--dic.times t0,t1,.. one per file, or "
                      "--dic.interval and --dic.start_time)");
  }
  for (std::size_t k = 1; k < m.times.size(); ++k) {
    if (!(m.times[k] > m.times[k - 1]))
      throw ConfigError("dic.times: the stage times must increase (" +
                        std::to_string(m.times[k - 1]) + " then " + std::to_string(m.times[k]) +
                        ")");
  }

  const std::string first_name = first.path.string();
  if (first.rows() == 0)
    throw InputError(first_name + ": holds no data row");
  const Columns columns = find_columns(first, params);
  Grid grid;
  grid.file_x = grid_axis(first.columns[columns.x], first_name + ": x");
  grid.file_y = grid_axis(first.columns[columns.y], first_name + ": y");
  const auto step_of = [](const std::vector<double>& a) {
    return a.size() > 1 ? (a.back() - a.front()) / static_cast<double>(a.size() - 1) : 0.0;
  };
  const double sx = step_of(grid.file_x), sy = step_of(grid.file_y);
  grid.step = sx > 0 && sy > 0 ? std::min(sx, sy) : std::max(sx, sy);
  if (!(grid.step > 0))
    throw InputError(first_name + ": the points do not span a grid (one point)");

  // File coordinates -> image pixels: p = (X - x0) / s + margin, rows down.
  const bool px = columns.coordinates == LengthUnit::px;
  const double s = px ? 1.0 : grid.step / kPixelsPerStep;  // file unit per pixel
  const double window_file = params.window.value_or(grid.step);
  if (!(window_file > 0))
    throw ConfigError("dic.window must be positive");
  const int window_px = std::max(1, static_cast<int>(std::lround(window_file / s)));
  const double margin = px ? 0.0 : 0.5 * window_px + 1.0;
  const double x0 = px ? 0.0 : grid.file_x.front();
  const double y0 = px ? 0.0 : (y_up ? grid.file_y.back() : grid.file_y.front());
  const auto to_px_x = [=](double X) { return (X - x0) / s + margin; };
  const auto to_px_y = [=](double Y) { return (y_up ? y0 - Y : Y - y0) / s + margin; };
  for (const double X : grid.file_x)
    m.layout.centre_x.push_back(to_px_x(X));
  // Image rows run down: with y up the largest y is the first row.
  std::vector<double> rows = grid.file_y;
  if (y_up)
    std::reverse(rows.begin(), rows.end());
  for (const double Y : rows)
    m.layout.centre_y.push_back(to_px_y(Y));
  m.layout.facet_width = m.layout.facet_height = window_px;
  m.integration_k = 1;
  m.physical.fps_known = m.physical.scale_known = true;
  if (px) {
    // Pixel data carry no physical origin: the simulation origin at pixel (0, 0), y up,
    // unless the alignment says otherwise.
    m.physical.metres_per_px = params.scale.value_or(0.0);
    m.physical.origin_x = m.physical.origin_y = 0;
    m.physical.y_up = true;
  } else {
    const double metres = columns.coordinates == LengthUnit::mm ? 1e-3 : 1.0;
    m.physical.metres_per_px = s * metres;
    m.physical.origin_x = to_px_x(0.0);
    m.physical.origin_y = to_px_y(0.0);
    m.physical.y_up = y_up;
  }

  const std::size_t nx = grid.file_x.size(), ny = grid.file_y.size();
  auto shared_grid = std::make_shared<const Grid>(grid);
  m.load = [read_stage, first_name, params, shared_grid, nx, ny, y_up](std::size_t k) {
    const detail::Table t = read_stage(k);
    const Columns c = find_columns(t, params);
    const Grid& g = *shared_grid;
    MeasuredStage stage;
    stage.vx.assign(nx * ny, 0.0);
    stage.vy.assign(nx * ny, 0.0);
    stage.usable.assign(nx * ny, 0);
    const bool sigma = c.sigma_x >= 0;
    if (sigma) {
      stage.sigma_vx.assign(nx * ny, std::numeric_limits<double>::quiet_NaN());
      stage.sigma_vy.assign(nx * ny, std::numeric_limits<double>::quiet_NaN());
    }
    std::vector<std::uint8_t> seen(nx * ny, 0);
    for (std::size_t r = 0; r < t.rows(); ++r) {
      const double X = t.columns[c.x][r], Y = t.columns[c.y][r];
      const std::size_t ix = axis_index(g.file_x, X), iy_file = axis_index(g.file_y, Y);
      if (ix >= nx || iy_file >= ny) {
        std::ostringstream message;
        message << t.path.string() << ": point (" << X << ", " << Y << ") of row " << r + 1
                << " is not on the grid of " << first_name;
        throw InputError(message.str());
      }
      const std::size_t iy = y_up ? ny - 1 - iy_file : iy_file;
      const std::size_t i = iy * nx + ix;
      if (seen[i]) {
        std::ostringstream message;
        message << t.path.string() << ": point (" << X << ", " << Y << ") appears twice";
        throw InputError(message.str());
      }
      seen[i] = 1;
      const double vx = t.columns[c.vx][r] * c.to_metres_per_second;
      const double vy = t.columns[c.vy][r] * c.to_metres_per_second * (y_up ? -1.0 : 1.0);
      bool usable = std::isfinite(vx) && std::isfinite(vy);
      if (c.valid >= 0)
        usable = usable && t.columns[c.valid][r] != 0;
      if (c.status >= 0) {
        const double code = t.columns[c.status][r];
        usable = usable && (code == 0 || code == 5 || code == 7);  // valid, replaced, recovered
      }
      if (c.dice && c.sigma_x >= 0)
        usable = usable && t.columns[c.sigma_x][r] >= 0;
      if (usable) {
        stage.usable[i] = 1;
        stage.vx[i] = vx;
        stage.vy[i] = vy;
        if (sigma) {
          stage.sigma_vx[i] = std::abs(t.columns[c.sigma_x][r] * c.to_metres_per_second);
          stage.sigma_vy[i] = std::abs(t.columns[c.sigma_y][r] * c.to_metres_per_second);
        }
      }
    }
    return stage;
  };
  return m;
}

}  // namespace grainflow::compare
