#pragma once
// The result file of a Lagrangian run: kind "dic" with the root attribute mode =
// "lagrangian" (layout in docs/formats.md). The grid holds the facets' reference
// positions; each stage appends the current positions, the accumulated displacement,
// deformation gradient, strains, velocity, strain rate, status and reference stage to
// extendible stacks and flushes, so a killed run keeps every finished stage; every few
// stages the tracker's state goes to a file beside it, from which a killed run resumes
// (the stages after that checkpoint are tracked again). The XDMF
// sidecar gives ParaView the deforming grid: its node coordinates are the current
// positions of each stage (lost facets stay where they were last seen; filter them out by
// their status). Seeded generations (lagrangian.h) get their own group,
// /generations/<id>, with the same grid and field datasets, from the stage they were
// seeded at to the last stage they were tracked; the XDMF shows them as further meshes
// of those stages.
//
// Threading: HDF5 is not thread-safe; use a writer from one thread.

#include <filesystem>
#include <memory>
#include <string>

#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/lagrangian.h"
#include "grainflow/dic/result_file.h"

namespace grainflow::dic {

struct TrackingFileInfo {
  std::string config_toml;  // the resolved configuration, stored in the file
  std::string images;       // the image series as given
  PhysicalParams physical;
  TrackingParams tracking;
  bool compress = false;
  std::string fft_wisdom;  // the FFT plans of the run (export_fft_wisdom), kept for resume
};

class TrackingResultWriter {
 public:
  // Creates `path` (and its folder) and writes the grid. OutputError naming the file.
  TrackingResultWriter(const std::filesystem::path& path, const FacetGrid& grid,
                       const TrackingFileInfo& info);
  ~TrackingResultWriter();
  TrackingResultWriter(const TrackingResultWriter&) = delete;
  TrackingResultWriter& operator=(const TrackingResultWriter&) = delete;

  // Reopens `path`, written by an earlier run of this configuration that did not finish,
  // with the checks of DicResultWriter::resume (kind and format, a Lagrangian result,
  // configuration up to check.run_only_keys, grid). Changes nothing: when complete() is
  // false, saved_state() is the tracker's last checkpoint and rewind() cuts the file
  // back to it.
  static TrackingResultWriter resume(const std::filesystem::path& path, const FacetGrid& grid,
                                     const TrackingFileInfo& info, const ResumeCheck& check);
  TrackingResultWriter(TrackingResultWriter&&) noexcept;
  TrackingResultWriter& operator=(TrackingResultWriter&&) noexcept;
  bool complete() const;
  // The state of the last checkpoint() (InputError naming the state file when there is
  // none or it belongs to another run).
  TrackerCheckpoint saved_state() const;
  // Keeps the first `stages` stages (generations seeded later are removed), marks the
  // file resumed and restores the first run's FFT plans.
  void rewind(std::size_t stages);

  // Appends one stage, flushes, rewrites the XDMF sidecar.
  void append(const TrackedStage& stage);
  // Saves the tracker's state after the last appended stage (state.stages is set here)
  // to state_path(), atomically: a killed run resumes from the last one.
  void checkpoint(TrackerCheckpoint state);
  // Marks the file complete (root attribute `complete` = 1), removes the saved state.
  void finish();
  std::size_t stages_written() const;
  const std::filesystem::path& xdmf_path() const;
  // "run_state.h5" next to "run.h5": the tracker's last checkpoint while the run lasts.
  static std::filesystem::path state_path(const std::filesystem::path& result_path);

 private:
  struct Impl;
  explicit TrackingResultWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Writes one stage as CSV (atomically), a row per facet of every generation, with the
// header "x0 [px], y0 [px], x [px], y [px], ux [px], uy [px], exx [-], eyy [-], exy [-],
// vx [m/s], vy [m/s], zncc [-], reference [-], status [-], generation [-]" (the
// velocities in `velocity_units`, velocity_unit() of the run); undefined values are "nan".
void write_stage_csv(const std::filesystem::path& path, const TrackedStage& stage,
                     const std::string& velocity_units = "m/s");

// "run_stage_0007.csv" next to "run.h5" for stage 7.
std::filesystem::path stage_csv_path(const std::filesystem::path& result_path, std::size_t stage);

}  // namespace grainflow::dic
