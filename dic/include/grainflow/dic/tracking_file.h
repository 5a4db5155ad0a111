#pragma once
// The result file of a Lagrangian run: kind "dic" with the root attribute mode =
// "lagrangian" (layout in docs/formats.md). The grid holds the facets' reference
// positions; each stage appends the current positions, the accumulated displacement,
// deformation gradient, strains, velocity, strain rate, status and reference stage to
// extendible stacks and flushes, so a killed run keeps every finished stage. The XDMF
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

namespace grainflow::dic {

struct TrackingFileInfo {
  std::string config_toml;  // the resolved configuration, stored in the file
  std::string images;       // the image series as given
  PhysicalParams physical;
  TrackingParams tracking;
  bool compress = false;
};

class TrackingResultWriter {
 public:
  // Creates `path` (and its folder) and writes the grid. OutputError naming the file.
  TrackingResultWriter(const std::filesystem::path& path, const FacetGrid& grid,
                       const TrackingFileInfo& info);
  ~TrackingResultWriter();
  TrackingResultWriter(const TrackingResultWriter&) = delete;
  TrackingResultWriter& operator=(const TrackingResultWriter&) = delete;

  // Appends one stage, flushes, rewrites the XDMF sidecar.
  void append(const TrackedStage& stage);
  // Marks the file complete (root attribute `complete` = 1) and closes it.
  void finish();
  std::size_t stages_written() const;
  const std::filesystem::path& xdmf_path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes one stage as CSV (atomically), a row per facet of every generation, with the
// header "x0 [px], y0 [px], x [px], y [px], ux [px], uy [px], exx [-], eyy [-], exy [-],
// vx [m/s], vy [m/s], zncc [-], reference [-], status [-], generation [-]"; undefined
// values are "nan".
void write_stage_csv(const std::filesystem::path& path, const TrackedStage& stage);

// "run_stage_0007.csv" next to "run.h5" for stage 7.
std::filesystem::path stage_csv_path(const std::filesystem::path& result_path, std::size_t stage);

}  // namespace grainflow::dic
