#pragma once
// The keys of the commands that put a measurement and a simulation on one grid (compare,
// calibrate): align.*, the pixel size (one, or one per axis), origin, y direction and
// rotation, or control points fitted to them (similarity or affine), and the clock's
// offset and rate, each defaulting to the measurement's own camera calibration; and how
// the simulated field is resampled and filtered onto that grid.

#include "grainflow/common/config.h"
#include "grainflow/compare/alignment.h"
#include "grainflow/compare/comparison.h"
#include "grainflow/compare/measurement.h"

namespace grainflow::tools {

void add_alignment_keys(config::Schema& s);

// The alignment the keys give. Measured px files without a pixel size take the
// alignment's (mean) pixel size as their calibration (dic.physical.metres_per_px).
// ConfigError naming the key for align.points with align.scale, align.scale_x,
// align.scale_y, align.origin or align.rotation, or a count of numbers that is not four
// per point; InputError naming align.points and align.model for points that fix no
// mapping.
compare::Alignment alignment_from_keys(const config::Config& c, compare::MeasurementSeries& dic);

// The keys of how the simulated field is put on the measurement's grid: the resampling
// (resample.smoothing_length, .method, .min_support), the facet-window filter
// (filter.sample_step, .min_fraction) and the compared region (region.mask).
void add_grid_keys(config::Schema& s);

// Sets `p`'s resampling, filter and region from those keys (the region on `dic`'s grid);
// without resample.smoothing_length, h is `default_h` (0: each simulation's own).
void grid_params_from_keys(const config::Config& c, const compare::MeasurementSeries& dic,
                           double default_h, compare::ComparisonParams& p);

// The named regions with metrics of their own: region.masks ("name=mask.png", the grid's
// pixels) and region.boxes ("name=x0,y0,x1,y1", the simulation's axes [m]).
void add_named_region_keys(config::Schema& s);

// The regions those keys give on `dic`'s grid, boxes through `p.alignment` (set first).
// ConfigError naming the key and the entry for a missing name or '=', a name given twice
// or not made of letters, digits, '_' and '-', a box without four numbers or with
// x1 <= x0 or y1 <= y0, or one that holds no grid point; InputError naming the file for
// a mask that cannot be used (region_from_mask).
void named_regions_from_keys(const config::Config& c, const compare::MeasurementSeries& dic,
                             compare::ComparisonParams& p);

}  // namespace grainflow::tools
