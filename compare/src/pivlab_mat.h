#pragma once
// PIVlab's MAT-file export ("save all frames" or the current frame as a MAT file) read as
// one column table per frame (text_table.h), so that the external reader treats it like a
// series of text files. PIVlab writes, per frame, the meshgrids x and y and the vector
// fields u_original/v_original (the correlation's), u_filtered/v_filtered (after its
// validation) and u_smoothed/v_smoothed, with typevector_original/_filtered (0 masked,
// 1 regular, 2 filtered); cells of one frame each for a series, plain matrices for one
// frame; the unit in `units` ("[px] respectively [px/frame]", "[m] respectively [m/s]").
// Read with libmatio (v5, compressed v7 and v7.3 files). Internal to grainflow_compare.

#include <filesystem>
#include <string>
#include <vector>

#include "text_table.h"

namespace grainflow::compare::detail {

// Whether `path` names a MAT file (.mat, any case).
bool is_mat_file(const std::filesystem::path& path);

// The frames of `path` as tables with columns x, y, u, v (in the file's units, from
// `units`) and valid (1 where the typevector is 1 or 2 and u, v are finite), from the
// fields `fields` ("original", "filtered" or "smoothed"); the whole file is read at once,
// as MATLAB reads it. InputError naming the file and variable for a file libmatio cannot
// read, a variable that is missing, empty (PIVlab's "not computed") or of another size
// than x; ConfigError for unknown `fields`.
std::vector<Table> read_pivlab_mat(const std::filesystem::path& path, const std::string& fields);

}  // namespace grainflow::compare::detail
