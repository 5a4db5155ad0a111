#pragma once
// A DIC result (kind "dic", result_reader.h) written in the formats other tools
// load, in physical axes and the run's own units (m, s, m/s and 1/s; px and frames where
// the run was correlated without a scale or a frame rate: result_reader's physical()):
//   csv      one row per facet, `time` and `stage` columns, units in brackets in the
//            header (PIVlab style); one file per stage when the output is a printf
//            pattern, else one long file of every stage
//   tecplot  ASCII: TITLE, VARIABLES, one POINT zone per stage with I, J and
//            SOLUTIONTIME (DaVis, PIVlab and Ncorr users load these); a printf pattern
//            makes one file (one zone) per stage
//   mat      MATLAB v7.3 (an HDF5 file behind a 512-byte MATLAB header): ny x nx grids,
//            ny x nx x N fields, N x 1 stage vectors, a `units` struct of char arrays
//   vtk      a ParaView collection NAME.pvd of one XML UnstructuredGrid NAME_NNNN.vtu per
//            stage (quads between the facet centres, base64 binary arrays)
// Displacements u, v are converted to the length unit in physical axes like vx, vy (v
// flips sign with y_axis = up); sigma_u, sigma_v likewise. Facets whose status is not
// valid, replaced or recovered carry NaN (or, CSV only, no row); status is kept. A
// Lagrangian result adds where each material point is at the stage (x, y; x0, y0 at
// stage 0) and its strains; its seeded generations are not written.
// docs/formats.md, "Exports".
//
// Every file is written under a temporary name and renamed only once all of them are
// complete, so a failed export leaves none of them behind.
//
// Threading: reads the result through its reader (HDF5); one export at a time.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "grainflow/dic/result_reader.h"

namespace grainflow::dic {

enum class ExportFormat { csv, tecplot, mat, vtk };

// "csv", "tecplot", "mat", "vtk"; ConfigError naming the text otherwise.
ExportFormat parse_export_format(const std::string& name);
// From the output's extension: .csv/.txt, .dat/.tec, .mat, .pvd; nothing otherwise.
std::optional<ExportFormat> export_format_of(const std::string& output);

struct ExportParams {
  ExportFormat format = ExportFormat::csv;
  // A file, or for csv and tecplot a printf pattern numbered by stage ("v_%04d.csv").
  std::string output;
  std::optional<std::size_t> stage;  // only this stage (0-based); every stage when empty
  bool omit_invalid = false;         // csv: leave the rows of unusable facets out
};

// The files an export writes, for the check against its input before anything is opened.
// ConfigError naming the output or the stage: a stage beyond the result's, a pattern for
// a format that writes one file, `omit_invalid` for a grid format, a VTK output not
// named .pvd. InputError naming the file for a result without stages or with seeded
// facet generations (not exported yet).
std::vector<std::filesystem::path> export_outputs(const DicResultReader& result,
                                                  const ExportParams& params);

struct ExportSummary {
  std::vector<std::filesystem::path> files;  // as export_outputs()
  std::size_t stages = 0;
};

// Writes the export (OutputError naming the file that cannot be written).
ExportSummary export_result(const DicResultReader& result, const ExportParams& params);

}  // namespace grainflow::dic
