#include "grainflow/compare/snapshot_plot.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "grainflow/common/config.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

namespace grainflow::compare {

namespace {

struct QuantityInfo {
  const char* name;
  const char* units;
  bool is_signed;
};

constexpr QuantityInfo kQuantities[] = {
    {"speed", "m/s", false},      {"vx", "m/s", true},   {"vy", "m/s", true},
    {"vz", "m/s", true},          {"p", "Pa", false},    {"q", "Pa", false},
    {"sxx", "Pa", false},         {"syy", "Pa", false},  {"sxy", "Pa", true},
    {"szz", "Pa", false},         {"sxz", "Pa", true},   {"syz", "Pa", true},
    {"density", "kg/m^3", false}, {"eps_p", "-", false}, {"volumetric_strain", "-", false},
    {"material", "-", false},
};

const QuantityInfo& quantity_info(const std::string& quantity) {
  for (const auto& q : kQuantities) {
    if (quantity == q.name)
      return q;
  }
  std::string known;
  for (const auto& q : kQuantities)
    known += (known.empty() ? "" : ", ") + std::string(q.name);
  throw ConfigError("plot.quantity: '" + quantity +
                    "' is no quantity of an SPH snapshot (known: " + known + ")");
}

bool three_d_only(const std::string& quantity) {
  return quantity == "vz" || quantity == "sxz" || quantity == "syz";
}

// The quantity per particle; the 3-D components where the run has them.
std::vector<double> particle_values(const sph::Particles& p, const std::string& quantity) {
  const std::size_t n = p.size();
  const bool d3 = p.dim == 3;
  std::vector<double> v(n);
  const auto at = [](const std::vector<double>& a, std::size_t i) {
    return a.empty() ? 0.0 : a[i];
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (quantity == "speed") {
      v[i] = std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + (d3 ? p.vz[i] * p.vz[i] : 0.0));
    } else if (quantity == "p" || quantity == "q") {
      const double mean = (p.sxx[i] + p.syy[i] + p.szz[i]) / 3.0;
      if (quantity == "p") {
        v[i] = -mean;
      } else {
        const double dx = p.sxx[i] - mean, dy = p.syy[i] - mean, dz = p.szz[i] - mean;
        const double xz = d3 ? at(p.sxz, i) : 0.0, yz = d3 ? at(p.syz, i) : 0.0;
        const double j2 =
            0.5 * (dx * dx + dy * dy + dz * dz) + p.sxy[i] * p.sxy[i] + xz * xz + yz * yz;
        v[i] = std::sqrt(3.0 * j2);
      }
    } else if (quantity == "material") {
      v[i] = p.material[i];
    } else {
      const std::vector<double>* a = quantity == "vx"                  ? &p.vx
                                     : quantity == "vy"                ? &p.vy
                                     : quantity == "vz"                ? &p.vz
                                     : quantity == "sxx"               ? &p.sxx
                                     : quantity == "syy"               ? &p.syy
                                     : quantity == "sxy"               ? &p.sxy
                                     : quantity == "szz"               ? &p.szz
                                     : quantity == "sxz"               ? &p.sxz
                                     : quantity == "syz"               ? &p.syz
                                     : quantity == "density"           ? &p.density
                                     : quantity == "eps_p"             ? &p.plastic_strain
                                     : quantity == "volumetric_strain" ? &p.volumetric_strain
                                                                       : nullptr;
      v[i] = a ? at(*a, i) : std::nan("");
    }
  }
  return v;
}

}  // namespace

std::vector<std::string> snapshot_quantities() {
  std::vector<std::string> names;
  for (const auto& q : kQuantities)
    names.emplace_back(q.name);
  return names;
}

bool snapshot_quantity_signed(const std::string& quantity) {
  return quantity_info(quantity).is_signed;
}

std::size_t snapshot_count(const std::filesystem::path& path) {
  h5::File file = h5::open_grainflow_file(path, "sph", nullptr, sph::kResultFormatVersion);
  if (!h5::exists(file.id(), "/snapshots/time"))
    return 0;
  return h5::read_dataset<double>(file.id(), "/snapshots/time").data.size();
}

SnapshotField read_snapshot_field(const std::filesystem::path& path, std::size_t index,
                                  const std::string& quantity,
                                  std::optional<PlaneSection> section) {
  const QuantityInfo& info = quantity_info(quantity);
  SnapshotField field;
  field.label = quantity == "speed" ? "|v|" : quantity;
  field.units = info.units;
  field.snapshots = snapshot_count(path);
  if (field.snapshots == 0)
    throw InputError(path.string() + ": holds no snapshot");
  if (index >= field.snapshots) {
    throw InputError(path.string() + ": no snapshot " + std::to_string(index) + "; it holds 0 to " +
                     std::to_string(field.snapshots - 1));
  }
  {
    h5::File file = h5::open_grainflow_file(path, "sph");
    field.disc_diameter = h5::read_real_attribute(file.id(), "spacing");
  }
  // The walls (and the checks of the section against the run's geometry) as compare sees
  // them.
  const SimulationSeries sim = open_simulation(path, section);
  sph::Snapshot snapshot = sph::read_snapshot(path, static_cast<std::int64_t>(index));
  sph::Particles& p = snapshot.particles;
  if (three_d_only(quantity) && p.dim != 3) {
    throw ConfigError("plot.quantity: '" + quantity + "' is a component of 3-D runs; " +
                      path.string() + " is 2-D");
  }
  if (section) {
    std::vector<std::uint8_t> keep(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      keep[i] = std::abs(p.z[i] - section->position) <= section->half_thickness;
    p.compact(keep);
    if (p.size() == 0) {
      throw InputError(path.string() + ": no particle lies in sph.section at snapshot " +
                       std::to_string(index));
    }
  }
  field.time = snapshot.time;
  field.x = p.x;
  field.y = p.y;
  field.values = particle_values(p, quantity);
  field.walls = sim.walls ? sim.walls(snapshot.time) : WallLines{};
  // An axisymmetric run: the mirror image too, the radial components reversed, as the
  // walls are.
  const auto config =
      config::Config::resolve_text(sph::scenario_schema(), snapshot.config_toml, path.string());
  if (config.string("scenario.geometry") == "axisymmetric") {
    const std::size_t n = p.size();
    const bool radial = quantity == "vx" || quantity == "sxy";
    for (std::size_t i = 0; i < n; ++i) {
      field.x.push_back(-field.x[i]);
      field.y.push_back(field.y[i]);
      field.values.push_back(radial ? -field.values[i] : field.values[i]);
    }
  }
  return field;
}

SnapshotView fit_view(const SnapshotField& field, int longer_side) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  const double r = 0.5 * field.disc_diameter;
  for (std::size_t i = 0; i < field.x.size(); ++i) {
    x0 = std::min(x0, field.x[i] - r);
    x1 = std::max(x1, field.x[i] + r);
    y0 = std::min(y0, field.y[i] - r);
    y1 = std::max(y1, field.y[i] + r);
  }
  for (const auto& line : field.walls) {
    for (const auto& q : line) {
      x0 = std::min(x0, q[0]);
      x1 = std::max(x1, q[0]);
      y0 = std::min(y0, q[1]);
      y1 = std::max(y1, q[1]);
    }
  }
  if (!(x1 > x0) || !(y1 > y0)) {
    // A single point (or nothing): a square of one spacing around it.
    const double cx = std::isfinite(x0) ? 0.5 * (x0 + x1) : 0.0;
    const double cy = std::isfinite(y0) ? 0.5 * (y0 + y1) : 0.0;
    const double half = std::max(field.disc_diameter, 1e-3);
    x0 = std::min(x0, cx - half);
    x1 = std::max(x1, cx + half);
    y0 = std::min(y0, cy - half);
    y1 = std::max(y1, cy + half);
  }
  const double pad = 0.04 * std::max(x1 - x0, y1 - y0);
  x0 -= pad;
  x1 += pad;
  y0 -= pad;
  y1 += pad;
  SnapshotView view;
  view.x_min = x0;
  view.y_max = y1;
  view.px_per_m = longer_side / std::max(x1 - x0, y1 - y0);
  view.size = cv::Size(std::max(1, static_cast<int>(std::ceil((x1 - x0) * view.px_per_m))),
                       std::max(1, static_cast<int>(std::ceil((y1 - y0) * view.px_per_m))));
  return view;
}

namespace {

// cv:: drawing on a 1/16 px grid, so that a disc sits where its particle is.
constexpr int kShift = 4;
cv::Point fixed(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x * 16)), static_cast<int>(std::lround(p.y * 16))};
}

}  // namespace

cv::Mat render_snapshot_panel(const SnapshotField& field, const SnapshotView& view,
                              const dic::ColourScale& scale, const SnapshotPanelParams& params) {
  cv::Mat panel(view.size, CV_8UC3,
                cv::Scalar(params.background[0], params.background[1], params.background[2]));
  const double radius = std::max(1.0, 0.5 * field.disc_diameter * view.px_per_m);
  const int r = static_cast<int>(std::lround(radius * 16));
  for (std::size_t i = 0; i < field.x.size(); ++i) {
    if (!std::isfinite(field.values[i]))
      continue;
    const cv::Vec3b c = scale.colour(field.values[i]);
    cv::circle(panel, fixed(view.pixel(field.x[i], field.y[i])), r, cv::Scalar(c[0], c[1], c[2]),
               cv::FILLED, cv::LINE_AA, kShift);
  }
  const cv::Scalar wall(params.wall_colour[0], params.wall_colour[1], params.wall_colour[2]);
  const int thickness = std::max(1, static_cast<int>(std::lround(params.wall_width)));
  for (const auto& line : field.walls) {
    std::vector<cv::Point> points;
    for (const auto& q : line)
      points.push_back(fixed(view.pixel(q[0], q[1])));
    if (points.size() >= 2)
      cv::polylines(panel, points, false, wall, thickness, cv::LINE_AA, kShift);
  }
  return panel;
}

dic::VectorPanel snapshot_vector_panel(const SnapshotField& field, const SnapshotView& view,
                                       const dic::ColourScale& scale,
                                       const SnapshotPanelParams& params) {
  dic::VectorPanel panel;
  panel.size = view.size;
  panel.background = params.background;
  const double radius = std::max(1.0, 0.5 * field.disc_diameter * view.px_per_m);
  for (std::size_t i = 0; i < field.x.size(); ++i) {
    if (!std::isfinite(field.values[i]))
      continue;
    const cv::Point2d p = view.pixel(field.x[i], field.y[i]);
    panel.discs.push_back({p.x, p.y, radius, scale.colour(field.values[i])});
  }
  for (const auto& line : field.walls) {
    dic::VectorPanel::Line polyline;
    polyline.colour = params.wall_colour;
    polyline.width = params.wall_width;
    for (const auto& q : line)
      polyline.points.push_back(view.pixel(q[0], q[1]));
    if (polyline.points.size() >= 2)
      panel.lines.push_back(std::move(polyline));
  }
  return panel;
}

dic::PanelAxes snapshot_axes(const SnapshotView& view) {
  dic::PanelAxes axes;
  axes.units_per_px = 1e3 / view.px_per_m;
  axes.unit = "mm";
  axes.origin_x = -view.x_min * view.px_per_m;
  axes.origin_y = view.y_max * view.px_per_m;
  axes.y_up = true;
  return axes;
}

}  // namespace grainflow::compare
