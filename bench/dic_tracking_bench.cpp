// Stages per second of the Lagrangian mode on the geometry of paper A's test 8 (table 2:
// the 100 mm/s fill shoe, 25x25 px facets at step 1 over a 420x268 px facet field, 2000
// frames/s): a synthetic speckle series of that field moving at 0.5 px/frame with a
// shear across it, tracked with 1 and 2 threads, and the Eulerian mode (sliding pairs,
// same facets, IC-GN) over the same frames as the peer measured in the same run.
// Rendering the frames is not timed. Prints figures; never fails on a time.
// --split-limit PX turns the split-facet test on in both modes (validation.split_limit),
// to measure what it costs against a run without it.
//
//   OMP_PROC_BIND=true OMP_PLACES=cores build/bench/dic_tracking_bench [stages]
//       [--split-limit PX]

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/core.hpp>

#include "bench_clock.h"
#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/lagrangian.h"
#include "grainflow/dic/motion.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"
#include "grainflow/dic/tracking_file.h"

using namespace grainflow::dic;
using namespace grainflow::bench;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  int stages = 8;
  double split_limit = 0.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--split-limit") == 0 && i + 1 < argc)
      split_limit = std::atof(argv[++i]);
    else if (argv[i][0] != '-')
      stages = std::max(2, std::atoi(argv[i]));
    else {
      std::fprintf(stderr, "dic_tracking_bench: unknown option %s ([stages] --split-limit PX)\n",
                   argv[i]);
      return 2;
    }
  }
  // The facet field with a 50 px margin of material around it.
  constexpr int field_w = 420, field_h = 268, margin = 50;
  constexpr int width = field_w + 2 * margin, height = field_h + 2 * margin;
  SpeckleParams sp;
  sp.width = width;
  sp.height = height;
  sp.radius_min = 1.5;
  sp.radius_max = 3.0;
  sp.seed = 3;
  const SpecklePattern pattern(sp);
  MotionParams mp;
  mp.type = MotionParams::Type::affine;
  // A drift of 0.5 px/frame at mid-height with a shear across the field: 0.77 px/frame at
  // the top row of facets, 0.23 px/frame at the bottom one.
  mp.centre_x = 0.5 * width;
  mp.centre_y = 0.5 * height + 250;
  mp.dudy = -0.002;
  const Motion motion(mp);
  CameraParams camera;
  camera.width = width;
  camera.height = height;
  camera.noise_sigma = 0.005;
  std::vector<cv::Mat> frames;
  for (int n = 0; n < stages; ++n) {
    cv::Mat f;
    render_frame(pattern, motion, n, camera).convertTo(f, CV_32F);
    frames.push_back(f);
  }

  FacetGridParams gp;
  gp.facet_width = gp.facet_height = 25;
  gp.step_x = gp.step_y = 1;
  gp.roi = cv::Rect(margin, margin, field_w, field_h);
  const FacetGrid grid(cv::Size(width, height), gp);
  CorrelationParams cp;
  cp.search_margin = 8;
  cp.validation.split_limit = split_limit;
  PhysicalParams physical;
  physical.fps = 2000;
  physical.metres_per_px = 1e-4;
  std::printf(
      "paper A test 8: %dx%d px facet field, 25x25 px facets at step 1: %zu facets, %d "
      "stages, split-facet test %s\n",
      field_w, field_h, grid.active_count(), stages,
      split_limit > 0 ? (std::to_string(split_limit) + " px").c_str() : "off");

  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    LagrangianTracker tracker(grid, cp, TrackingParams{}, physical, StrainParams{});
    const auto start = Clock::now();
    const double cpu_start = cpu_seconds();
    TrackedStage last = tracker.start(frames[0], 0);
    for (int n = 1; n < stages; ++n)
      last = tracker.track(frames[static_cast<std::size_t>(n)], n);
    const double lagrangian = seconds_since(start);
    const double lagrangian_cpu = cpu_seconds() - cpu_start;

    // What --resume costs: the tracker's state saved as the CLI saves it every
    // run.checkpoint_every stages (HDF5 beside a result file, written atomically).
    const fs::path folder = fs::temp_directory_path() / ("grainflow_tracking_bench_" +
                                                         std::to_string(::getpid()));
    double checkpoint_s = 0;
    std::uintmax_t checkpoint_bytes = 0;
    {
      TrackingFileInfo info;
      info.physical = physical;
      TrackingResultWriter writer(folder / "bench.h5", grid, info);
      writer.append(last);
      const auto c_start = Clock::now();
      writer.checkpoint(tracker.checkpoint());
      checkpoint_s = seconds_since(c_start);
      checkpoint_bytes = fs::file_size(TrackingResultWriter::state_path(folder / "bench.h5"));
    }
    fs::remove_all(folder);

    const PairCorrelator eulerian(grid, cp);
    const auto e_start = Clock::now();
    const double e_cpu_start = cpu_seconds();
    for (int n = 1; n < stages; ++n) {
      const Field field = eulerian.correlate(frames[static_cast<std::size_t>(n - 1)],
                                             frames[static_cast<std::size_t>(n)]);
      (void)field;
    }
    const double eulerian_s = seconds_since(e_start);
    const double eulerian_cpu = cpu_seconds() - e_cpu_start;
    const double per_stage = lagrangian / (stages - 1);
    std::printf(
        "%d thread(s): Lagrangian %.3f stages/s (%.0f facets/s; per CPU-second %.3f "
        "stages, %.0f facets), %zu valid at the end; Eulerian %.3f pairs/s (per "
        "CPU-second %.3f); Lagrangian/Eulerian CPU time %.2f; saving the tracking state "
        "%.2f s (%.1f MiB); peak memory %.0f MiB\n",
        threads, 1.0 / per_stage, static_cast<double>(grid.active_count()) / per_stage,
        (stages - 1) / lagrangian_cpu,
        static_cast<double>(grid.active_count()) * (stages - 1) / lagrangian_cpu,
        last.count(FacetStatus::valid), (stages - 1) / eulerian_s, (stages - 1) / eulerian_cpu,
        lagrangian_cpu / eulerian_cpu, checkpoint_s,
        static_cast<double>(checkpoint_bytes) / (1024.0 * 1024.0), peak_memory_mib());
  }
  return 0;
}
