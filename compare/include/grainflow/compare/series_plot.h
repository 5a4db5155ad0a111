#pragma once
// A run's CSV time series (`grainflow simulate`'s output.series, or any CSV whose header
// names its columns as `name [unit]`) as the series of a line plot (dic/plot.h): chosen
// columns over one x column, all in one unit so that they share the y axis.
//
// Threading: free functions; no shared state.

#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/dic/plot.h"

namespace grainflow::compare {

struct SeriesColumns {
  std::string x_name, x_unit;  // as the header writes them
  std::string y_unit;          // the unit every chosen column has
  std::vector<dic::LineSeries> series;
};

// Columns are named without their unit, in any case ("kinetic_energy", "fx back wall
// and floor"). ConfigError naming the file and the column (and listing the file's
// columns) for a column it does not have, or naming both columns for two units;
// InputError naming the file for one that cannot be read as a table.
SeriesColumns read_series_columns(const std::filesystem::path& path, const std::string& x,
                                  const std::vector<std::string>& columns);

// A `compare` result's profile line (compare --profiles.lines) at one stage: the
// measured and the simulated speed [m/s] over the distance from the line's first point,
// in mm where the file knows the grid's scale (its metres_per_px), else in px; NaN where
// the two do not both cover a sample. `time` is
// the stage's DIC time, `stages` how many the file holds. ConfigError naming the line
// (and listing the file's lines) for a line it lacks, or the stage for one it lacks;
// InputError for a file that is not a comparison.
struct ProfileColumns {
  SeriesColumns columns;
  double time = 0.0;
  std::size_t stages = 0;
};
ProfileColumns read_profile_series(const std::filesystem::path& compare_file,
                                   const std::string& line, std::size_t stage);

}  // namespace grainflow::compare
