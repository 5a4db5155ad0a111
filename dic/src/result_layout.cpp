#include "result_layout.h"

#include <vector>

namespace grainflow::dic::layout {

void write_calibration(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                       const std::string& images) {
  h5::write_attribute(root, "images", images);
  h5::write_attribute(root, "fps", physical.fps);
  h5::write_attribute(root, "frame_stride", static_cast<std::int64_t>(physical.stride));
  h5::write_attribute(root, "scale", physical.metres_per_px);
  h5::write_attribute(root, "origin", std::vector<double>{physical.origin_x, physical.origin_y});
  h5::write_attribute(root, "y_axis", std::string(physical.y_up ? "up" : "down"));
  h5::write_attribute(root, "start_time", physical.start_time);
  const auto& gp = grid.params();
  h5::write_attribute(root, "facet_size",
                      std::vector<double>{static_cast<double>(gp.facet_width),
                                          static_cast<double>(gp.facet_height)});
  h5::write_attribute(
      root, "step",
      std::vector<double>{static_cast<double>(gp.step_x), static_cast<double>(gp.step_y)});
}

void write_grid(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                const std::string& what) {
  const std::vector<hsize_t> dims{static_cast<hsize_t>(grid.ny()), static_cast<hsize_t>(grid.nx())};
  std::vector<double> x(grid.size()), y(grid.size()), x_m, y_m;
  std::vector<std::uint8_t> active(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    x[i] = grid.centre_x(i);
    y[i] = grid.centre_y(i);
    active[i] = grid.active(i) ? 1 : 0;
  }
  physical_coordinates(grid, physical, x_m, y_m);
  h5::write_dataset(root, "/grid/x", x.data(), dims, {"px", what + ", column"});
  h5::write_dataset(root, "/grid/y", y.data(), dims, {"px", what + ", row (down)"});
  h5::write_dataset(root, "/grid/x_m", x_m.data(), dims, {"m", what + ", physical x"});
  h5::write_dataset(root, "/grid/y_m", y_m.data(), dims, {"m", what + ", physical y"});
  h5::write_dataset(root, "/grid/active", active.data(), dims,
                    {"-", "1 where the facet holds enough material"});
  const std::vector<float> zeros(grid.size(), 0.0f);
  h5::write_dataset(root, "/xdmf/zeros", zeros.data(), dims, {"-", "zeros (XDMF z component)"});
}

}  // namespace grainflow::dic::layout
