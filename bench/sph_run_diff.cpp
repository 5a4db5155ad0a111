// How far two SPH runs of one scenario differ (stiffness scaled against unscaled, one
// Courant number against another, one resolution against another): at every snapshot
// time the two files share, both runs' velocities are resampled onto one grid (the
// Shepard sum of compare/resample.h, masked where the kernel sum is below 1/2) and
// compared where both have material. Prints one row per shared time; never fails on a
// difference.
//
//   sph_run_diff A.h5 B.h5 [--cell METRES] [--h METRES] [--box X0,X1,Y0,Y1]
//
// --cell is the grid step (default: the larger of the two runs' smoothing lengths),
// --h the resampling smoothing length (default: the same larger h, so that a coarse
// and a fine run are compared at the coarse run's resolution), --box the region
// compared (default: all the material of both runs) [m].
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>
#include <vector>

#include "grainflow/compare/simulation_file.h"

using namespace grainflow::compare;

namespace {

ParticleField field_of(const ParticleSnapshot& s) {
  return {s.x, s.y, s.vx, s.vy, s.volume};
}

struct Bounds {
  double x0 = std::numeric_limits<double>::max(), y0 = x0;
  double x1 = -x0, y1 = -x0;
  void add(const ParticleSnapshot& s) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
};

int run(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: sph_run_diff A.h5 B.h5 [--cell METRES] [--h METRES] [--box X0,X1,Y0,Y1]\n");
    return 2;
  }
  const SimulationSeries a = open_simulation(argv[1]), b = open_simulation(argv[2]);
  double cell = std::max(a.smoothing_length, b.smoothing_length), h = cell;
  std::optional<Bounds> region;
  for (int k = 3; k + 1 < argc; k += 2) {
    if (std::strcmp(argv[k], "--cell") == 0) {
      cell = std::atof(argv[k + 1]);
    } else if (std::strcmp(argv[k], "--h") == 0) {
      h = std::atof(argv[k + 1]);
    } else if (std::strcmp(argv[k], "--box") == 0) {
      Bounds r;
      if (std::sscanf(argv[k + 1], "%lf,%lf,%lf,%lf", &r.x0, &r.x1, &r.y0, &r.y1) != 4 ||
          !(r.x1 > r.x0) || !(r.y1 > r.y0)) {
        std::fprintf(stderr, "sph_run_diff: --box needs X0,X1,Y0,Y1 with X1 > X0, Y1 > Y0\n");
        return 2;
      }
      region = r;
    } else {
      std::fprintf(stderr, "sph_run_diff: unknown option %s\n", argv[k]);
      return 2;
    }
  }
  if (!(cell > 0.0) || !(h > 0.0)) {
    std::fprintf(stderr, "sph_run_diff: --cell and --h must be positive\n");
    return 2;
  }
  ResampleParams rp;
  rp.smoothing_length = h;
  std::printf("# A = %s, B = %s, grid step %.4g m, resampling h %.4g m\n", argv[1], argv[2], cell,
              h);
  std::printf("# t in A, t in B [s], cells with material in A, in B, in both, in one only / in either [-], "
              "RMS |v| of B [m/s], RMS |vA - vB| [m/s], ratio [-], largest fall speed A, B [m/s]\n");
  // A snapshot is written at the first step past its time, so two runs with different
  // steps write theirs up to a step apart: the nearest of B's within a tenth of A's
  // snapshot interval is taken as the same instant.
  double interval = std::numeric_limits<double>::max();
  for (std::size_t i = 1; i < a.times.size(); ++i)
    interval = std::min(interval, a.times[i] - a.times[i - 1]);
  for (std::size_t i = 0; i < a.times.size(); ++i) {
    const auto match = std::min_element(b.times.begin(), b.times.end(), [&](double s, double t) {
      return std::abs(s - a.times[i]) < std::abs(t - a.times[i]);
    });
    if (match == b.times.end() || std::abs(*match - a.times[i]) > 0.1 * interval)
      continue;
    const ParticleSnapshot sa = a.load(i);
    const ParticleSnapshot sb = b.load(static_cast<std::size_t>(match - b.times.begin()));
    Bounds box;
    box.add(sa);
    box.add(sb);
    if (region)
      box = *region;
    const auto nx = static_cast<std::size_t>(std::ceil((box.x1 - box.x0) / cell)) + 1;
    const auto ny = static_cast<std::size_t>(std::ceil((box.y1 - box.y0) / cell)) + 1;
    std::vector<double> qx, qy;
    qx.reserve(nx * ny);
    qy.reserve(nx * ny);
    for (std::size_t r = 0; r < ny; ++r)
      for (std::size_t c = 0; c < nx; ++c) {
        qx.push_back(box.x0 + static_cast<double>(c) * cell);
        qy.push_back(box.y0 + static_cast<double>(r) * cell);
      }
    const PointSamples pa = resample(field_of(sa), qx, qy, rp);
    const PointSamples pb = resample(field_of(sb), qx, qy, rp);
    std::size_t in_a = 0, in_b = 0, both = 0;
    double speed2 = 0.0, diff2 = 0.0, fall_a = 0.0, fall_b = 0.0;
    for (std::size_t q = 0; q < qx.size(); ++q) {
      in_a += pa.covered[q];
      in_b += pb.covered[q];
      if (pa.covered[q])
        fall_a = std::max(fall_a, -pa.vy[q]);
      if (pb.covered[q])
        fall_b = std::max(fall_b, -pb.vy[q]);
      if (!pa.covered[q] || !pb.covered[q])
        continue;
      ++both;
      speed2 += pb.vx[q] * pb.vx[q] + pb.vy[q] * pb.vy[q];
      diff2 += std::pow(pa.vx[q] - pb.vx[q], 2) + std::pow(pa.vy[q] - pb.vy[q], 2);
    }
    const double either = static_cast<double>(in_a + in_b - both);
    const double n = static_cast<double>(std::max<std::size_t>(both, 1));
    const double rms_speed = std::sqrt(speed2 / n), rms_diff = std::sqrt(diff2 / n);
    std::printf("%.4f, %.4f, %zu, %zu, %zu, %.4f, %.4g, %.4g, %.3f, %.4g, %.4g\n", a.times[i], *match, in_a,
                in_b, both, either > 0.0 ? (either - static_cast<double>(both)) / either : 0.0,
                rms_speed, rms_diff, rms_speed > 0.0 ? rms_diff / rms_speed : 0.0, fall_a,
                fall_b);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph_run_diff: %s\n", e.what());
    return 1;
  }
}
