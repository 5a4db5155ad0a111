#include "grainflow/dic/eulerian.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "grainflow/common/error.h"

namespace grainflow::dic {

PairingParams::Scheme pairing_scheme_from_name(const std::string& name) {
  if (name == "sliding")
    return PairingParams::Scheme::sliding;
  if (name == "disjoint")
    return PairingParams::Scheme::disjoint;
  if (name == "fixed")
    return PairingParams::Scheme::fixed;
  throw ConfigError("unknown pairing scheme '" + name + "' (choose sliding, disjoint or fixed)");
}

std::string pairing_scheme_name(PairingParams::Scheme scheme) {
  switch (scheme) {
    case PairingParams::Scheme::sliding:
      return "sliding";
    case PairingParams::Scheme::disjoint:
      return "disjoint";
    case PairingParams::Scheme::fixed:
      return "fixed";
  }
  return "sliding";
}

std::vector<FramePair> make_pairs(int frame_count, const PairingParams& params) {
  if (params.delta < 1) {
    throw ConfigError("pair spacing " + std::to_string(params.delta) + ": must be at least 1");
  }
  std::vector<FramePair> pairs;
  switch (params.scheme) {
    case PairingParams::Scheme::sliding:
      for (int a = 0; a + params.delta < frame_count; ++a)
        pairs.push_back({a, a + params.delta});
      break;
    case PairingParams::Scheme::disjoint:
      for (int a = 0; a + params.delta < frame_count; a += params.delta + 1) {
        pairs.push_back({a, a + params.delta});
      }
      break;
    case PairingParams::Scheme::fixed:
      if (params.reference < 0 || params.reference >= frame_count) {
        throw ConfigError("reference frame " + std::to_string(params.reference) +
                          ": the series has " + std::to_string(frame_count) + " frames");
      }
      // Every frame a multiple of delta away, before the reference too (a negative dt
      // gives the velocity its right sign).
      for (int b = params.reference % params.delta; b < frame_count; b += params.delta) {
        if (b != params.reference)
          pairs.push_back({params.reference, b});
      }
      break;
  }
  if (pairs.empty()) {
    throw ConfigError("no frame pair: the series has " + std::to_string(frame_count) +
                      " frame(s), a pair needs frames " + std::to_string(params.delta) + " apart");
  }
  return pairs;
}

void physical_coordinates(const FacetGrid& grid, const PhysicalParams& physical,
                          std::vector<double>& x_m, std::vector<double>& y_m) {
  x_m.resize(grid.size());
  y_m.resize(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    x_m[i] = (grid.centre_x(i) - physical.origin_x) * physical.metres_per_px;
    const double dy = (grid.centre_y(i) - physical.origin_y) * physical.metres_per_px;
    y_m[i] = physical.y_up ? -dy : dy;
  }
}

Kinematics kinematics(const Field& field, const FacetGrid& grid, const FramePair& pair,
                      const PhysicalParams& physical, const StrainParams& strain) {
  Kinematics k;
  if (physical.frame_times.empty()) {
    const double frame_dt = physical.stride / physical.fps;
    k.dt = (pair.second - pair.first) * frame_dt;
    k.time = physical.start_time + 0.5 * (pair.first + pair.second) * frame_dt;
  } else {
    k.dt = frame_interval(physical, pair.first, pair.second);
    k.time = 0.5 * (frame_time(physical, pair.first) + frame_time(physical, pair.second));
  }
  const double to_velocity = physical.metres_per_px / k.dt;
  k.vx.resize(field.size());
  k.vy.resize(field.size());
  k.sigma_vx.resize(field.size());
  k.sigma_vy.resize(field.size());
  std::vector<std::uint8_t> usable(field.size());
  for (std::size_t i = 0; i < field.size(); ++i) {
    k.vx[i] = field.u[i] * to_velocity;
    k.vy[i] = (physical.y_up ? -field.v[i] : field.v[i]) * to_velocity;
    k.sigma_vx[i] = field.sigma_u[i] * std::abs(to_velocity);
    k.sigma_vy[i] = field.sigma_v[i] * std::abs(to_velocity);
    usable[i] = field.usable(i) ? 1 : 0;
  }
  std::vector<double> x_m, y_m;
  physical_coordinates(grid, physical, x_m, y_m);
  k.strain = fit_strain(field.nx, field.ny, x_m, y_m, k.vx, k.vy, usable, strain);
  return k;
}

namespace {
// The pairs of `series`; a series that makes none is named in the message.
std::vector<FramePair> pairs_of(const ImageSeries& series, const PairingParams& pairing) {
  try {
    return make_pairs(series.size(), pairing);
  } catch (const ConfigError& error) {
    throw ConfigError("image series from '" + series.name(0) + "': " + error.what());
  }
}
}  // namespace

struct EulerianAnalysis::Frame {
  int position = 0;
  cv::Mat image;
  std::unique_ptr<BsplineImage> spline;
};

std::string length_unit(const PhysicalParams& physical) {
  return physical.scale_known ? "m" : "px";
}
std::string time_unit(const PhysicalParams& physical) {
  return physical.fps_known ? "s" : "frame";
}
std::string velocity_unit(const PhysicalParams& physical) {
  return length_unit(physical) + "/" + time_unit(physical);
}
std::string rate_unit(const PhysicalParams& physical) {
  return "1/" + time_unit(physical);
}

double frame_time(const PhysicalParams& physical, int position) {
  if (physical.frame_times.empty())
    return physical.start_time + position * physical.stride / physical.fps;
  assert(position >= 0 && static_cast<std::size_t>(position) < physical.frame_times.size());
  return physical.start_time +
         (physical.frame_times[static_cast<std::size_t>(position)] - physical.frame_times.front());
}

double frame_interval(const PhysicalParams& physical, int a, int b) {
  if (physical.frame_times.empty())
    return (b - a) * physical.stride / physical.fps;
  assert(a >= 0 && b >= 0 &&
         static_cast<std::size_t>(std::max(a, b)) < physical.frame_times.size());
  // The stamps' own difference, not that of two times offset by start_time, which would
  // round away digits of a microsecond interval an hour after the trigger.
  return physical.frame_times[static_cast<std::size_t>(b)] -
         physical.frame_times[static_cast<std::size_t>(a)];
}

std::string clock_name(const PhysicalParams& physical) {
  return physical.frame_times.empty() ? "frame rate" : "time stamps";
}

void physical_position(const PhysicalParams& physical, double x, double y, double* xy) {
  xy[0] = (x - physical.origin_x) * physical.metres_per_px;
  const double dy = (y - physical.origin_y) * physical.metres_per_px;
  xy[1] = physical.y_up ? -dy : dy;
}

EulerianAnalysis::EulerianAnalysis(ImageSeries& series, const FacetGrid& grid,
                                   const CorrelationParams& params, const PairingParams& pairing,
                                   const PhysicalParams& physical, const StrainParams& strain)
    : series_(series),
      grid_(grid),
      correlator_(grid, params),
      pairs_(pairs_of(series, pairing)),
      physical_(physical),
      strain_(strain),
      splines_(params.refinement == Refinement::icgn) {
  if (!(physical.fps > 0))
    throw ConfigError("frame rate must be positive");
  if (!(physical.metres_per_px > 0))
    throw ConfigError("scale must be positive");
  if (!physical.frame_times.empty() &&
      physical.frame_times.size() != static_cast<std::size_t>(series.size())) {
    throw ConfigError("image series from '" + series.name(0) +
                      "': " + std::to_string(physical.frame_times.size()) + " frame times for " +
                      std::to_string(series.size()) + " frames");
  }
  frame(pairs_.front().first);
  frame(pairs_.front().second);
}

EulerianAnalysis::~EulerianAnalysis() = default;

std::shared_ptr<const EulerianAnalysis::Frame> EulerianAnalysis::frame(int position) {
  // Least recently used last out: sliding pairs reuse one frame, fixed pairs the
  // reference, so two frames suffice.
  for (auto it = cache_.begin(); it != cache_.end(); ++it) {
    if ((*it)->position == position) {
      auto hit = *it;
      cache_.erase(it);
      cache_.push_back(hit);
      return hit;
    }
  }
  auto made = std::make_shared<Frame>();
  made->position = position;
  made->image = series_.read(position);
  if (splines_)
    made->spline = std::make_unique<BsplineImage>(made->image);
  if (cache_.size() >= 2)
    cache_.erase(cache_.begin());
  cache_.push_back(made);
  return made;
}

PairResult EulerianAnalysis::run(std::size_t index) {
  PairResult result;
  result.pair = pairs_.at(index);
  const auto a = frame(result.pair.first);
  const auto b = frame(result.pair.second);
  result.field = correlator_.correlate(a->image, b->image, a->spline.get(), b->spline.get());
  result.kinematics = kinematics(result.field, grid_, result.pair, physical_, strain_);
  return result;
}

}  // namespace grainflow::dic
