#pragma once
// The align.* keys of the commands that put a measurement and a simulation on one grid
// (compare, calibrate): the pixel size, origin, y direction and rotation, or control points
// fitted to them, and the time offset; each defaults to the measurement's own camera
// calibration.

#include "grainflow/common/config.h"
#include "grainflow/compare/alignment.h"
#include "grainflow/compare/measurement.h"

namespace grainflow::tools {

void add_alignment_keys(config::Schema& s);

// The alignment the keys give. Measured px files without a pixel size take the
// alignment's as their calibration (dic.physical.metres_per_px). ConfigError naming the
// key for align.points with align.scale, align.origin or align.rotation, or a count of
// numbers that is not four per point; InputError for points that fix no mapping.
compare::Alignment alignment_from_keys(const config::Config& c, compare::MeasurementSeries& dic);

}  // namespace grainflow::tools
