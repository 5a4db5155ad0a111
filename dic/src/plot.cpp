#include "grainflow/dic/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "grainflow/common/error.h"

namespace grainflow::dic {

namespace {

struct NamedMap {
  Colormap map;
  const char* name;
  int opencv;  // cv::ColormapTypes value, -1 for the maps built here
};

constexpr std::array<NamedMap, 6> kMaps{{
    {Colormap::viridis, "viridis", cv::COLORMAP_VIRIDIS},
    {Colormap::inferno, "inferno", cv::COLORMAP_INFERNO},
    {Colormap::magma, "magma", cv::COLORMAP_MAGMA},
    {Colormap::plasma, "plasma", cv::COLORMAP_PLASMA},
    {Colormap::cividis, "cividis", cv::COLORMAP_CIVIDIS},
    {Colormap::diverging, "diverging", -1},
}};

std::vector<cv::Vec3b> opencv_lut(int type) {
  cv::Mat ramp(256, 1, CV_8U);
  for (int i = 0; i < 256; ++i)
    ramp.at<std::uint8_t>(i) = static_cast<std::uint8_t>(i);
  cv::Mat coloured;
  cv::applyColorMap(ramp, coloured, type);
  std::vector<cv::Vec3b> lut(256);
  for (int i = 0; i < 256; ++i)
    lut[static_cast<std::size_t>(i)] = coloured.at<cv::Vec3b>(i);
  return lut;
}

// ColorBrewer RdBu (11 classes), blue for the lower end, with the near-white centre
// replaced by pure white so that zero reads as "no signal". Entries 127 and 128 are
// both the centre: a value at the exact middle of symmetric limits rounds to 128.
std::vector<cv::Vec3b> diverging_lut() {
  static constexpr std::array<std::array<double, 3>, 11> rgb{{{5, 48, 97},
                                                              {33, 102, 172},
                                                              {67, 147, 195},
                                                              {146, 197, 222},
                                                              {209, 229, 240},
                                                              {255, 255, 255},
                                                              {253, 219, 199},
                                                              {244, 165, 130},
                                                              {214, 96, 77},
                                                              {178, 24, 43},
                                                              {103, 0, 31}}};
  std::vector<cv::Vec3b> lut(256);
  for (int i = 0; i < 256; ++i) {
    const double t = i <= 127 ? 0.5 * i / 127.0 : 0.5 + 0.5 * (i - 128) / 127.0;
    const double position = t * 10.0;
    const int k = std::min(9, static_cast<int>(std::floor(position)));
    const double f = position - k;
    cv::Vec3b c;
    for (int channel = 0; channel < 3; ++channel) {
      const double value =
          (1 - f) * rgb[static_cast<std::size_t>(k)][static_cast<std::size_t>(channel)] +
          f * rgb[static_cast<std::size_t>(k + 1)][static_cast<std::size_t>(channel)];
      c[2 - channel] = cv::saturate_cast<std::uint8_t>(value);  // RGB -> BGR
    }
    lut[static_cast<std::size_t>(i)] = c;
  }
  return lut;
}

const NamedMap& named(Colormap map) {
  for (const auto& m : kMaps) {
    if (m.map == map)
      return m;
  }
  throw std::invalid_argument("unknown colour map");
}

bool usable(const PanelData& data, std::size_t i) {
  return data.valid[i] != 0 && std::isfinite(data.values[i]);
}

void check_panel_data(const PanelData& data) {
  const auto n = static_cast<std::size_t>(data.grid.nx) * static_cast<std::size_t>(data.grid.ny);
  if (data.grid.nx < 1 || data.grid.ny < 1 || data.grid.step_x <= 0 || data.grid.step_y <= 0) {
    throw std::invalid_argument("plot: empty facet grid or non-positive step");
  }
  if (data.values.size() != n || data.valid.size() != n) {
    throw std::invalid_argument("plot: values/valid do not match the facet grid");
  }
  if (!data.arrow_u.empty() && (data.arrow_u.size() != n || data.arrow_v.size() != n)) {
    throw std::invalid_argument("plot: arrow vectors do not match the facet grid");
  }
  if (!data.x.empty()) {
    for (const auto* v : {&data.x, &data.y, &data.fxx, &data.fxy, &data.fyx, &data.fyy}) {
      if (v->size() != n)
        throw std::invalid_argument("plot: tracked positions do not match the facet grid");
    }
  }
}

cv::Vec3b blend(const cv::Vec3b& under, const cv::Vec3b& over, double alpha) {
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    out[c] = cv::saturate_cast<std::uint8_t>((1 - alpha) * under[c] + alpha * over[c]);
  }
  return out;
}

// The facet whose step cell holds pixel coordinate `p`, or -1 outside the grid.
int cell_of(double p, double origin, double step, int count) {
  const auto i = static_cast<int>(std::floor((p - origin) / step + 0.5));
  return i >= 0 && i < count ? i : -1;
}

void put_text(cv::Mat& image, const std::string& text, cv::Point baseline, double font_scale,
              const cv::Vec3b& colour) {
  cv::putText(image, text, baseline, cv::FONT_HERSHEY_SIMPLEX, font_scale,
              cv::Scalar(colour[0], colour[1], colour[2]), 1, cv::LINE_AA);
}

}  // namespace

Colormap colormap_from_name(const std::string& name) {
  for (const auto& m : kMaps) {
    if (name == m.name)
      return m.map;
  }
  std::string list;
  for (const auto& m : kMaps)
    list += (list.empty() ? "" : ", ") + std::string(m.name);
  throw ConfigError("unknown colour map '" + name + "' (known: " + list + ")");
}

std::string colormap_name(Colormap map) {
  return named(map).name;
}

std::vector<std::string> colormap_names() {
  std::vector<std::string> names;
  for (const auto& m : kMaps)
    names.emplace_back(m.name);
  return names;
}

bool is_diverging(Colormap map) {
  return map == Colormap::diverging;
}

const std::vector<cv::Vec3b>& colormap_lut(Colormap map) {
  // Built once per map; function-local statics are initialised thread-safely.
  static const std::array<std::vector<cv::Vec3b>, kMaps.size()> luts = [] {
    std::array<std::vector<cv::Vec3b>, kMaps.size()> all;
    for (std::size_t i = 0; i < kMaps.size(); ++i) {
      all[i] = kMaps[i].opencv >= 0 ? opencv_lut(kMaps[i].opencv) : diverging_lut();
    }
    return all;
  }();
  for (std::size_t i = 0; i < kMaps.size(); ++i) {
    if (kMaps[i].map == map)
      return luts[i];
  }
  throw std::invalid_argument("unknown colour map");
}

cv::Vec3b ColourScale::colour(double value) const {
  const double t = std::clamp((value - lower) / (upper - lower), 0.0, 1.0);
  return colormap_lut(map)[static_cast<std::size_t>(std::lround(t * 255.0))];
}

std::pair<double, double> automatic_limits(const std::vector<double>& values,
                                           const std::vector<std::uint8_t>& valid, Colormap map) {
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t i = 0; i < values.size() && i < valid.size(); ++i) {
    if (valid[i] == 0 || !std::isfinite(values[i]))
      continue;
    lo = std::min(lo, values[i]);
    hi = std::max(hi, values[i]);
  }
  const bool diverging = is_diverging(map);
  if (!(lo <= hi))
    return diverging ? std::pair{-1.0, 1.0} : std::pair{0.0, 1.0};
  if (diverging) {
    const double m = std::max(std::abs(lo), std::abs(hi));
    return m > 0 ? std::pair{-m, m} : std::pair{-1.0, 1.0};
  }
  if (hi > lo)
    return {lo, hi};
  const double pad = lo != 0 ? 0.05 * std::abs(lo) : 1.0;
  return {lo - pad, hi + pad};
}

GridGeometry grid_geometry(const FacetGrid& grid) {
  GridGeometry g;
  g.nx = grid.nx();
  g.ny = grid.ny();
  g.x0 = grid.x(0);
  g.y0 = grid.y(0);
  g.step_x = grid.params().step_x;
  g.step_y = grid.params().step_y;
  return g;
}

void validate(const PanelParams& params) {
  if (!(params.alpha >= 0 && params.alpha <= 1)) {
    throw ConfigError("plot alpha " + std::to_string(params.alpha) + ": must be in [0, 1]");
  }
  if (!(params.stretch_percent >= 0 && params.stretch_percent < 50)) {
    throw ConfigError("plot contrast stretch " + std::to_string(params.stretch_percent) +
                      " %: must be in [0, 50)");
  }
  if (params.arrows_every < 0) {
    throw ConfigError("plot arrows_every " + std::to_string(params.arrows_every) +
                      ": must be 0 (no arrows) or more");
  }
  if (!(params.arrow_scale >= 0) || !std::isfinite(params.arrow_scale)) {
    throw ConfigError("plot arrow scale " + std::to_string(params.arrow_scale) +
                      ": must be 0 (automatic) or positive");
  }
  if (!(params.font_scale > 0))
    throw ConfigError("plot font scale must be positive");
}

void validate(const PanelAxes& axes) {
  if (!(axes.units_per_px > 0) || !std::isfinite(axes.units_per_px) ||
      !std::isfinite(axes.origin_x) || !std::isfinite(axes.origin_y)) {
    throw ConfigError("plot axes: the scale " + std::to_string(axes.units_per_px) + " " +
                      axes.unit + "/px must be positive and the origin finite");
  }
  if (axes.ticks < 2)
    throw ConfigError("plot axes: at least 2 ticks");
}

void validate(const FigureParams& params) {
  if (params.axes) {
    validate(*params.axes);
    if (params.axis_left < 0 || params.axis_bottom < 0)
      throw ConfigError("plot figure layout: the axis strips must be >= 0 px");
  }
  if (params.title_height < 0 || params.margin < 0 || params.ticks < 2 ||
      params.colour_bar_width < 1 || params.colour_bar_area < params.colour_bar_width + 8 ||
      !(params.font_scale > 0)) {
    throw ConfigError(
        "plot figure layout: title height and margin must be >= 0, at least 2 ticks, and the "
        "colour bar area wider than the bar by 8 px");
  }
}

cv::Mat display_image(const cv::Mat& image, double stretch_percent, cv::Size size_if_empty) {
  if (image.empty())
    return cv::Mat(size_if_empty, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = image;
  }
  cv::Mat values;
  grey.convertTo(values, CV_32F);
  std::vector<float> sorted;
  sorted.reserve(values.total());
  for (int y = 0; y < values.rows; ++y) {
    const float* row = values.ptr<float>(y);
    sorted.insert(sorted.end(), row, row + values.cols);
  }
  const std::size_t n = sorted.size();
  const auto rank = [&](double fraction) {
    return std::min(n - 1,
                    static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n - 1))));
  };
  const std::size_t lo_rank = rank(stretch_percent / 100.0);
  const std::size_t hi_rank = rank(1.0 - stretch_percent / 100.0);
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(lo_rank),
                   sorted.end());
  const double lo = sorted[lo_rank];
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(hi_rank),
                   sorted.end());
  const double hi = sorted[hi_rank];
  cv::Mat eight;
  if (hi > lo) {
    values.convertTo(eight, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  } else {
    eight = cv::Mat(values.size(), CV_8U, cv::Scalar(128));
  }
  cv::Mat bgr;
  cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

double automatic_arrow_scale(const PanelData& data, int arrows_every) {
  if (arrows_every <= 0 || data.arrow_u.empty())
    return 0;
  double longest = 0;
  for (int iy = 0; iy < data.grid.ny; iy += arrows_every) {
    for (int ix = 0; ix < data.grid.nx; ix += arrows_every) {
      const auto i = static_cast<std::size_t>(iy) * static_cast<std::size_t>(data.grid.nx) +
                     static_cast<std::size_t>(ix);
      if (data.valid[i] == 0 || !std::isfinite(data.arrow_u[i]) || !std::isfinite(data.arrow_v[i]))
        continue;
      longest = std::max(longest, std::hypot(data.arrow_u[i], data.arrow_v[i]));
    }
  }
  if (longest <= 0)
    return 0;
  return 0.9 * arrows_every * std::min(data.grid.step_x, data.grid.step_y) / longest;
}

namespace {

// cv:: drawing works on a 1/16 px fixed-point grid (shift 4).
constexpr int kShift = 4;
cv::Point fixed_point(double x, double y) {
  constexpr double unit = 1 << kShift;
  return {static_cast<int>(std::lround(x * unit)), static_cast<int>(std::lround(y * unit))};
}

// The facet centre i moved by F applied to the offset (dx, dy).
cv::Point deformed(const PanelData& data, std::size_t i, double dx, double dy) {
  return fixed_point(data.x[i] + data.fxx[i] * dx + data.fxy[i] * dy,
                     data.y[i] + data.fyx[i] * dx + data.fyy[i] * dy);
}

bool deformable(const PanelData& data, std::size_t i) {
  return usable(data, i) && std::isfinite(data.x[i]) && std::isfinite(data.y[i]) &&
         std::isfinite(data.fxx[i]) && std::isfinite(data.fxy[i]) && std::isfinite(data.fyx[i]) &&
         std::isfinite(data.fyy[i]);
}

void draw_deformed_cells(cv::Mat& out, const PanelData& data, const ColourScale& scale,
                         const PanelParams& params) {
  const GridGeometry& g = data.grid;
  const double hx = 0.5 * g.step_x, hy = 0.5 * g.step_y;
  if (params.alpha > 0) {
    cv::Mat colours = out.clone();
    cv::Mat mask = cv::Mat::zeros(out.size(), CV_8U);
    for (std::size_t i = 0; i < data.values.size(); ++i) {
      if (!deformable(data, i))
        continue;
      const cv::Point quad[4] = {deformed(data, i, -hx, -hy), deformed(data, i, hx, -hy),
                                 deformed(data, i, hx, hy), deformed(data, i, -hx, hy)};
      const cv::Vec3b c = scale.colour(data.values[i]);
      cv::fillConvexPoly(colours, quad, 4, cv::Scalar(c[0], c[1], c[2]), cv::LINE_8, kShift);
      cv::fillConvexPoly(mask, quad, 4, cv::Scalar(255), cv::LINE_8, kShift);
    }
    for (int y = 0; y < out.rows; ++y) {
      auto* row = out.ptr<cv::Vec3b>(y);
      const auto* over = colours.ptr<cv::Vec3b>(y);
      const auto* m = mask.ptr<unsigned char>(y);
      for (int x = 0; x < out.cols; ++x) {
        if (m[x])
          row[x] = blend(row[x], over[x], params.alpha);
      }
    }
  }
}

}  // namespace

std::vector<PanelArrow> panel_arrows(const PanelData& data, const PanelParams& params) {
  check_panel_data(data);
  std::vector<PanelArrow> arrows;
  if (params.arrows_every <= 0 || data.arrow_u.empty())
    return arrows;
  const double s = params.arrow_scale > 0 ? params.arrow_scale
                                          : automatic_arrow_scale(data, params.arrows_every);
  if (!(s > 0))
    return arrows;
  const GridGeometry& g = data.grid;
  const bool tracked = !data.x.empty();
  for (int iy = 0; iy < g.ny; iy += params.arrows_every) {
    for (int ix = 0; ix < g.nx; ix += params.arrows_every) {
      const std::size_t i = static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.nx) +
                            static_cast<std::size_t>(ix);
      if (data.valid[i] == 0 || !std::isfinite(data.arrow_u[i]) || !std::isfinite(data.arrow_v[i]))
        continue;
      const double dx = s * data.arrow_u[i], dy = s * data.arrow_v[i];
      const double length = std::hypot(dx, dy);
      if (length < 4.0)
        continue;  // shorter, the head and the halo would draw a blot, not an arrow
      const double x0 = tracked ? data.x[i] : g.x0 + ix * g.step_x;
      const double y0 = tracked ? data.y[i] : g.y0 + iy * g.step_y;
      if (!std::isfinite(x0) || !std::isfinite(y0))
        continue;
      arrows.push_back({{x0, y0}, {x0 + dx, y0 + dy}, std::clamp(5.0 / length, 0.15, 0.5)});
    }
  }
  return arrows;
}

std::array<std::vector<cv::Point2d>, 2> arrow_strokes(const PanelArrow& arrow) {
  // cv::arrowedLine's head: two strokes of tip * length at 45 degrees either side of the
  // shaft, meeting at its end.
  const double angle = std::atan2(arrow.from.y - arrow.to.y, arrow.from.x - arrow.to.x);
  const double head = arrow.tip * std::hypot(arrow.to.x - arrow.from.x, arrow.to.y - arrow.from.y);
  const double quarter = 0.25 * std::numbers::pi;
  const cv::Point2d left(arrow.to.x + head * std::cos(angle + quarter),
                         arrow.to.y + head * std::sin(angle + quarter));
  const cv::Point2d right(arrow.to.x + head * std::cos(angle - quarter),
                          arrow.to.y + head * std::sin(angle - quarter));
  return {std::vector<cv::Point2d>{arrow.from, arrow.to},
          std::vector<cv::Point2d>{left, arrow.to, right}};
}

std::vector<std::array<cv::Point2d, 4>> facet_outlines(const PanelData& data,
                                                       const PanelParams& params) {
  check_panel_data(data);
  std::vector<std::array<cv::Point2d, 4>> outlines;
  if (data.x.empty() || params.arrows_every <= 0 || data.facet_width <= 0 || data.facet_height <= 0)
    return outlines;
  const GridGeometry& g = data.grid;
  const double fx = 0.5 * (data.facet_width - 1), fy = 0.5 * (data.facet_height - 1);
  const auto corner = [&](std::size_t i, double dx, double dy) {
    return cv::Point2d(data.x[i] + data.fxx[i] * dx + data.fxy[i] * dy,
                       data.y[i] + data.fyx[i] * dx + data.fyy[i] * dy);
  };
  for (int iy = 0; iy < g.ny; iy += params.arrows_every) {
    for (int ix = 0; ix < g.nx; ix += params.arrows_every) {
      const std::size_t i = static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.nx) +
                            static_cast<std::size_t>(ix);
      if (deformable(data, i))
        outlines.push_back(
            {corner(i, -fx, -fy), corner(i, fx, -fy), corner(i, fx, fy), corner(i, -fx, fy)});
    }
  }
  return outlines;
}

namespace {

cv::Mat render_field(const cv::Mat& image, const PanelData& data, const ColourScale& scale,
                     const PanelParams& params, cv::Size size_if_empty, bool overlays) {
  validate(params);
  check_panel_data(data);
  cv::Mat out = display_image(image, params.stretch_percent, size_if_empty);
  const GridGeometry& g = data.grid;
  const auto nx = static_cast<std::size_t>(g.nx);
  const bool tracked = !data.x.empty();
  if (tracked)
    draw_deformed_cells(out, data, scale, params);

  // Per column and row: the facet cell it falls in, and for bilinear the left/top facet
  // of the interpolation interval and the weight of the right/bottom one.
  std::vector<int> cell_x(static_cast<std::size_t>(out.cols)),
      cell_y(static_cast<std::size_t>(out.rows));
  std::vector<int> left(cell_x.size()), top(cell_y.size());
  std::vector<double> wx(cell_x.size()), wy(cell_y.size());
  const auto interval = [](double p, double origin, double step, int count, int& first,
                           double& weight) {
    const double f = std::clamp((p - origin) / step, 0.0, static_cast<double>(count - 1));
    first = std::min(static_cast<int>(std::floor(f)), std::max(0, count - 2));
    weight = count > 1 ? f - first : 0.0;
  };
  for (int x = 0; x < out.cols; ++x) {
    const auto k = static_cast<std::size_t>(x);
    cell_x[k] = cell_of(x, g.x0, g.step_x, g.nx);
    interval(x, g.x0, g.step_x, g.nx, left[k], wx[k]);
  }
  for (int y = 0; y < out.rows; ++y) {
    const auto k = static_cast<std::size_t>(y);
    cell_y[k] = cell_of(y, g.y0, g.step_y, g.ny);
    interval(y, g.y0, g.step_y, g.ny, top[k], wy[k]);
  }

  if (params.alpha > 0 && !tracked) {
    for (int y = 0; y < out.rows; ++y) {
      const int iy = cell_y[static_cast<std::size_t>(y)];
      if (iy < 0)
        continue;
      auto* row = out.ptr<cv::Vec3b>(y);
      for (int x = 0; x < out.cols; ++x) {
        const int ix = cell_x[static_cast<std::size_t>(x)];
        if (ix < 0)
          continue;
        const std::size_t cell = static_cast<std::size_t>(iy) * nx + static_cast<std::size_t>(ix);
        if (!usable(data, cell))
          continue;
        double value = data.values[cell];
        if (params.interpolation == Interpolation::bilinear) {
          const int x0 = left[static_cast<std::size_t>(x)], y0 = top[static_cast<std::size_t>(y)];
          const double fx = wx[static_cast<std::size_t>(x)], fy = wy[static_cast<std::size_t>(y)];
          double sum = 0, weights = 0;
          for (int dy = 0; dy < 2; ++dy) {
            for (int dx = 0; dx < 2; ++dx) {
              const int cx = std::min(x0 + dx, g.nx - 1), cy = std::min(y0 + dy, g.ny - 1);
              const std::size_t j =
                  static_cast<std::size_t>(cy) * nx + static_cast<std::size_t>(cx);
              const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
              if (w <= 0 || !usable(data, j))
                continue;
              sum += w * data.values[j];
              weights += w;
            }
          }
          if (weights > 0)
            value = sum / weights;
        }
        row[x] = blend(row[x], scale.colour(value), params.alpha);
      }
    }
  }

  if (!overlays)
    return out;
  const cv::Scalar ink(params.arrow_colour[0], params.arrow_colour[1], params.arrow_colour[2]);
  for (const auto& outline : facet_outlines(data, params)) {
    std::vector<cv::Point> corners;
    for (const cv::Point2d& p : outline)
      corners.push_back(fixed_point(p.x, p.y));
    cv::polylines(out, corners, true, ink, 1, cv::LINE_AA, kShift);
  }
  const std::vector<PanelArrow> arrows = panel_arrows(data, params);
  const cv::Scalar halo(params.arrow_halo[0], params.arrow_halo[1], params.arrow_halo[2]);
  // Halos first for every arrow, so that no halo covers a neighbouring arrow.
  for (int pass = 0; pass < 2; ++pass) {
    for (const PanelArrow& arrow : arrows) {
      cv::arrowedLine(out, fixed_point(arrow.from.x, arrow.from.y),
                      fixed_point(arrow.to.x, arrow.to.y), pass == 0 ? halo : ink,
                      pass == 0 ? 3 : 1, cv::LINE_AA, kShift, arrow.tip);
    }
  }

  if (!data.title.empty()) {
    int baseline = 0;
    const cv::Size text =
        cv::getTextSize(data.title, cv::FONT_HERSHEY_SIMPLEX, params.font_scale, 1, &baseline);
    cv::rectangle(out, cv::Rect(0, 0, text.width + 8, text.height + baseline + 8),
                  cv::Scalar(255, 255, 255), cv::FILLED);
    put_text(out, data.title, cv::Point(4, 4 + text.height), params.font_scale, {0, 0, 0});
  }
  return out;
}

}  // namespace

cv::Mat render_field_panel(const cv::Mat& image, const PanelData& data, const ColourScale& scale,
                           const PanelParams& params, cv::Size size_if_empty) {
  return render_field(image, data, scale, params, size_if_empty, true);
}

cv::Mat render_field_underlay(const cv::Mat& image, const PanelData& data, const ColourScale& scale,
                              const PanelParams& params, cv::Size size_if_empty) {
  return render_field(image, data, scale, params, size_if_empty, false);
}

std::vector<double> tick_values(double lower, double upper, int count) {
  std::vector<double> ticks;
  if (!(upper > lower) || count < 2)
    return ticks;
  const double raw = (upper - lower) / (count - 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double normalised = raw / magnitude;
  const double step = (normalised < 1.5 ? 1
                       : normalised < 3 ? 2
                       : normalised < 7 ? 5
                                        : 10) *
                      magnitude;
  const double tolerance = 1e-9 * step;
  for (double k = std::ceil((lower - tolerance) / step); k * step <= upper + tolerance; k += 1) {
    const double value = k * step;
    ticks.push_back(std::abs(value) < tolerance ? 0.0 : value);
  }
  return ticks;
}

std::string tick_label(double value, double step) {
  if (value == 0)
    return "0";
  step = std::abs(step);
  if (!(step > 0) || !std::isfinite(step))
    step = std::abs(value);
  char text[48];
  // The step's leading decimal is the last one a label needs: ticks are multiples of
  // 1, 2 or 5 times a power of ten.
  const int step_exponent = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const double magnitude = std::abs(value);
  if (magnitude >= 1e6 || step_exponent < -6) {
    const int value_exponent = static_cast<int>(std::floor(std::log10(magnitude) + 1e-9));
    const int digits = std::max(1, value_exponent - step_exponent + 1);
    std::snprintf(text, sizeof text, "%.*e", digits - 1, value);
    return text;
  }
  std::snprintf(text, sizeof text, "%.*f", std::max(0, -step_exponent), value);
  return text;
}

std::vector<std::string> tick_labels(const std::vector<double>& ticks) {
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0]
                      : ticks.empty()  ? 1.0
                                       : std::abs(ticks[0]);
  std::vector<std::string> labels;
  labels.reserve(ticks.size());
  for (double value : ticks)
    labels.push_back(tick_label(value, step));
  return labels;
}

double magnitude_percentile(const std::vector<double>& values,
                            const std::vector<std::uint8_t>& valid, double percent) {
  std::vector<double> magnitudes;
  for (std::size_t i = 0; i < values.size() && i < valid.size(); ++i) {
    if (valid[i] != 0 && std::isfinite(values[i]))
      magnitudes.push_back(std::abs(values[i]));
  }
  if (magnitudes.empty())
    return std::nan("");
  std::sort(magnitudes.begin(), magnitudes.end());
  const double rank =
      std::clamp(percent, 0.0, 100.0) / 100.0 * static_cast<double>(magnitudes.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(rank));
  const std::size_t above = std::min(below + 1, magnitudes.size() - 1);
  const double f = rank - static_cast<double>(below);
  return (1 - f) * magnitudes[below] + f * magnitudes[above];
}

double round_length(double at_most) {
  if (!(at_most > 0) || !std::isfinite(at_most))
    return 0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(at_most) + 1e-12));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * magnitude <= at_most * (1 + 1e-12))
      return m * magnitude;
  }
  return magnitude;
}

ColourBar render_colour_bar(const ColourScale& scale, int height, const FigureParams& params) {
  validate(params);
  ColourBar bar;
  bar.image = cv::Mat(height, params.colour_bar_area, CV_8UC3,
                      cv::Scalar(params.background[0], params.background[1], params.background[2]));
  const int header = params.print_limits ? 36 : 22, footer = 8;
  bar.ramp = cv::Rect(6, header, params.colour_bar_width, std::max(2, height - header - footer));
  if (bar.ramp.y + bar.ramp.height > height)
    return bar;  // too small to draw anything

  std::string heading = params.label;
  if (!params.units.empty())
    heading += (heading.empty() ? "[" : " [") + params.units + "]";
  double heading_scale = params.font_scale;
  int baseline = 0;
  while (heading_scale > 0.3 &&
         cv::getTextSize(heading, cv::FONT_HERSHEY_SIMPLEX, heading_scale, 1, &baseline).width >
             params.colour_bar_area - 4) {
    heading_scale -= 0.05;
  }
  put_text(bar.image, heading, cv::Point(2, params.print_limits ? 14 : header - 8), heading_scale,
           params.text_colour);
  if (params.print_limits) {
    const std::string limits = colour_bar_limits(scale);
    put_text(bar.image, limits, cv::Point(2, header - 8), 0.8 * params.font_scale,
             params.text_colour);
  }

  const auto& lut = colormap_lut(scale.map);
  const int h = bar.ramp.height;
  for (int r = 0; r < h; ++r) {
    const double t = 1.0 - static_cast<double>(r) / (h - 1);
    const cv::Vec3b c = lut[static_cast<std::size_t>(std::lround(t * 255.0))];
    bar.image(cv::Rect(bar.ramp.x, bar.ramp.y + r, bar.ramp.width, 1))
        .setTo(cv::Scalar(c[0], c[1], c[2]));
  }
  const cv::Scalar text(params.text_colour[0], params.text_colour[1], params.text_colour[2]);
  cv::rectangle(bar.image,
                cv::Rect(bar.ramp.x - 1, bar.ramp.y - 1, bar.ramp.width + 2, bar.ramp.height + 2),
                text, 1);

  const auto ticks = tick_values(scale.lower, scale.upper, params.ticks);
  const auto labels = tick_labels(ticks);
  for (std::size_t k = 0; k < ticks.size(); ++k) {
    const double value = ticks[k];
    const double t = (value - scale.lower) / (scale.upper - scale.lower);
    const int row = bar.ramp.y + static_cast<int>(std::lround((1.0 - t) * (h - 1)));
    const int x = bar.ramp.x + bar.ramp.width + 1;
    cv::line(bar.image, cv::Point(x, row), cv::Point(x + 4, row), text, 1);
    const std::string& label = labels[k];
    const cv::Size size =
        cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.8 * params.font_scale, 1, &baseline);
    put_text(bar.image, label, cv::Point(x + 7, row + size.height / 2), 0.8 * params.font_scale,
             params.text_colour);
  }
  return bar;
}

namespace {

// Right of the last panel: the colour bar, or without one room for half the last x label.
int right_area(const FigureParams& params) {
  return params.colour_bar ? params.colour_bar_area : params.axes ? 24 : 0;
}

}  // namespace

cv::Size figure_size(cv::Size panel, int panel_count, const FigureParams& params) {
  const int left = params.axes ? params.axis_left : 0;
  return {params.margin + left + panel_count * panel.width + (panel_count - 1) * params.margin +
              params.margin + right_area(params),
          params.title_height + panel.height + (params.axes ? params.axis_bottom : params.margin)};
}

cv::Point panel_origin(cv::Size panel, int k, const FigureParams& params) {
  const int left = params.axes ? params.axis_left : 0;
  return {params.margin + left + k * (panel.width + params.margin), params.title_height};
}

namespace {

cv::Size text_size(const std::string& text, double font_scale) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font_scale, 1, &baseline);
}

// Tick marks and labels under panel k and, for the first, along its left edge; the axis
// names; a scale bar in the first panel.
void draw_axes(cv::Mat& figure, cv::Size panel, int panel_count, const FigureParams& params) {
  const AxisMarks marks = axis_marks(*params.axes, panel);
  const cv::Scalar ink(params.text_colour[0], params.text_colour[1], params.text_colour[2]);
  const double label_scale = 0.8 * params.font_scale;
  for (int k = 0; k < panel_count; ++k) {
    const cv::Point o = panel_origin(panel, k, params);
    const int bottom = o.y + panel.height;
    cv::rectangle(figure, cv::Rect(o.x - 1, o.y - 1, panel.width + 2, panel.height + 2), ink, 1);
    for (const AxisTick& tick : marks.x) {
      const int x = o.x + tick.px;
      cv::line(figure, {x, bottom}, {x, bottom + 4}, ink, 1);
      const cv::Size size = text_size(tick.label, label_scale);
      put_text(figure, tick.label, {x - size.width / 2, bottom + 6 + size.height}, label_scale,
               params.text_colour);
    }
    const cv::Size size = text_size(marks.x_name, label_scale);
    put_text(figure, marks.x_name,
             {o.x + (panel.width - size.width) / 2, bottom + params.axis_bottom - 6}, label_scale,
             params.text_colour);
  }

  const cv::Point o = panel_origin(panel, 0, params);
  for (const AxisTick& tick : marks.y) {
    const int y = o.y + tick.px;
    cv::line(figure, {o.x - 5, y}, {o.x - 1, y}, ink, 1);
    const cv::Size size = text_size(tick.label, label_scale);
    put_text(figure, tick.label, {o.x - 7 - size.width, y + size.height / 2}, label_scale,
             params.text_colour);
  }
  // The y axis' name, written upwards: drawn level, then turned.
  const cv::Size size = text_size(marks.y_name, label_scale);
  cv::Mat level(size.height + 6, size.width + 4, CV_8UC3,
                cv::Scalar(params.background[0], params.background[1], params.background[2]));
  put_text(level, marks.y_name, {2, size.height + 2}, label_scale, params.text_colour);
  cv::Mat upright;
  cv::rotate(level, upright, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int top = o.y + std::max(0, (panel.height - upright.rows) / 2);
  const int rows = std::min(upright.rows, figure.rows - top);
  const int left = std::max(0, o.x - params.axis_left + 1);
  if (rows > 0 && upright.cols <= o.x - left)
    upright(cv::Rect(0, 0, upright.cols, rows))
        .copyTo(figure(cv::Rect(left, top, upright.cols, rows)));

  if (marks.bar_px > 0) {
    const int bar = marks.bar_px;
    const cv::Size label = text_size(marks.bar_label, label_scale);
    const int box_w = std::max(bar, label.width) + 12, box_h = label.height + 18;
    const cv::Rect box(o.x + panel.width - box_w - 6, o.y + panel.height - box_h - 6, box_w,
                       box_h);
    if (box.x > o.x && box.y > o.y) {
      cv::rectangle(figure, box, cv::Scalar(255, 255, 255), cv::FILLED);
      const int x1 = box.x + box.width - 6, y = box.y + box.height - 6;
      cv::rectangle(figure, cv::Rect(x1 - bar, y - 2, bar, 4), cv::Scalar(0, 0, 0), cv::FILLED);
      put_text(figure, marks.bar_label, {x1 - bar / 2 - label.width / 2, y - 6}, label_scale,
               {0, 0, 0});
    }
  }
}

}  // namespace

std::string colour_bar_limits(const ColourScale& scale) {
  char limits[64];
  if (is_diverging(scale.map) &&
      std::abs(scale.lower + scale.upper) <= 1e-9 * std::abs(scale.upper - scale.lower)) {
    std::snprintf(limits, sizeof limits, "limits +-%.3g", scale.upper);
  } else {
    std::snprintf(limits, sizeof limits, "limits %.3g, %.3g", scale.lower, scale.upper);
  }
  return limits;
}

AxisMarks axis_marks(const PanelAxes& axes, cv::Size panel) {
  const double s = axes.units_per_px;
  const double sy = axes.y_units_per_px > 0 ? axes.y_units_per_px : s;
  // Pixel centres run from 0 to size - 1; the panel's outer edges are half a pixel out.
  const auto x_of = [&](double px) { return (px - axes.origin_x) * s; };
  const auto y_of = [&](double py) {
    return (axes.y_up ? axes.origin_y - py : py - axes.origin_y) * sy;
  };
  const auto x_px = [&](double v) { return axes.origin_x + v / s; };
  const auto y_px = [&](double v) {
    return axes.y_up ? axes.origin_y - v / sy : axes.origin_y + v / sy;
  };
  // The ticks of [lo, hi] that fall on a pixel of the panel (0 to extent - 1).
  const auto ticks = [&](double a, double b, int extent, auto&& to_px) {
    const auto values = tick_values(std::min(a, b), std::max(a, b), axes.ticks);
    const auto labels = tick_labels(values);
    std::vector<AxisTick> out;
    for (std::size_t t = 0; t < values.size(); ++t) {
      const auto px = static_cast<int>(std::lround(to_px(values[t])));
      if (px >= 0 && px < extent)
        out.push_back({px, labels[t]});
    }
    return out;
  };
  AxisMarks marks;
  marks.x = ticks(x_of(-0.5), x_of(panel.width - 0.5), panel.width, x_px);
  marks.y = ticks(y_of(-0.5), y_of(panel.height - 0.5), panel.height, y_px);
  marks.x_name = axes.x_name + " [" + axes.unit + "]";
  marks.y_name = axes.y_name + " [" + (axes.y_unit.empty() ? axes.unit : axes.y_unit) + "]";
  if (axes.scale_bar && sy == s) {
    const double length = round_length(0.25 * panel.width * s);
    const int bar = static_cast<int>(std::lround(length / s));
    if (bar >= 4) {
      char text[48];
      std::snprintf(text, sizeof text, "%g %s", length, axes.unit.c_str());
      marks.bar_px = bar;
      marks.bar_label = text;
    }
  }
  return marks;
}

cv::Mat compose_figure(const std::vector<cv::Mat>& panels, const ColourScale& scale,
                       const FigureParams& params) {
  validate(params);
  if (panels.empty())
    throw std::invalid_argument("compose_figure: no panel");
  const cv::Size panel = panels.front().size();
  for (const auto& p : panels) {
    if (p.size() != panel || p.type() != CV_8UC3) {
      throw std::invalid_argument("compose_figure: panels must all be BGR of one size");
    }
  }
  const int n = static_cast<int>(panels.size());
  cv::Mat figure(figure_size(panel, n, params), CV_8UC3,
                 cv::Scalar(params.background[0], params.background[1], params.background[2]));
  for (int k = 0; k < n; ++k) {
    panels[static_cast<std::size_t>(k)].copyTo(
        figure(cv::Rect(panel_origin(panel, k, params), panel)));
  }
  if (!params.title.empty()) {
    put_text(figure, params.title, cv::Point(params.margin, params.title_height - 9),
             params.font_scale, params.text_colour);
  }
  if (params.axes)
    draw_axes(figure, panel, n, params);
  if (params.colour_bar) {
    const ColourBar bar = render_colour_bar(scale, panel.height, params);
    const cv::Point right = panel_origin(panel, n, params);
    bar.image.copyTo(
        figure(cv::Rect(right.x, params.title_height, bar.image.cols, bar.image.rows)));
  }
  return figure;
}

LineView fit_line_view(const std::vector<LineSeries>& series, cv::Size size) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& line : series) {
    for (std::size_t i = 0; i < line.x.size() && i < line.y.size(); ++i) {
      if (!std::isfinite(line.x[i]) || !std::isfinite(line.y[i]))
        continue;
      x0 = std::min(x0, line.x[i]);
      x1 = std::max(x1, line.x[i]);
      y0 = std::min(y0, line.y[i]);
      y1 = std::max(y1, line.y[i]);
    }
  }
  const auto widen = [](double& lo, double& hi) {
    if (!(lo <= hi)) {
      lo = 0;
      hi = 1;
    } else if (!(hi > lo)) {
      const double pad = lo != 0 ? 0.05 * std::abs(lo) : 1.0;
      lo -= pad;
      hi += pad;
    }
  };
  widen(x0, x1);
  widen(y0, y1);
  // y from a round tick below the data to one above it, with a little room.
  const auto y_ticks = tick_values(y0, y1, 5);
  const double step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : (y1 - y0);
  LineView view;
  view.size = size;
  view.x0 = x0;
  view.x1 = x1;
  view.y0 = std::floor(y0 / step + 1e-9) * step;
  view.y1 = std::ceil(y1 / step - 1e-9) * step;
  const double room = 0.04 * (view.y1 - view.y0);
  view.y0 -= room;
  view.y1 += room;
  return view;
}

cv::Vec3b series_colour(std::size_t k) {
  // Okabe & Ito (2008), "Color Universal Design", as BGR; black last.
  static constexpr std::array<std::array<std::uint8_t, 3>, 8> palette{{{178, 114, 0},
                                                                       {0, 94, 213},
                                                                       {115, 158, 0},
                                                                       {167, 121, 204},
                                                                       {0, 159, 230},
                                                                       {233, 180, 86},
                                                                       {66, 228, 240},
                                                                       {0, 0, 0}}};
  const auto& c = palette[k % palette.size()];
  return {c[0], c[1], c[2]};
}

std::vector<LineRun> line_runs(const std::vector<LineSeries>& series, const LineView& view) {
  std::vector<LineRun> runs;
  for (std::size_t k = 0; k < series.size(); ++k) {
    LineRun run{k, {}};
    const auto flush = [&] {
      if (run.points.size() >= 2)
        runs.push_back(run);
      run.points.clear();
    };
    const LineSeries& line = series[k];
    for (std::size_t i = 0; i < line.x.size() && i < line.y.size(); ++i) {
      if (!std::isfinite(line.x[i]) || !std::isfinite(line.y[i])) {
        flush();
        continue;
      }
      run.points.push_back(view.pixel(line.x[i], line.y[i]));
    }
    flush();
  }
  return runs;
}

cv::Mat render_line_panel(const std::vector<LineSeries>& series, const LineView& view,
                          double line_width, double font_scale) {
  cv::Mat panel(view.size, CV_8UC3, cv::Scalar(255, 255, 255));
  const int thickness = std::max(1, static_cast<int>(std::lround(line_width)));
  for (const LineRun& run : line_runs(series, view)) {
    const cv::Vec3b c = series_colour(run.series);
    std::vector<cv::Point> points;
    for (const cv::Point2d& p : run.points)
      points.push_back(fixed_point(p.x, p.y));
    cv::polylines(panel, points, false, cv::Scalar(c[0], c[1], c[2]), thickness, cv::LINE_AA,
                  kShift);
  }
  // The legend: a swatch and the name per series, in the upper-right corner.
  int width = 0;
  const double legend_scale = 0.8 * font_scale;
  for (const auto& line : series)
    width = std::max(width, text_size(line.name, legend_scale).width);
  const int row = text_size("Ag", legend_scale).height + 8;
  const cv::Rect box(view.size.width - width - 44, 6, width + 38,
                     static_cast<int>(series.size()) * row + 6);
  if (box.x > 0 && box.y + box.height < view.size.height) {
    cv::rectangle(panel, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(panel, box, cv::Scalar(160, 160, 160), 1);
    for (std::size_t k = 0; k < series.size(); ++k) {
      const int y = box.y + 4 + static_cast<int>(k) * row + row / 2;
      const cv::Vec3b c = series_colour(k);
      cv::line(panel, {box.x + 6, y}, {box.x + 26, y}, cv::Scalar(c[0], c[1], c[2]), thickness,
               cv::LINE_AA);
      put_text(panel, series[k].name, {box.x + 32, y + row / 2 - 5}, legend_scale, {0, 0, 0});
    }
  }
  return panel;
}

PanelAxes line_axes(const LineView& view, const std::string& x_name, const std::string& x_unit,
                    const std::string& y_name, const std::string& y_unit) {
  PanelAxes axes;
  axes.units_per_px = (view.x1 - view.x0) / (view.size.width - 1);
  axes.y_units_per_px = (view.y1 - view.y0) / (view.size.height - 1);
  axes.origin_x = -view.x0 / axes.units_per_px;
  axes.origin_y = view.y1 / axes.y_units_per_px;
  axes.y_up = true;
  axes.unit = x_unit;
  axes.y_unit = y_unit;
  axes.x_name = x_name;
  axes.y_name = y_name;
  axes.scale_bar = false;
  return axes;
}

cv::Mat render_figure(const cv::Mat& image, const std::vector<PanelData>& panels,
                      const ColourScale& scale, const PanelParams& panel_params,
                      const FigureParams& figure_params, cv::Size size_if_empty) {
  std::vector<cv::Mat> pictures;
  pictures.reserve(panels.size());
  for (const auto& data : panels) {
    pictures.push_back(render_field_panel(image, data, scale, panel_params, size_if_empty));
  }
  return compose_figure(pictures, scale, figure_params);
}

}  // namespace grainflow::dic
