#pragma once
// What the Eulerian (result_file.cpp) and Lagrangian (tracking_file.cpp) result files
// share (docs/formats.md): the root attributes of the calibration and facet geometry,
// the /grid datasets, and the rule that a file whose writer fails half-way is removed.

#include <filesystem>
#include <string>
#include <system_error>

#include "grainflow/common/h5.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"

namespace grainflow::dic::layout {

// images, fps, frame_stride, scale, origin, y_axis, start_time, facet_size, step.
void write_calibration(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                       const std::string& images);

// /grid/x, y [px], x_m, y_m [m], active and /xdmf/zeros; `what` names the positions
// ("facet centre", "reference position").
void write_grid(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                const std::string& what);

// Runs `make`, which creates the file at `path`; when it throws, a regular file left at
// `path` (the first bytes of a header, a truncated older result) is removed before the
// error passes on. Devices and pipes are never removed.
template <typename Make>
auto removing_on_failure(const std::filesystem::path& path, Make&& make) -> decltype(make()) {
  try {
    return make();
  } catch (...) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec))
      std::filesystem::remove(path, ec);
    throw;
  }
}

}  // namespace grainflow::dic::layout
