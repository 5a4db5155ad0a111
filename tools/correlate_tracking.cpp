#include "correlate_tracking.h"

#include <filesystem>
#include <iostream>
#include <optional>

#include "grainflow/common/error.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/dic/fft_correlator.h"
#include "grainflow/dic/lagrangian.h"
#include "grainflow/dic/tracking_file.h"

namespace grainflow::tools {

namespace fs = std::filesystem;

void add_tracking_keys(config::Schema& s) {
  s.choice("analysis.mode", "eulerian", {"eulerian", "lagrangian"},
           "eulerian: velocity on the fixed grid from frame pairs; lagrangian: facets follow "
           "the material from the first frame (paper A)")
      .cli_alias = "--mode";
  s.choice("tracking.scope", "facet", {"facet", "field"},
           "Reference updates per facet, or for the whole field at once");
  auto& zncc = s.real("tracking.update_zncc", 0.9,
                      "A facet's reference moves to the current stage below this correlation");
  zncc.min = -1;
  zncc.max = 1;
  auto& strain = s.real("tracking.update_strain", 0.1,
                        "... or above this distortion from the reference (largest principal "
                        "Green-Lagrange strain of the facet's warp)");
  strain.min = 0;
  strain.min_exclusive = true;
  s.integer("tracking.update_every", 0, "... or every N stages (0: off)").min = 0;
  auto& fraction = s.real("tracking.update_fraction", 0.05,
                          "Field scope: share of tracked facets that must ask for an update");
  fraction.min = 0;
  fraction.min_exclusive = true;
  fraction.max = 1;
  auto& references = s.integer("tracking.max_references", 16,
                               "Reference images kept at once (the oldest facets move on)");
  references.min = 1;
  references.max = 1024;
  s.boolean("tracking.recover", true,
            "Rebuild lost facets from their overlapping tracked neighbours (flagged recovered)");
  s.integer("tracking.recover_min_neighbours", 3, "Tracked neighbours a recovery needs").min = 3;
  auto& residual = s.real("tracking.recover_max_residual", 0.1,
                          "Largest RMS of the neighbours' positions about their affine fit for "
                          "a recovery (neighbours across a shear band do not fit one)",
                          "px");
  residual.min = 0;
  residual.min_exclusive = true;
  s.choice("tracking.strain", "fit", {"fit", "icgn"},
           "Strain from a plane fit of the tracked positions (strain.half_window) or from each "
           "facet's IC-GN deformation");
  s.boolean("tracking.seed", false,
            "Seed new facets (a new generation) into material no tracked facet covers: "
            "material entering the view, regions whose facets were lost");
  s.integer("tracking.seed_every", 10, "Look for uncovered material every N stages").min = 1;
  auto& gap = s.real("tracking.seed_gap", 1.0,
                     "A site is uncovered when no tracked material point lies within this many "
                     "grid steps in x and y");
  gap.min = 0.5;
  gap.max = 100;
  auto& every = s.integer("run.checkpoint_every", 10,
                          "Lagrangian mode: save the tracking state every N stages, from which "
                          "--resume continues a killed run");
  every.min = 1;
  s.integer("tracking.seed_min_facets", 10,
            "Fewer uncovered sites than this wait for the next look")
      .min = 1;
}

bool lagrangian_mode(const config::Config& c) {
  return c.string("analysis.mode") == "lagrangian";
}

namespace {

dic::TrackingParams tracking_params(const config::Config& c) {
  dic::TrackingParams t;
  t.scope = dic::tracking_scope_from_name(c.string("tracking.scope"));
  t.update_zncc = c.real("tracking.update_zncc");
  t.update_strain = c.real("tracking.update_strain");
  t.update_every = static_cast<int>(c.integer("tracking.update_every"));
  t.update_fraction = c.real("tracking.update_fraction");
  t.max_references = static_cast<int>(c.integer("tracking.max_references"));
  t.recover = c.boolean("tracking.recover");
  t.recover_min_neighbours = static_cast<int>(c.integer("tracking.recover_min_neighbours"));
  t.recover_max_residual = c.real("tracking.recover_max_residual");
  t.strain_source = dic::strain_source_from_name(c.string("tracking.strain"));
  t.seed = c.boolean("tracking.seed");
  t.seed_every = static_cast<int>(c.integer("tracking.seed_every"));
  t.seed_gap = c.real("tracking.seed_gap");
  t.seed_min_facets = static_cast<int>(c.integer("tracking.seed_min_facets"));
  return t;
}

}  // namespace

void run_tracking(const config::Config& c, dic::ImageSeries& series, const dic::FacetGrid& grid,
                  const dic::CorrelationParams& correlation, const dic::PhysicalParams& physical,
                  const dic::StrainParams& strain, const std::vector<std::string>& run_only_keys) {
  if (correlation.refinement != dic::Refinement::icgn)
    c.fail("refine.method", "the Lagrangian mode needs icgn (it tracks the facet's shape)");
  if (c.string("pairs.scheme") != "sliding" || c.integer("pairs.delta") != 1)
    c.fail("pairs.scheme", "the Lagrangian mode tracks every frame; use input.stride to skip");
  if (series.size() < 2)
    throw InputError(c.string("input.images") + ": tracking needs at least two frames");
  const dic::TrackingParams tracking = tracking_params(c);

  const fs::path output = c.string("output.file");
  dic::TrackingFileInfo info;
  info.config_toml = c.to_toml();
  info.images = c.string("input.images");
  info.physical = physical;
  info.tracking = tracking;
  info.compress = c.boolean("output.compress");
  const auto stages = static_cast<std::size_t>(series.size());

  // A resumed run goes on from the tracker's last saved state, with the first run's FFT
  // plans restored before the tracker makes its own.
  std::optional<dic::TrackingResultWriter> writer;
  std::optional<dic::TrackerCheckpoint> saved;
  const auto checkpoint_every = static_cast<std::size_t>(c.integer("run.checkpoint_every"));
  if (c.boolean("run.resume") && fs::exists(output)) {
    writer.emplace(dic::TrackingResultWriter::resume(output, grid, info, {&c, run_only_keys, {}}));
    if (writer->complete()) {
      std::cout << output.string() << " is complete (" << writer->stages_written()
                << " stages): nothing to resume\n";
      return;
    }
    if (!fs::exists(dic::TrackingResultWriter::state_path(output)) &&
        writer->stages_written() <= checkpoint_every) {
      // Stopped before its first checkpoint (or while writing it): nothing to go on from,
      // so the run starts again into the same file, as an Eulerian run without a finished
      // pair does. With more stages than that, a missing state was lost, not never made,
      // and saved_state() says so.
      log::info(output.string(), ": stopped before its first checkpoint (",
                writer->stages_written(), " stages); tracking again from the first frame");
      writer.reset();
    } else {
      saved = writer->saved_state();
      if (static_cast<std::size_t>(saved->stages) > stages) {
        throw InputError(output.string() + " holds " + std::to_string(saved->stages) +
                         " stages, this run has " + std::to_string(stages) +
                         " frames: the image series changed");
      }
      writer->rewind(static_cast<std::size_t>(saved->stages));
    }
  }
  dic::LagrangianTracker tracker(grid, correlation, tracking, physical, strain);
  // The tracker's FFT search plan (made with the wisdom imported by the caller) for the
  // next run.
  if (const fs::path wisdom = c.string("run.fft_wisdom"); !wisdom.empty())
    dic::export_fft_wisdom_file(wisdom);
  if (!writer) {
    info.fft_wisdom = dic::export_fft_wisdom();
    writer.emplace(output, grid, info);
  }
  const std::size_t first = saved ? static_cast<std::size_t>(saved->stages) : 0;
  if (saved)
    tracker.resume(*saved, [&](int position) { return series.read(position); });
  const bool csv = c.boolean("output.csv");

  log::info("correlate (Lagrangian): ", stages, " frames of ", series.frame_size().width, "x",
            series.frame_size().height, " px, ", grid.nx(), "x", grid.ny(), " facets (",
            grid.active_count(), " active), reference updates per ",
            dic::tracking_scope_name(tracking.scope),
            first > 0 ? ", resumed after stage " + std::to_string(first - 1) : std::string());
  Progress progress("track", static_cast<std::int64_t>(stages - first), "stages");
  std::int64_t updates = 0, seeded = 0;
  dic::TrackedStage stage;
  for (std::size_t k = first; k < stages; ++k) {
    if (interrupt_requested()) {
      if (k > 0)
        writer->checkpoint(tracker.checkpoint());
      throw Interrupted("interrupted after " + std::to_string(k) + " stages; " + output.string() +
                        " holds them (--resume goes on)");
    }
    const cv::Mat frame = series.read(static_cast<int>(k));
    stage = k == 0 ? tracker.start(frame, 0) : tracker.track(frame, static_cast<int>(k));
    writer->append(stage);
    if (csv)
      dic::write_stage_csv(dic::stage_csv_path(output, k), stage, dic::velocity_unit(physical));
    if ((k + 1) % checkpoint_every == 0 && k + 1 < stages)
      writer->checkpoint(tracker.checkpoint());
    updates += stage.reference_updates;
    seeded += stage.seeded_facets;
    progress.update(static_cast<std::int64_t>(k + 1 - first),
                    std::to_string(stage.count_all(dic::FacetStatus::valid)) + " tracked");
  }
  writer->finish();
  progress.finish();
  std::cout << "wrote " << output.string() << " (" << writer->stages_written() << " stages, ";
  if (first > 0)
    std::cout << stages - first << " of them now, ";
  std::cout << grid.nx() << "x" << grid.ny() << " facets; at the last stage "
            << stage.count_all(dic::FacetStatus::valid) << " tracked, "
            << stage.count_all(dic::FacetStatus::recovered) << " recovered, "
            << stage.count_all(dic::FacetStatus::lost) << " lost";
  if (tracking.seed) {
    std::cout << " in " << stage.generations.size() + 1 << " generations; " << seeded
              << " facets seeded" << (first > 0 ? " in the stages tracked now" : "");
  }
  std::cout << "; " << updates << " reference updates" << (first > 0 ? " in them" : "") << ")";
  if (!writer->xdmf_path().empty())
    std::cout << " and " << writer->xdmf_path().string();
  std::cout << "\n";
}

}  // namespace grainflow::tools
