#include "grainflow/compare/comparison.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/common/xdmf.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/plot.h"
#include "grainflow/dic/vector_figure.h"

namespace fs = std::filesystem;

namespace grainflow::compare {
namespace {

// 2: the /xdmf group (geometry in metres, interleaved; 3-component vectors with NaN).
// 3: NaN in sph_raw_* where not covered, coverage of the material, within_2_sigma.
// 4: vectors in the simulation's physical axes by default (attribute `axes`),
//    /grid/x_m and /grid/y_m, the named regions' metrics (/regions).
constexpr int compare_format_version = 4;

// The viewer's vectors in /xdmf/NNNNNN, in the output's axes (whole datasets per stage:
// ParaView's XDMF readers do not read hyperslabs alike).
const char* const kViewerVectors[] = {"dic_velocity", "sph_velocity", "difference"};
constexpr const char* metric_columns = "count coverage bias rmse mae nrmse pearson within_2_sigma";

// The name of the y component in the given axes, for labels.
std::string y_label(OutputAxes axes) {
  return axes == OutputAxes::physical ? "vy (up)" : "vy (down)";
}

// The fields written per stage [m/s], their long names in the given axes.
std::vector<std::pair<std::string, std::string>> field_specs(OutputAxes axes) {
  const std::string x = axes == OutputAxes::physical ? ", physical x" : ", image x";
  const std::string y = axes == OutputAxes::physical ? ", physical y (up)" : ", image y (down)";
  return {
      {"dic_vx", "measured velocity" + x},
      {"dic_vy", "measured velocity" + y},
      {"sph_raw_vx", "simulated velocity at the facet centre" + x},
      {"sph_raw_vy", "simulated velocity at the facet centre" + y},
      {"sph_vx", "simulated velocity filtered as measured" + x},
      {"sph_vy", "simulated velocity filtered as measured" + y},
      {"diff_vx", "measured minus simulated (filtered)" + x},
      {"diff_vy", "measured minus simulated (filtered)" + y},
      {"diff_speed", "measured minus simulated speed |v|"},
  };
}

void write_axes(hid_t root, const std::string& dataset, OutputAxes axes) {
  h5::write_attribute(h5::Handle(H5Dopen2(root, dataset.c_str(), H5P_DEFAULT)).get(), "axes",
                      std::string(axes_name(axes)));
}

// Image-axis vectors and their standard uncertainties turned into the simulation's axes:
// v' = M v, and for independent errors sigma'_i^2 = sum_j M_ij^2 sigma_j^2.
void to_physical_axes(const Alignment& a, std::vector<double>& vx, std::vector<double>& vy) {
  for (std::size_t i = 0; i < vx.size(); ++i) {
    const auto v = image_vector_to_sim(a, vx[i], vy[i]);
    vx[i] = v[0];
    vy[i] = v[1];
  }
}

void sigmas_to_physical_axes(const Alignment& a, std::vector<double>& sx, std::vector<double>& sy) {
  const auto ex = image_vector_to_sim(a, 1, 0), ey = image_vector_to_sim(a, 0, 1);
  for (std::size_t i = 0; i < sx.size(); ++i) {
    const double x = std::hypot(ex[0] * sx[i], ey[0] * sy[i]);
    const double y = std::hypot(ex[1] * sx[i], ey[1] * sy[i]);
    sx[i] = x;
    sy[i] = y;
  }
}

ParticleField particle_field(const ParticleSnapshot& s) {
  if (s.vx.size() != s.size())
    throw InputError("simulation snapshot holds no velocities");
  ParticleField p;
  p.x = s.x;
  p.y = s.y;
  p.vx = s.vx;
  p.vy = s.vy;
  p.volume = s.volume;
  return p;
}

// Bilinear sample of a facet-grid field at pixel (x, y); NaN unless the four corners are
// usable.
double sample_grid(const FacetLayout& layout, const std::vector<double>& values,
                   const std::vector<std::uint8_t>& ok, double x, double y) {
  const int nx = layout.nx(), ny = layout.ny();
  if (nx < 2 || ny < 2)
    return std::numeric_limits<double>::quiet_NaN();
  const double sx = layout.centre_x[1] - layout.centre_x[0];
  const double sy = layout.centre_y[1] - layout.centre_y[0];
  const double fx = (x - layout.centre_x[0]) / sx, fy = (y - layout.centre_y[0]) / sy;
  const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
  if (ix < 0 || iy < 0 || ix >= nx - 1 || iy >= ny - 1) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double tx = fx - ix, ty = fy - iy;
  double sum = 0;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      const std::size_t k = static_cast<std::size_t>(iy + j) * nx + (ix + i);
      if (!ok[k])
        return std::numeric_limits<double>::quiet_NaN();
      sum += (i ? tx : 1 - tx) * (j ? ty : 1 - ty) * values[k];
    }
  }
  return sum;
}

std::string json_number(double v) {
  if (!std::isfinite(v))
    return "null";
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

std::string json_metrics(const Metrics& m) {
  std::ostringstream out;
  out << "{\"count\": " << m.count << ", \"coverage\": " << json_number(m.coverage)
      << ", \"bias\": " << json_number(m.bias) << ", \"rmse\": " << json_number(m.rmse)
      << ", \"mae\": " << json_number(m.mae) << ", \"nrmse\": " << json_number(m.nrmse)
      << ", \"pearson\": " << json_number(m.pearson)
      << ", \"within_2_sigma\": " << json_number(m.within_2_sigma) << "}";
  return out.str();
}

std::array<double, 8> metric_row(const Metrics& m) {
  return {static_cast<double>(m.count),
          m.coverage,
          m.bias,
          m.rmse,
          m.mae,
          m.nrmse,
          m.pearson,
          m.within_2_sigma};
}

// Mean of a metric over the stages that have it.
double mean_over(const std::vector<StageMetrics>& stages, double Metrics::*field,
                 Metrics StageMetrics::*component) {
  double sum = 0;
  int n = 0;
  for (const auto& s : stages) {
    const double v = (s.*component).*field;
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

std::string summary_json(const ComparisonSummary& summary, const fs::path& output,
                         OutputAxes axes) {
  std::ostringstream out;
  out << "{\n  \"file\": \"" << output.filename().string() << "\",\n";
  out << "  \"stages\": " << summary.stages.size() << ",\n";
  out << "  \"skipped_stages\": " << summary.skipped_stages << ",\n";
  out << "  \"units\": \"m/s\",\n  \"axes\": \"" << axes_name(axes)
      << "\",\n  \"difference\": \"measured minus simulated\",\n";
  out << "  \"mean_over_stages\": {\n";
  const std::pair<const char*, Metrics StageMetrics::*> components[] = {
      {"vx", &StageMetrics::vx}, {"vy", &StageMetrics::vy}, {"speed", &StageMetrics::speed}};
  for (std::size_t c = 0; c < 3; ++c) {
    const auto member = components[c].second;
    out << "    \"" << components[c].first
        << "\": {\"bias\": " << json_number(mean_over(summary.stages, &Metrics::bias, member))
        << ", \"rmse\": " << json_number(mean_over(summary.stages, &Metrics::rmse, member))
        << ", \"mae\": " << json_number(mean_over(summary.stages, &Metrics::mae, member))
        << ", \"nrmse\": " << json_number(mean_over(summary.stages, &Metrics::nrmse, member))
        << ", \"pearson\": " << json_number(mean_over(summary.stages, &Metrics::pearson, member))
        << ", \"coverage\": " << json_number(mean_over(summary.stages, &Metrics::coverage, member))
        << ", \"within_2_sigma\": "
        << json_number(mean_over(summary.stages, &Metrics::within_2_sigma, member)) << "}"
        << (c < 2 ? "," : "") << "\n";
  }
  out << "  },\n  \"per_stage\": [\n";
  for (std::size_t i = 0; i < summary.stages.size(); ++i) {
    const auto& s = summary.stages[i];
    out << "    {\"time\": " << json_number(s.time) << ", \"sim_time\": " << json_number(s.sim_time)
        << ", \"vx\": " << json_metrics(s.vx) << ", \"vy\": " << json_metrics(s.vy)
        << ", \"speed\": " << json_metrics(s.speed);
    if (!s.regions.empty()) {
      out << ", \"regions\": {";
      for (std::size_t r = 0; r < s.regions.size(); ++r) {
        const RegionMetrics& m = s.regions[r];
        out << (r ? ", " : "") << "\"" << m.name << "\": {\"vx\": " << json_metrics(m.vx)
            << ", \"vy\": " << json_metrics(m.vy) << ", \"speed\": " << json_metrics(m.speed)
            << "}";
      }
      out << "}";
    }
    out << "}" << (i + 1 < summary.stages.size() ? "," : "") << "\n";
  }
  out << "  ]\n}\n";
  return out.str();
}

// Snapshots are loaded as the stages need them; only the two around the current time
// are kept. Without stable ids no particle can be followed from one snapshot to the
// next, so the snapshot nearest in time stands for the instant (SimulationSeries).
class SnapshotCache {
 public:
  explicit SnapshotCache(const SimulationSeries& sim) : sim_(sim) {}
  ParticleSnapshot at(double t) {
    std::size_t k = 0;
    while (k + 2 < sim_.times.size() && sim_.times[k + 1] < t)
      ++k;
    std::size_t k1 = std::min(k + 1, sim_.times.size() - 1);
    if (!sim_.stable_ids) {
      k = k1 = std::abs(sim_.times[k1] - t) < std::abs(sim_.times[k] - t) ? k1 : k;
    }
    for (auto it = cache_.begin(); it != cache_.end();) {
      it = (it->first != k && it->first != k1) ? cache_.erase(it) : std::next(it);
    }
    for (const std::size_t i : {k, k1}) {
      if (!cache_.count(i))
        cache_.emplace(i, sim_.load(i));
    }
    if (k == k1)
      return sim_.stable_ids ? interpolate_snapshots({cache_.at(k)}, t) : cache_.at(k);
    return interpolate_snapshots({cache_.at(k), cache_.at(k1)}, t);
  }

 private:
  const SimulationSeries& sim_;
  std::map<std::size_t, ParticleSnapshot> cache_;
};

// The maps' axes in mm from the DIC run's calibration, in px for an unscaled one.
dic::PanelAxes map_axes(const dic::PhysicalParams& physical) {
  dic::PanelAxes axes;
  axes.origin_x = physical.origin_x;
  axes.origin_y = physical.origin_y;
  axes.y_up = physical.y_up;
  if (physical.scale_known && physical.metres_per_px > 0) {
    axes.units_per_px = physical.metres_per_px * 1e3;
    axes.unit = "mm";
  }
  return axes;
}

std::string percentile_name(double percent) {
  std::ostringstream text;
  text << percent << "th percentile";
  return text.str();
}

struct MapRenderer {
  const MeasurementSeries& dic;
  const MapParams& params;
  dic::GridGeometry geometry;
  double speed_max = 1, difference_max = 1;
  dic::PanelAxes axes;
  std::unique_ptr<dic::ImageSeries> images;
  cv::VideoWriter video;
  std::unique_ptr<AtomicOutput> video_out;
  std::vector<fs::path> written;

  // One row of a stage's maps: DIC | SPH on the values' scale, then DIC - SPH on the
  // differences', as two figures side by side; drawn as a picture or as vector figures.
  struct Row {
    std::array<dic::PanelData, 3> panels;
    dic::ColourScale values_scale, diff_scale;
    dic::FigureParams left, right;
  };

  Row row(const std::vector<double>& measured, const std::vector<double>& simulated,
          const std::vector<double>& difference, const std::vector<std::uint8_t>& both,
          const std::string& label, bool signed_field) const {
    Row r;
    r.values_scale = {signed_field ? dic::Colormap::diverging : dic::Colormap::viridis,
                      signed_field ? -speed_max : 0.0, speed_max};
    r.diff_scale = {dic::Colormap::diverging, -difference_max, difference_max};
    auto data = [&](const std::vector<double>& v, const std::string& title) {
      dic::PanelData d;
      d.grid = geometry;
      d.values = v;
      d.valid = both;
      d.title = title;
      return d;
    };
    r.panels = {data(measured, "DIC " + label), data(simulated, "SPH " + label),
                data(difference, "DIC - SPH " + label)};
    r.left.label = label;
    r.left.units = "m/s";
    r.left.title_height = 4;
    r.left.axes = axes;
    r.right = r.left;
    r.right.label = "difference";
    r.right.print_limits = true;
    return r;
  }

  static dic::PanelParams panel_params() {
    dic::PanelParams panel;
    panel.arrows_every = 0;
    return panel;
  }

  static cv::Mat picture(const cv::Mat& image, const Row& r) {
    const dic::PanelParams panel = panel_params();
    const cv::Mat a = dic::render_field_panel(image, r.panels[0], r.values_scale, panel);
    const cv::Mat b = dic::render_field_panel(image, r.panels[1], r.values_scale, panel);
    const cv::Mat c = dic::render_field_panel(image, r.panels[2], r.diff_scale, panel);
    cv::Mat row_image;
    cv::hconcat(dic::compose_figure({a, b}, r.values_scale, r.left),
                dic::compose_figure({c}, r.diff_scale, r.right), row_image);
    return row_image;
  }

  // The rows under a title line of kTitleHeight px, as one picture.
  static cv::Mat picture(const cv::Mat& image, const std::vector<Row>& rows,
                         const std::string& title) {
    std::vector<cv::Mat> pictures;
    for (const Row& r : rows)
      pictures.push_back(picture(image, r));
    cv::Mat figure;
    cv::vconcat(pictures, figure);
    cv::Mat titled(figure.rows + kTitleHeight, figure.cols, CV_8UC3, cv::Scalar(255, 255, 255));
    figure.copyTo(titled(cv::Rect(0, kTitleHeight, figure.cols, figure.rows)));
    cv::putText(titled, title, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, kTitleFont, cv::Scalar(0, 0, 0),
                1, cv::LINE_AA);
    return titled;
  }

  // The same page as SVG or PDF: the camera image under each colour map embedded as a
  // picture, the titles, axes, colour bars and text as vector paths.
  static void write_vector(const fs::path& path, const cv::Mat& image, const std::vector<Row>& rows,
                           const std::string& title) {
    const dic::PanelParams panel = panel_params();
    std::vector<dic::VectorFigure> figures;
    cv::Point at(0, kTitleHeight);
    int width = 0;
    for (const Row& r : rows) {
      dic::VectorFigure left{{dic::field_vector_panel(image, r.panels[0], r.values_scale, panel),
                              dic::field_vector_panel(image, r.panels[1], r.values_scale, panel)},
                             r.values_scale,
                             r.left,
                             at};
      const cv::Size left_size = dic::figure_size(left.panels[0].size, 2, r.left);
      dic::VectorFigure right{{dic::field_vector_panel(image, r.panels[2], r.diff_scale, panel)},
                              r.diff_scale,
                              r.right,
                              {at.x + left_size.width, at.y}};
      const cv::Size right_size = dic::figure_size(right.panels[0].size, 1, r.right);
      width = std::max(width, left_size.width + right_size.width);
      at.y += std::max(left_size.height, right_size.height);
      figures.push_back(std::move(left));
      figures.push_back(std::move(right));
    }
    dic::write_vector_page(path, {width, at.y}, figures, {{title, {8, 20}, kTitleFont}});
  }

  static constexpr int kTitleHeight = 28;
  static constexpr double kTitleFont = 0.55;
};

}  // namespace

const char* axes_name(OutputAxes axes) {
  return axes == OutputAxes::physical ? "physical" : "image";
}

MapFormat map_format_from_name(const std::string& name) {
  if (name == "png")
    return MapFormat::png;
  if (name == "svg")
    return MapFormat::svg;
  if (name == "pdf")
    return MapFormat::pdf;
  throw ConfigError("maps.format: '" + name + "' is not png, svg or pdf");
}

std::string map_format_name(MapFormat format) {
  return format == MapFormat::png ? "png" : format == MapFormat::svg ? "svg" : "pdf";
}

std::string map_file_name(std::size_t pair, MapFormat format) {
  char name[64];
  std::snprintf(name, sizeof name, "stage_%04zu.%s", pair, map_format_name(format).c_str());
  return name;
}

double difference_limit(const std::vector<double>& differences, double percent) {
  const double limit = dic::magnitude_percentile(
      differences, std::vector<std::uint8_t>(differences.size(), 1), percent);
  return std::isfinite(limit) && limit > 0 ? limit : 1.0;
}

namespace {

// One stage: the simulation at the stage's time on the DIC grid, the measurement with the
// region applied, and their metrics (params.filter.integration_k already the DIC's).
StageComparison compare_stage(const MeasurementSeries& dic, const SimulationSeries& sim,
                              SnapshotCache& cache, const ComparisonParams& params, std::size_t p) {
  const std::size_t n = dic.layout.size();
  const ParticleSnapshot snapshot = cache.at(stage_to_sim_time(params.alignment, dic.times[p]));
  StageComparison out;
  // Without stable ids the nearest snapshot stands for the instant: its own time is
  // the one compared.
  out.metrics.time = dic.times[p];
  out.metrics.sim_time =
      sim.stable_ids ? stage_to_sim_time(params.alignment, dic.times[p]) : snapshot.time;
  out.measured = dic.load(p);
  MeasuredStage& measured = out.measured;
  if (dic.moving) {
    out.simulated = simulate_measurement_at(particle_field(snapshot), params.alignment, dic.layout,
                                            measured.facets, params.resample, params.filter);
  } else {
    out.simulated = simulate_measurement(particle_field(snapshot), params.alignment, dic.layout,
                                         params.resample, params.filter);
  }
  // The measurement is timed by the stage clock: per simulated second its velocities are
  // 1/rate as large.
  if (params.alignment.time_rate != 1) {
    for (auto* v : {&measured.vx, &measured.vy, &measured.sigma_vx, &measured.sigma_vy}) {
      for (double& x : *v)
        x /= params.alignment.time_rate;
    }
  }
  SimulatedOnGrid& simulated = out.simulated;
  if (measured.vx.size() != n || measured.vy.size() != n || measured.usable.size() != n) {
    throw InputError(dic.name + ": stage " + std::to_string(p) + " holds " +
                     std::to_string(measured.vx.size()) + " points, the grid " + std::to_string(n));
  }
  if (!params.region.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!params.region[i])
        measured.usable[i] = simulated.covered[i] = 0;
    }
  }
  if (params.axes == OutputAxes::physical) {
    to_physical_axes(params.alignment, measured.vx, measured.vy);
    if (measured.sigma_vx.size() == n && measured.sigma_vy.size() == n)
      sigmas_to_physical_axes(params.alignment, measured.sigma_vx, measured.sigma_vy);
    to_physical_axes(params.alignment, simulated.raw_vx, simulated.raw_vy);
    to_physical_axes(params.alignment, simulated.vx, simulated.vy);
  }
  std::vector<double>& mvx = measured.vx;
  std::vector<double>& mvy = measured.vy;
  out.both.resize(n);
  std::vector<double> m_speed(n), s_speed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool usable = measured.usable[i] != 0;
    out.both[i] = usable && simulated.covered[i];
    if (!usable)
      mvx[i] = mvy[i] = 0;
    m_speed[i] = std::hypot(mvx[i], mvy[i]);
    s_speed[i] = std::hypot(simulated.vx[i], simulated.vy[i]);
  }
  // The uncertainty of the measured speed, to first order: (vx σx, vy σy)/|v|.
  const bool sigma = measured.sigma_vx.size() == n && measured.sigma_vy.size() == n;
  std::vector<double> sigma_speed(sigma ? n : 0);
  for (std::size_t i = 0; i < sigma_speed.size(); ++i)
    sigma_speed[i] =
        m_speed[i] > 0
            ? std::hypot(mvx[i] * measured.sigma_vx[i], mvy[i] * measured.sigma_vy[i]) / m_speed[i]
            : std::numeric_limits<double>::quiet_NaN();
  out.metrics.vx = compare_fields(mvx, simulated.vx, measured.usable, simulated.covered,
                                  sigma ? &measured.sigma_vx : nullptr);
  out.metrics.vy = compare_fields(mvy, simulated.vy, measured.usable, simulated.covered,
                                  sigma ? &measured.sigma_vy : nullptr);
  out.metrics.speed = compare_fields(m_speed, s_speed, measured.usable, simulated.covered,
                                     sigma ? &sigma_speed : nullptr);
  for (const NamedRegion& region : params.regions) {
    std::vector<std::uint8_t> usable(n), covered(n);
    for (std::size_t i = 0; i < n; ++i) {
      usable[i] = measured.usable[i] && region.points[i];
      covered[i] = simulated.covered[i] && region.points[i];
    }
    RegionMetrics m{region.name, {}, {}, {}};
    m.vx = compare_fields(mvx, simulated.vx, usable, covered, sigma ? &measured.sigma_vx : nullptr);
    m.vy = compare_fields(mvy, simulated.vy, usable, covered, sigma ? &measured.sigma_vy : nullptr);
    m.speed = compare_fields(m_speed, s_speed, usable, covered, sigma ? &sigma_speed : nullptr);
    out.metrics.regions.push_back(std::move(m));
  }
  return out;
}

// How stage time becomes simulated time, for messages.
std::string clock_text(const Alignment& a) {
  std::ostringstream text;
  text << "time offset " << a.time_offset << " s";
  if (a.time_rate != 1)
    text << ", time rate " << a.time_rate;
  return text.str();
}

// The stages of the measurement whose time the simulation covers.
std::vector<std::size_t> stages_in_time(const MeasurementSeries& dic, const SimulationSeries& sim,
                                        const Alignment& alignment) {
  std::vector<std::size_t> stages;
  for (std::size_t p = 0; p < dic.times.size(); ++p) {
    const double t = stage_to_sim_time(alignment, dic.times[p]);
    if (t >= sim.times.front() - 1e-12 && t <= sim.times.back() + 1e-12)
      stages.push_back(p);
  }
  return stages;
}

}  // namespace

std::vector<StageComparison> compare_stages(const MeasurementSeries& dic,
                                            const SimulationSeries& sim,
                                            const ComparisonParams& params_in,
                                            const std::vector<std::size_t>& stages) {
  ComparisonParams params = params_in;
  validate(params.alignment);
  params.filter.integration_k = dic.integration_k;
  if (sim.times.empty())
    throw InputError(sim.name + ": the simulation holds no snapshots");
  const std::vector<std::size_t> covered = stages_in_time(dic, sim, params.alignment);
  SnapshotCache cache(sim);
  std::vector<StageComparison> out;
  for (const std::size_t p : stages) {
    if (p >= dic.times.size() || !std::binary_search(covered.begin(), covered.end(), p)) {
      std::ostringstream message;
      message << dic.name << ": stage " << p;
      if (p >= dic.times.size())
        message << " is not among its " << dic.times.size() << " stages";
      else
        message << " at t = " << dic.times[p] << " s lies outside the simulation " << sim.name
                << " ([" << sim.times.front() << ", " << sim.times.back() << "] s, "
                << clock_text(params.alignment) << ")";
      throw InputError(message.str());
    }
    out.push_back(compare_stage(dic, sim, cache, params, p));
  }
  return out;
}

ComparisonSummary run_comparison(const MeasurementSeries& dic, const SimulationSeries& sim,
                                 const ComparisonParams& params_in, const fs::path& output,
                                 const std::string& config_toml) {
  ComparisonParams params = params_in;
  validate(params.alignment);
  params.filter.integration_k = dic.integration_k;
  for (const NamedRegion& region : params.regions) {
    if (region.points.size() != dic.layout.size())
      throw ConfigError("region '" + region.name + "' does not match the grid");
  }
  if (sim.times.empty())
    throw InputError(sim.name + ": the simulation holds no snapshots");
  if (dic.times.empty())
    throw InputError(dic.name + ": the measurement holds no stages");
  const FacetLayout& layout = dic.layout;
  const std::size_t n = layout.size();
  const std::size_t pairs = dic.times.size();
  // The grid point positions, row-major.
  std::vector<double> grid_x(n), grid_y(n);
  for (std::size_t i = 0; i < n; ++i) {
    grid_x[i] = layout.centre_x[i % static_cast<std::size_t>(layout.nx())];
    grid_y[i] = layout.centre_y[i / static_cast<std::size_t>(layout.nx())];
  }
  for (const auto& line : params.profiles) {
    if (line.samples < 2)
      throw ConfigError("profile '" + line.name + "': needs at least 2 samples");
  }
  // Profiles and maps are drawn on the grid's fixed pixels, which a tracked facet leaves.
  if (dic.moving) {
    const char* key = !params.profiles.empty()      ? "profiles.lines"
                      : !params.maps.folder.empty() ? "output.maps"
                      : !params.maps.video.empty()  ? "output.video"
                                                    : nullptr;
    if (key) {
      throw ConfigError(std::string(key) + ": not available for " + dic.name +
                        ", a Lagrangian result (its facets move; profiles and maps need a "
                        "fixed grid)");
    }
  }

  // The outputs are checked before the work (OutputError naming the path): a maps folder
  // under a file fails now, not after the comparison has been computed.
  if (!params.maps.folder.empty()) {
    if (params.maps.format != MapFormat::png && !dic::vector_figures_available())
      throw ConfigError(
          "maps.format = " + map_format_name(params.maps.format) + ": " +
          dic::vector_figures_missing(params.maps.folder / map_file_name(0, params.maps.format)));
    check_output_folder(params.maps.folder / map_file_name(0, params.maps.format));
  }
  if (!params.maps.video.empty())
    check_output_folder(params.maps.video);

  // Which stages the simulation covers in time.
  const std::vector<std::size_t> stages = stages_in_time(dic, sim, params.alignment);
  if (stages.empty()) {
    std::ostringstream message;
    message << "no time overlap: the DIC stages of " << dic.name << " span [" << dic.times.front()
            << ", " << dic.times.back() << "] s, the simulation " << sim.name << " spans ["
            << sim.times.front() << ", " << sim.times.back() << "] s ("
            << clock_text(params.alignment) << ")";
    throw InputError(message.str());
  }

  ComparisonSummary summary;
  summary.skipped_stages = pairs - stages.size();
  if (summary.skipped_stages > 0) {
    log::warn(summary.skipped_stages, " of ", pairs,
              " DIC stages lie outside the simulated time span and are skipped");
  }

  AtomicOutput out(output);
  try {
    h5::File file(out.temp_path(), h5::File::Mode::create);
    file.write_header("compare", compare_format_version, config_toml);
    const hid_t root = file.id();
    h5::write_attribute(root, "dic_file", dic.name);
    h5::write_attribute(root, "sph_file", sim.name);
    h5::write_attribute(root, "integration_k",
                        static_cast<std::int64_t>(params.filter.integration_k));
    h5::write_attribute(root, "axes", std::string(axes_name(params.axes)));
    // The grid's pixels in metres, where the DIC run knows its scale (profiles in mm).
    if (dic.physical.scale_known && dic.physical.metres_per_px > 0)
      h5::write_attribute(root, "metres_per_px", dic.physical.metres_per_px);
    const std::vector<hsize_t> dims{static_cast<hsize_t>(layout.ny()),
                                    static_cast<hsize_t>(layout.nx())};
    h5::write_dataset(root, "/grid/x", grid_x.data(), dims, {"px", "facet centre, column"});
    h5::write_dataset(root, "/grid/y", grid_y.data(), dims, {"px", "facet centre, row (down)"});
    write_axes(root, "/grid/x", OutputAxes::image);
    write_axes(root, "/grid/y", OutputAxes::image);
    const bool physical = params.axes == OutputAxes::physical;
    {
      std::vector<double> xm(n), ym(n);
      for (std::size_t i = 0; i < n; ++i) {
        const auto s = pixel_to_sim(params.alignment, grid_x[i], grid_y[i]);
        xm[i] = s[0];
        ym[i] = s[1];
      }
      h5::write_dataset(root, "/grid/x_m", xm.data(), dims,
                        {"m", "facet centre, the simulation's x (the alignment)"});
      h5::write_dataset(root, "/grid/y_m", ym.data(), dims,
                        {"m", "facet centre, the simulation's y (up; the alignment)"});
      write_axes(root, "/grid/x_m", OutputAxes::physical);
      write_axes(root, "/grid/y_m", OutputAxes::physical);
      // The XDMF geometry: in physical axes the simulation's, so that cmp.xmf overlays
      // the simulation's .xmf; in image axes the DIC run's physical axes, as its own file
      // has them, so that it overlays the DIC file's.
      std::vector<double> xy(2 * n);
      for (std::size_t i = 0; i < n; ++i) {
        if (physical) {
          xy[2 * i] = xm[i];
          xy[2 * i + 1] = ym[i];
        } else {
          dic::physical_position(dic.physical, grid_x[i], grid_y[i], &xy[2 * i]);
        }
      }
      h5::write_dataset(root, "/xdmf/xy", xy.data(), {dims[0], dims[1], 2},
                        {"m", physical ? "facet centre (x, y), the simulation's axes: the XDMF "
                                         "geometry"
                                       : "facet centre (x, y), the DIC run's physical axes: "
                                         "the XDMF geometry"});
    }
    std::vector<h5::Stack<float>> field_stacks;
    for (const auto& [name, long_name] : field_specs(params.axes)) {
      field_stacks.emplace_back(root, "/fields/" + name, dims, h5::Meta{"m/s", long_name});
      write_axes(root, "/fields/" + name, params.axes);
    }
    h5::Stack<std::uint8_t> both_stack(
        root, "/fields/both", dims,
        {"-", "1 where both the DIC and the SPH field cover the facet"});
    std::vector<h5::Stack<double>> metric_stacks;
    for (const char* component : {"vx", "vy", "speed"}) {
      metric_stacks.emplace_back(root, std::string("/metrics/") + component,
                                 std::vector<hsize_t>{8},
                                 h5::Meta{"m/s", std::string("agreement of ") + component +
                                                     " per stage: " + metric_columns});
      const std::string path = std::string("/metrics/") + component;
      h5::write_attribute(h5::Handle(H5Dopen2(root, path.c_str(), H5P_DEFAULT)).get(), "columns",
                          std::string(metric_columns));
      write_axes(root, path, params.axes);
    }
    // Per named region: /regions/<name>/vx, vy, speed, rows as /metrics/.
    std::vector<std::array<h5::Stack<double>, 3>> region_stacks;
    for (const NamedRegion& region : params.regions) {
      auto make = [&](const char* component) {
        const std::string path = "/regions/" + region.name + "/" + component;
        h5::Stack<double> stack(
            root, path, std::vector<hsize_t>{8},
            h5::Meta{"m/s", std::string("agreement of ") + component + " in region " + region.name +
                                " per stage: " + metric_columns});
        h5::write_attribute(h5::Handle(H5Dopen2(root, path.c_str(), H5P_DEFAULT)).get(), "columns",
                            std::string(metric_columns));
        write_axes(root, path, params.axes);
        return stack;
      };
      region_stacks.push_back({make("vx"), make("vy"), make("speed")});
    }
    struct ProfileStacks {
      h5::Stack<double> dic, sph;
    };
    std::vector<ProfileStacks> profile_stacks;
    for (const auto& line : params.profiles) {
      std::vector<double> xy;
      for (int k = 0; k < line.samples; ++k) {
        const double s = static_cast<double>(k) / (line.samples - 1);
        xy.push_back(line.x0 + s * (line.x1 - line.x0));
        xy.push_back(line.y0 + s * (line.y1 - line.y0));
      }
      const std::string base = "/profiles/" + line.name;
      h5::write_dataset(root, base + "/xy", xy.data(), {static_cast<hsize_t>(line.samples), 2},
                        {"px", "sample positions along the line (x, y)"});
      const std::vector<hsize_t> pdims{static_cast<hsize_t>(line.samples)};
      profile_stacks.push_back(
          {h5::Stack<double>(root, base + "/dic_speed", pdims,
                             {"m/s", "measured speed along the line"}),
           h5::Stack<double>(root, base + "/sph_speed", pdims,
                             {"m/s", "simulated speed (filtered) along the line"})});
    }
    // Where a moving measurement's points stood at each stage.
    std::vector<h5::Stack<double>> position_stacks;
    if (dic.moving) {
      position_stacks.emplace_back(root, "/fields/x", dims,
                                   h5::Meta{"px", "compared position of the facet, column"});
      position_stacks.emplace_back(root, "/fields/y", dims,
                                   h5::Meta{"px", "compared position of the facet, row (down)"});
      position_stacks.emplace_back(
          root, "/fields/x_m", dims,
          h5::Meta{"m", "compared position of the facet, the simulation's x (the alignment)"});
      position_stacks.emplace_back(
          root, "/fields/y_m", dims,
          h5::Meta{"m", "compared position of the facet, the simulation's y (up; the alignment)"});
      for (const char* name : {"x", "y"})
        write_axes(root, std::string("/fields/") + name, OutputAxes::image);
      for (const char* name : {"x_m", "y_m"})
        write_axes(root, std::string("/fields/") + name, OutputAxes::physical);
    }
    h5::Stack<double> sim_time_stack(root, "/stages/sim_time", {},
                                     {"s", "simulation time compared"});
    h5::Stack<std::int64_t> pair_stack(root, "/stages/dic_pair", {},
                                       {"-", "pair index in the DIC file"});
    h5::Stack<double> time_stack(root, "/stages/time", {}, {"s", "DIC stage time"});

    SnapshotCache cache(sim);
    Progress progress("compare", static_cast<std::int64_t>(stages.size()), "stages");
    bool any_overlap = false;
    for (const std::size_t p : stages) {
      if (interrupt_requested())
        throw Interrupted("interrupted: no comparison file was written");
      StageComparison compared = compare_stage(dic, sim, cache, params, p);
      const StageMetrics& stage = compared.metrics;
      const double sim_t = stage.sim_time;
      const SimulatedOnGrid& simulated = compared.simulated;
      const MeasuredStage& measured = compared.measured;
      const std::vector<std::uint8_t>& both = compared.both;
      const std::vector<double>& mvx = measured.vx;
      const std::vector<double>& mvy = measured.vy;
      std::vector<double> diff_x(n), diff_y(n), m_speed(n), s_speed(n), diff_speed(n);
      for (std::size_t i = 0; i < n; ++i) {
        diff_x[i] = both[i] ? mvx[i] - simulated.vx[i] : 0;
        diff_y[i] = both[i] ? mvy[i] - simulated.vy[i] : 0;
        m_speed[i] = std::hypot(mvx[i], mvy[i]);
        s_speed[i] = std::hypot(simulated.vx[i], simulated.vy[i]);
        diff_speed[i] = both[i] ? m_speed[i] - s_speed[i] : 0;
        any_overlap = any_overlap || both[i];
      }
      summary.stages.push_back(stage);

      const std::vector<const std::vector<double>*> values{
          &mvx,          &mvy,    &simulated.raw_vx, &simulated.raw_vy, &simulated.vx,
          &simulated.vy, &diff_x, &diff_y,           &diff_speed};
      std::vector<float> buffer(n);
      for (std::size_t f = 0; f < values.size(); ++f) {
        for (std::size_t i = 0; i < n; ++i)
          buffer[i] = static_cast<float>((*values[f])[i]);
        field_stacks[f].append(buffer.data());
      }
      both_stack.append(both.data());
      {
        const float nan = std::numeric_limits<float>::quiet_NaN();
        // Image y down to the DIC run's physical axes; physical components stay as they are.
        const double flip = !physical && dic.physical.y_up ? -1.0 : 1.0;
        std::vector<float> xyz(3 * n);
        const std::string group = xdmf::viewer_group("", summary.stages.size() - 1) + "/";
        auto append_viewer = [&](std::size_t k, const std::vector<double>& vx,
                                 const std::vector<double>& vy, auto&& shown) {
          for (std::size_t i = 0; i < n; ++i) {
            const bool show = shown(i);
            xyz[3 * i] = show ? static_cast<float>(vx[i]) : nan;
            xyz[3 * i + 1] = show ? static_cast<float>(flip * vy[i]) : nan;
            xyz[3 * i + 2] = show ? 0.0f : nan;
          }
          h5::write_dataset(root, group + std::string(kViewerVectors[k]), xyz.data(),
                            {dims[0], dims[1], 3},
                            {"m/s", std::string(kViewerVectors[k]) +
                                        (physical ? " (x, y, 0), the simulation's axes"
                                                  : " (x, y, 0), the DIC run's physical axes") +
                                        ", NaN where not covered"});
        };
        if (dic.moving) {
          const double nan_m = std::numeric_limits<double>::quiet_NaN();
          std::vector<double> px = measured.facets.x, py = measured.facets.y, xm(n), ym(n),
                              xy(2 * n);
          for (std::size_t i = 0; i < n; ++i) {
            const bool known = std::isfinite(px[i]) && std::isfinite(py[i]);
            const auto at = known ? pixel_to_sim(params.alignment, px[i], py[i])
                                  : std::array<double, 2>{nan_m, nan_m};
            xm[i] = at[0];
            ym[i] = at[1];
            // A viewer's bounds do not survive a NaN node: a facet without a position
            // stays at its reference position there (its vectors are NaN).
            const double gx = known ? px[i] : grid_x[i], gy = known ? py[i] : grid_y[i];
            if (physical) {
              const auto q = pixel_to_sim(params.alignment, gx, gy);
              xy[2 * i] = q[0];
              xy[2 * i + 1] = q[1];
            } else {
              dic::physical_position(dic.physical, gx, gy, &xy[2 * i]);
            }
          }
          position_stacks[0].append(px.data());
          position_stacks[1].append(py.data());
          position_stacks[2].append(xm.data());
          position_stacks[3].append(ym.data());
          h5::write_dataset(root, group + "xy", xy.data(), {dims[0], dims[1], 2},
                            {"m",
                             "compared position (x, y) of the facet at this stage: the XDMF "
                             "geometry; the reference position where it has none"});
        }
        append_viewer(0, mvx, mvy, [&](std::size_t i) { return measured.usable[i] != 0; });
        append_viewer(1, simulated.vx, simulated.vy,
                      [&](std::size_t i) { return static_cast<bool>(simulated.covered[i]); });
        append_viewer(2, diff_x, diff_y, [&](std::size_t i) { return both[i] != 0; });
        h5::write_dataset(root, group + std::string("both"), both.data(), dims,
                          {"-", "1 where both the DIC and the SPH field cover the facet"});
      }
      for (std::size_t c = 0; c < 3; ++c) {
        const Metrics& m = c == 0 ? stage.vx : c == 1 ? stage.vy : stage.speed;
        const auto row = metric_row(m);
        metric_stacks[c].append(row.data());
      }
      for (std::size_t r = 0; r < region_stacks.size(); ++r) {
        const RegionMetrics& m = stage.regions[r];
        for (std::size_t c = 0; c < 3; ++c) {
          const auto row = metric_row(c == 0 ? m.vx : c == 1 ? m.vy : m.speed);
          region_stacks[r][c].append(row.data());
        }
      }
      for (std::size_t l = 0; l < params.profiles.size(); ++l) {
        const auto& line = params.profiles[l];
        std::vector<double> dic_line(static_cast<std::size_t>(line.samples)),
            sph_line(dic_line.size());
        for (int k = 0; k < line.samples; ++k) {
          const double s = static_cast<double>(k) / (line.samples - 1);
          const double x = line.x0 + s * (line.x1 - line.x0), y = line.y0 + s * (line.y1 - line.y0);
          dic_line[static_cast<std::size_t>(k)] = sample_grid(layout, m_speed, both, x, y);
          sph_line[static_cast<std::size_t>(k)] = sample_grid(layout, s_speed, both, x, y);
        }
        profile_stacks[l].dic.append(dic_line.data());
        profile_stacks[l].sph.append(sph_line.data());
      }
      sim_time_stack.append(&sim_t);
      const auto pair_index =
          dic.file_stages.empty() ? static_cast<std::int64_t>(p) : dic.file_stages[p];
      pair_stack.append(&pair_index);
      time_stack.append(&stage.time);
      progress.advance();
    }
    if (!any_overlap) {
      throw InputError("no spatial overlap: no DIC facet of " + dic.name +
                       " lies in the simulated material of " + sim.name +
                       " (check the alignment: scale, origin, y direction)");
    }
    h5::write_attribute(root, "complete", std::int64_t{1});
    file.close();
  } catch (const Error& error) {
    out.rethrow_named(error);
  }

  // Maps, with colour limits fixed over the series (read back from the finished file).
  if (!params.maps.folder.empty() || !params.maps.video.empty()) {
    h5::File file(out.temp_path(), h5::File::Mode::read);
    MapRenderer maps{dic, params.maps, {}, 1, 1, map_axes(dic.physical), nullptr, {}, nullptr, {}};
    maps.geometry.nx = layout.nx();
    maps.geometry.ny = layout.ny();
    maps.geometry.x0 = layout.centre_x.front();
    maps.geometry.y0 = layout.centre_y.front();
    maps.geometry.step_x = layout.nx() > 1 ? layout.centre_x[1] - layout.centre_x[0] : 1;
    maps.geometry.step_y = layout.ny() > 1 ? layout.centre_y[1] - layout.centre_y[0] : 1;
    double speed_max = 0;
    std::vector<double> differences;
    for (std::size_t s = 0; s < summary.stages.size(); ++s) {
      const auto both = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/both", s).data;
      for (const char* name : {"dic_vx", "dic_vy", "sph_vx", "sph_vy"}) {
        const auto v =
            h5::read_stack_entry<float>(file.id(), std::string("/fields/") + name, s).data;
        for (std::size_t i = 0; i < n; ++i) {
          if (both[i])
            speed_max = std::max(speed_max, std::abs(static_cast<double>(v[i])));
        }
      }
      for (const char* name : {"diff_vx", "diff_vy", "diff_speed"}) {
        const auto v =
            h5::read_stack_entry<float>(file.id(), std::string("/fields/") + name, s).data;
        for (std::size_t i = 0; i < n; ++i) {
          if (both[i])
            differences.push_back(static_cast<double>(v[i]));
        }
      }
    }
    maps.speed_max = params.maps.speed_max.value_or(speed_max > 0 ? speed_max * 1.5 : 1.0);
    maps.difference_max = params.maps.difference_max.value_or(
        difference_limit(differences, params.maps.difference_percentile));
    log::info("compare maps: differences on +-", maps.difference_max, " m/s (",
              params.maps.difference_max
                  ? std::string("maps.difference_max")
                  : percentile_name(params.maps.difference_percentile) + " of |DIC - SPH|",
              ")");
    if (dic.images) {
      try {
        maps.images = std::make_unique<dic::ImageSeries>(*dic.images);
      } catch (const Error& error) {
        log::warn("maps are drawn without the camera image: ", error.what());
      }
    }
    const cv::Size image_size(static_cast<int>(layout.centre_x.back() + layout.facet_width),
                              static_cast<int>(layout.centre_y.back() + layout.facet_height));
    for (std::size_t s = 0; s < summary.stages.size(); ++s) {
      auto read = [&](const char* name) {
        const auto v =
            h5::read_stack_entry<float>(file.id(), std::string("/fields/") + name, s).data;
        return std::vector<double>(v.begin(), v.end());
      };
      const auto both = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/both", s).data;
      const auto pair = static_cast<std::size_t>(
          h5::read_stack_entry<std::int64_t>(file.id(), "/stages/dic_pair", s).data[0]);
      cv::Mat image;
      if (maps.images) {
        const int frame = pair < dic.frame_a.size() ? static_cast<int>(dic.frame_a[pair]) : -1;
        if (frame >= 0 && frame < maps.images->size())
          image = maps.images->read(frame);
      }
      if (image.empty())
        image = cv::Mat(image_size, CV_32F, cv::Scalar(128));
      const auto mvx = read("dic_vx"), mvy = read("dic_vy"), svx = read("sph_vx"),
                 svy = read("sph_vy");
      std::vector<double> ms(n), ss(n);
      for (std::size_t i = 0; i < n; ++i) {
        ms[i] = std::hypot(mvx[i], mvy[i]);
        ss[i] = std::hypot(svx[i], svy[i]);
      }
      const std::vector<MapRenderer::Row> rows{
          maps.row(mvx, svx, read("diff_vx"), both, "vx", true),
          maps.row(mvy, svy, read("diff_vy"), both, y_label(params.axes), true),
          maps.row(ms, ss, read("diff_speed"), both, "|v|", false)};
      std::ostringstream title;
      title.precision(4);
      // Short enough for the narrowest maps: the rule that chose the limits in a word.
      title << "stage " << pair << ", t = " << summary.stages[s].time * 1e3 << " ms (sim. "
            << summary.stages[s].sim_time * 1e3 << " ms), vy RMSE " << summary.stages[s].vy.rmse
            << " m/s, differences +-" << maps.difference_max << " m/s ("
            << (params.maps.difference_max ? std::string("fixed")
                                           : percentile_name(params.maps.difference_percentile))
            << ")";
      const bool vector = params.maps.format != MapFormat::png;
      cv::Mat titled;
      if (!vector || !params.maps.video.empty())
        titled = MapRenderer::picture(image, rows, title.str());
      if (!params.maps.folder.empty()) {
        const fs::path path = params.maps.folder / map_file_name(pair, params.maps.format);
        if (vector) {
          MapRenderer::write_vector(path, image, rows, title.str());
        } else {
          AtomicOutput png(path);
          if (!cv::imwrite(png.temp_path().string(), titled, {cv::IMWRITE_PNG_COMPRESSION, 6}))
            throw OutputError("cannot write map '" + path.string() + "'");
          png.commit();
        }
        summary.maps.push_back(path);
      }
      if (!params.maps.video.empty()) {
        if (!maps.video.isOpened()) {
          maps.video_out = std::make_unique<AtomicOutput>(params.maps.video);
          const std::string ext = params.maps.video.extension().string();
          const int fourcc = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                           : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
          maps.video.open(maps.video_out->temp_path().string(), cv::CAP_FFMPEG, fourcc,
                          params.maps.video_fps, titled.size(), true);
          if (!maps.video.isOpened()) {
            throw OutputError("cannot open video '" + params.maps.video.string() + "' for writing");
          }
        }
        maps.video.write(titled);
      }
    }
    if (maps.video.isOpened()) {
      maps.video.release();
      maps.video_out->commit();
      summary.maps.push_back(params.maps.video);
    }
  }

  out.commit();

  if (is_device_or_pipe(output))
    return summary;  // no sidecar or summary beside a device

  // XDMF sidecar of the comparison grid, once the file it points into is in place.
  {
    std::vector<xdmf::Grid> grids;
    const std::vector<unsigned long long> dims{static_cast<unsigned long long>(layout.ny()),
                                               static_cast<unsigned long long>(layout.nx())};
    for (std::size_t s = 0; s < summary.stages.size(); ++s) {
      const std::string group = xdmf::viewer_group("", s) + "/";
      xdmf::Grid grid;
      grid.time = summary.stages[s].time;
      grid.nx = dims[1];
      grid.ny = dims[0];
      grid.geometry = {
          dic.moving ? group + "xy" : std::string("/xdmf/xy"), {dims[0], dims[1], 2}, "Float", 8};
      for (const char* name : kViewerVectors) {
        grid.attributes.push_back({name,
                                   xdmf::Attribute::Type::vector,
                                   xdmf::Attribute::Center::node,
                                   {group + std::string(name), {dims[0], dims[1], 3}}});
      }
      grid.attributes.push_back({"both",
                                 xdmf::Attribute::Type::scalar,
                                 xdmf::Attribute::Center::node,
                                 {group + std::string("both"), dims, "UChar", 1}});
      grids.push_back(std::move(grid));
    }
    fs::path xmf = output;
    xmf.replace_extension(".xmf");
    xdmf::write_time_series(xmf, output.filename().string(), grids);
  }
  fs::path json = output;
  json.replace_extension(".json");
  write_text_file_atomic(json, summary_json(summary, output, params.axes));
  return summary;
}

std::vector<std::uint8_t> region_from_box(const Alignment& alignment, const FacetLayout& layout,
                                          double x0, double y0, double x1, double y1) {
  std::vector<std::uint8_t> region;
  region.reserve(layout.size());
  for (int iy = 0; iy < layout.ny(); ++iy) {
    for (int ix = 0; ix < layout.nx(); ++ix) {
      const auto p = pixel_to_sim(alignment, layout.centre_x[static_cast<std::size_t>(ix)],
                                  layout.centre_y[static_cast<std::size_t>(iy)]);
      region.push_back(p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1);
    }
  }
  return region;
}

std::vector<std::uint8_t> region_from_mask(const fs::path& mask, const FacetLayout& layout) {
  const cv::Mat pixels = dic::load_mask(mask, cv::Size());
  std::vector<std::uint8_t> region;
  region.reserve(layout.size());
  for (int iy = 0; iy < layout.ny(); ++iy) {
    for (int ix = 0; ix < layout.nx(); ++ix) {
      const auto col = static_cast<int>(std::lround(layout.centre_x[static_cast<std::size_t>(ix)]));
      const auto row = static_cast<int>(std::lround(layout.centre_y[static_cast<std::size_t>(iy)]));
      if (col < 0 || row < 0 || col >= pixels.cols || row >= pixels.rows) {
        throw InputError("region mask '" + mask.string() + "' is " + std::to_string(pixels.cols) +
                         " x " + std::to_string(pixels.rows) +
                         " px and does not reach the grid point (" + std::to_string(col) + ", " +
                         std::to_string(row) + ") px");
      }
      region.push_back(pixels.at<std::uint8_t>(row, col) != 0);
    }
  }
  return region;
}

}  // namespace grainflow::compare
