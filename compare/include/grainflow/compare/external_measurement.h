#pragma once
// Vector fields measured by other DIC/PIV tools, one file per stage, as the comparison's
// MeasurementSeries: a delimited text table with a header row (CSV/TXT: PIVlab, OpenPIV,
// DICe's solution files, grainflow's own `--csv` pair files) or a Tecplot ASCII file
// (DaVis, PIVlab), or PIVlab's MAT-file export (one file holding every frame, or one file
// per frame; read with libmatio; `mat_fields` picks its original, filtered or smoothed
// vectors, and its typevector marks the masked ones), or Ncorr's saved analysis (a MAT
// file holding data_dic_save: a moving measurement, its points fixed in the reference
// image, each stage the motion from one image to the next at the points' mid-positions;
// measurement.h; `times` then holds the reference image's time first). Read:
//   x, y                      the grid point, on a regular grid (missing points unusable)
//   vx, vy   or   u, v        velocity, or displacement between the two frames of a pair
//   valid / isvalid           optional: 0 marks an unusable vector
//   status                    optional: grainflow's facet codes (0, 5, 7 usable)
//   sigma_vx, sigma_vy  or  sigma_u, sigma_v
//                             optional: the vectors' standard uncertainty, in their unit
// DICe's files (SUBSET_ID, COORDINATE_X/Y, DISPLACEMENT_X/Y, SIGMA) are px in image axes by
// definition, SIGMA the uncertainty of both components, −1 where a point failed.
// Column names are matched in any case; a unit in brackets after the name ("x [mm]",
// "vx (m/s)") is the column's unit, otherwise `units` (coordinates) or `vector_units`
// (vectors) is: nothing is guessed, as DaVis writes x in mm beside Vx in m/s. A vector in
// a length unit (px, mm, m, px/frame) is a displacement over one frame interval and needs
// `fps`; px needs `scale`. NaN vectors are unusable. docs/formats.md, "Data from other
// tools".
//
// The grid becomes image pixels (x right, y down): px coordinates are taken as they are
// (y flipped when the file's y points up); mm or m coordinates are mapped onto pixels of
// one eighth of the grid step, so that the window average of the simulated field has 8 x 8
// samples per vector, with `physical` holding the map back, so the default alignment puts
// the simulation's origin at the file's origin with the file's y direction.
//
// Threading: loads read the files; any thread, one load at a time.

#include <optional>
#include <string>
#include <vector>

#include "grainflow/compare/measurement.h"

namespace grainflow::compare {

enum class LengthUnit { unknown, px, mm, m };

struct ExternalMeasurementParams {
  LengthUnit units = LengthUnit::unknown;  // of x, y where the header names no unit
  // Of the vectors where the header names no unit: m/s, mm/s, px/s (velocities) or m, mm,
  // px (displacements); empty: the header must say.
  std::string vector_units;
  std::optional<bool> y_up;  // the file's y axis (coordinates and vectors)
  // The columns to read, x, y, vector x, vector y, where the names above do not pick them
  // (grainflow's pair CSV holds u, v [px] in image axes beside vx, vy in physical axes).
  std::vector<std::string> columns;
  std::optional<double> scale;     // [m/px], for px values
  std::optional<double> fps;       // [1/s], for displacement columns
  std::vector<double> times;       // stage times [s], one per file, or
  std::optional<double> interval;  // the time between stages [s] from
  double start_time = 0;           // the first stage's [s]
  std::optional<double> window;    // what one vector averages, in the file's
                                   // coordinate unit (default: the grid step)
  // MAT files: PIVlab's "original", "filtered" (the default) or "smoothed" vectors.
  std::string mat_fields = "filtered";
};

// `pattern`: one file, a printf pattern or a glob (text_table.h). InputError naming the
// file, column or value (no x/y or velocity column, an irregular grid, files that
// disagree); ConfigError naming the option that is missing (--dic.y_axis, --dic.units,
// --dic.vector_units, --dic.scale, --dic.fps, the stage times) or whose count is wrong.
MeasurementSeries open_external_measurement(const std::string& pattern,
                                            const ExternalMeasurementParams& params);

}  // namespace grainflow::compare
