// Facets per second of the DIC pipeline on synthetic speckle pairs, with 1 and 2 threads,
// and the same facets through OpenCV's matchTemplate (TM_CCOEFF_NORMED, same search
// window) with the same 3-point Gaussian fit as the in-process peer. Everything a pair
// costs is timed: FFT planning (first pair), correlation, B-spline coefficients and
// reference gradients for IC-GN, validation. Prints figures; never fails on a time.
//
// Pin the threads for stable figures:
//   OMP_PROC_BIND=true OMP_PLACES=cores build/bench/dic_bench
// Options (for profiling one part): --case 32|64|33 (one case), --threads 1|2 (one
// thread count), --repeats N (pairs per figure), --shape first|second|auto (IC-GN's shape
// function, icgn.h; first by default), --split-limit PX (the split-facet test of
// validation.h; 0, off, by default).

#include <omp.h>
#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_clock.h"
#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/fft_correlator.h"
#include "grainflow/dic/subpixel.h"
#include "grainflow/dic/synth.h"

using namespace grainflow::dic;
using namespace grainflow::bench;

namespace {

struct Rate {
  double wall = 0, cpu = 0;  // facets per wall-clock second, per CPU second
};

struct Pair {
  cv::Mat reference, target;
};

Pair render_pair(int width, int height) {
  SpeckleParams speckle;
  speckle.width = width;
  speckle.height = height;
  speckle.seed = 3;
  const SpecklePattern pattern(speckle);
  MotionParams motion;
  motion.ux = 0.37;
  motion.uy = -0.21;
  CameraParams camera;
  camera.width = width;
  camera.height = height;
  camera.noise_sigma = 0.01;
  Pair pair;
  render_frame(pattern, Motion(motion), 0, camera).convertTo(pair.reference, CV_32F);
  render_frame(pattern, Motion(motion), 1, camera).convertTo(pair.target, CV_32F);
  return pair;
}

// Facets/s of the pipeline over `repeats` pairs, a PairCorrelator built for every pair
// inside the timing. FFTW plans are made once per window size for the process; that
// one-time cost is measured separately (planning_seconds).
Rate pipeline_rate(const Pair& pair, const FacetGrid& grid, const CorrelationParams& params,
                   int repeats, double* mean_error) {
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
  Field field;
  for (int r = 0; r < repeats; ++r) {
    const PairCorrelator correlator(grid, params);
    field = correlator.correlate(pair.reference, pair.target);
  }
  const double elapsed = seconds_since(start), cpu = cpu_seconds() - cpu_start;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (!field.usable(i))
      continue;
    sum += std::abs(field.u[i] - 0.37) + std::abs(field.v[i] + 0.21);
    ++n;
  }
  *mean_error = n > 0 ? sum / (2.0 * static_cast<double>(n)) : 0.0;
  const double facets = static_cast<double>(grid.active_count()) * repeats;
  return {facets / elapsed, facets / cpu};
}

// The peer: per facet, matchTemplate over the same (w + 2m) x (h + 2m) window, the integer
// maximum, the same 3-point Gaussian fit.
Rate opencv_rate(const Pair& pair, const FacetGrid& grid, int margin, int repeats,
                 double* mean_error) {
  const int fw = grid.params().facet_width, fh = grid.params().facet_height;
  const auto count = static_cast<std::ptrdiff_t>(grid.size());
  std::vector<double> u(grid.size()), v(grid.size());
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
  for (int r = 0; r < repeats; ++r) {
#pragma omp parallel
    {
      cv::Mat result;
#pragma omp for schedule(dynamic, 8)
      for (std::ptrdiff_t i = 0; i < count; ++i) {
        const int x0 = static_cast<int>(grid.centre_x(i) - 0.5 * (fw - 1));
        const int y0 = static_cast<int>(grid.centre_y(i) - 0.5 * (fh - 1));
        const int wx = std::clamp(x0 - margin, 0, pair.target.cols - fw - 2 * margin);
        const int wy = std::clamp(y0 - margin, 0, pair.target.rows - fh - 2 * margin);
        cv::matchTemplate(pair.target(cv::Rect(wx, wy, fw + 2 * margin, fh + 2 * margin)),
                          pair.reference(cv::Rect(x0, y0, fw, fh)), result, cv::TM_CCOEFF_NORMED);
        cv::Point best;
        cv::minMaxLoc(result, nullptr, nullptr, nullptr, &best);
        std::array<double, 2> offset{0, 0};
        if (best.x > 0 && best.y > 0 && best.x < result.cols - 1 && best.y < result.rows - 1) {
          std::array<std::array<double, 3>, 3> c{};
          for (int j = 0; j < 3; ++j) {
            for (int k = 0; k < 3; ++k)
              c[j][k] = result.at<float>(best.y + j - 1, best.x + k - 1);
          }
          offset = subpixel_offset(SubpixelMethod::gaussian, c);
        }
        u[i] = wx + best.x - x0 + offset[0];
        v[i] = wy + best.y - y0 + offset[1];
      }
    }
  }
  const double elapsed = seconds_since(start), cpu = cpu_seconds() - cpu_start;
  double sum = 0;
  for (std::size_t i = 0; i < grid.size(); ++i)
    sum += std::abs(u[i] - 0.37) + std::abs(v[i] + 0.21);
  *mean_error = sum / (2.0 * static_cast<double>(grid.size()));
  const double facets = static_cast<double>(grid.size()) * repeats;
  return {facets / elapsed, facets / cpu};
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five;
  in >> one >> five;
  return one + " " + five;
}

// Wall-clock seconds of the first PairCorrelator of a window size: FFTW_MEASURE planning.
double planning_seconds(const FacetGrid& grid, const CorrelationParams& params) {
  const auto start = Clock::now();
  const PairCorrelator correlator(grid, params);
  return seconds_since(start);
}

struct Case {
  std::string name;
  int width, height, facet, step, margin;
};

}  // namespace

int main(int argc, char** argv) {
  int only_case = 0, only_threads = 0, repeats_option = 0;
  ShapeFunction shape = ShapeFunction::first;
  double split_limit = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const int value = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--shape") == 0) {
      try {
        shape = shape_function_from_name(argv[i + 1]);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "dic_bench: --shape: %s\n", e.what());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--split-limit") == 0) {
      split_limit = std::atof(argv[i + 1]);
    } else if (std::strcmp(argv[i], "--case") == 0) {
      only_case = value;
    } else if (std::strcmp(argv[i], "--threads") == 0) {
      only_threads = value;
    } else if (std::strcmp(argv[i], "--repeats") == 0) {
      repeats_option = value;
    } else {
      std::fprintf(stderr,
                   "dic_bench: unknown option %s (--case, --threads, --repeats, --shape, "
                   "--split-limit)\n",
                   argv[i]);
      return 2;
    }
  }
  cv::setNumThreads(1);  // the peer is parallelised over facets like the pipeline
  const Case cases[] = {
      {"32x32 step 16, 512x512", 512, 512, 32, 16, 4},
      {"64x64 step 16, 512x512", 512, 512, 64, 16, 4},
      {"33x33 step 2, 900x280", 900, 280, 33, 2, 4},
  };
  std::printf(
      "grainflow DIC benchmark: facets per second per image pair (planning, splines,\n"
      "gradients and validation included); mean |error| against the true shift\n"
      "(0.37, -0.21) px with 1 %% noise. Search margin 4 px in every case.\n\n");
  std::printf("%-24s %7s %-22s %7s %10s %12s %10s\n", "case", "facets", "method", "threads",
              "facets/s", "facets/CPU-s", "|err| px");
  for (const Case& c : cases) {
    if (only_case != 0 && only_case != c.facet)
      continue;
    const Pair pair = render_pair(c.width, c.height);
    FacetGridParams gp;
    gp.facet_width = gp.facet_height = c.facet;
    gp.step_x = gp.step_y = c.step;
    const FacetGrid grid(cv::Size(c.width, c.height), gp);
    // Enough pairs that the first one's costs (the first touch of each thread's buffers)
    // weigh as they do in a series of pairs; they are counted all the same.
    const int repeats = repeats_option > 0 ? repeats_option : grid.size() > 20000 ? 2 : 50;
    CorrelationParams planning;
    planning.search_margin = c.margin;
    std::printf("%-24s FFTW planning of the %dx%d window, once per process: %.3f s\n",
                c.name.c_str(), search_window_size(c.facet, c.margin),
                search_window_size(c.facet, c.margin), planning_seconds(grid, planning));
    for (int threads : {1, 2}) {
      if (only_threads != 0 && only_threads != threads)
        continue;
      omp_set_num_threads(threads);
      CorrelationParams fft;
      fft.search_margin = c.margin;
      fft.refinement = Refinement::none;
      CorrelationParams icgn = fft;
      icgn.refinement = Refinement::icgn;
      icgn.icgn.shape_function = shape;
      icgn.validation.split_limit = split_limit;
      double e_fft = 0, e_icgn = 0, e_cv = 0;
      const Rate r_fft = pipeline_rate(pair, grid, fft, repeats, &e_fft);
      const Rate r_icgn = pipeline_rate(pair, grid, icgn, repeats, &e_icgn);
      const Rate r_cv = opencv_rate(pair, grid, c.margin, repeats, &e_cv);
      auto row = [&](const char* name, const char* method, const Rate& r, double e) {
        std::printf("%-24s %7zu %-22s %7d %10.0f %12.0f %10.5f", name, grid.size(), method, threads,
                    r.wall, r.cpu, e);
      };
      row(c.name.c_str(), "FFT-CC + Gaussian", r_fft, e_fft);
      std::printf("\n");
      const std::string icgn_name =
          (shape == ShapeFunction::first ? "FFT-CC + IC-GN"
                                         : "FFT-CC + IC-GN " + shape_function_name(shape)) +
          (split_limit > 0 ? " split" : "");
      row("", icgn_name.c_str(), r_icgn, e_icgn);
      std::printf("\n");
      row("", "matchTemplate + Gauss", r_cv, e_cv);
      std::printf("   FFT-CC/peer %.2fx (CPU %.2fx)\n", r_fft.wall / r_cv.wall,
                  r_fft.cpu / r_cv.cpu);
    }
  }
  std::printf("\npeak resident memory: %.1f MiB\n", peak_memory_mib());
  std::printf("load average at the end (other processes share the cores): %s\n",
              load_average().c_str());
  return 0;
}
