#pragma once
// Pictures of one SPH snapshot (`grainflow plot run.h5 --snapshot N`): every particle a
// disc coloured by one per-particle quantity, the walls drawn over them, a colour bar
// with units and axes in mm. The disc's diameter is the run's initial particle spacing,
// so a packed material reads as a closed area and a loose grain as a dot.
//
// A 2-D run is drawn in its x–y plane (y up); an axisymmetric one as its r–z plane
// mirrored about the axis (simulation_file.h); a 3-D one on a plane section z = position
// (the particles within the half thickness, the walls' traces on the plane, as `render`
// and `compare` see it).
//
// The drawing is in dic/plot.h terms (colour scale, colour bar, figure layout), so the
// pictures look like the DIC ones.
//
// Threading: free functions; reading uses HDF5, call from one thread.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/compare/external_simulation.h"
#include "grainflow/compare/render.h"
#include "grainflow/dic/plot.h"
#include "grainflow/dic/vector_figure.h"

namespace grainflow::compare {

// The quantities a snapshot can be coloured by: speed, vx, vy (vz), p (pressure, the
// negative mean normal stress), q (von Mises equivalent stress sqrt(3 J2)), sxx, syy,
// sxy, szz (sxz, syz), density, eps_p (accumulated plastic strain), volumetric_strain,
// material.
std::vector<std::string> snapshot_quantities();
// Whether a quantity is signed about zero (velocity components, shear stresses): drawn
// on the diverging map by default.
bool snapshot_quantity_signed(const std::string& quantity);

// One snapshot's particles in the plane of the picture with the values of one quantity.
struct SnapshotField {
  double time = 0;             // [s]
  std::vector<double> x, y;    // [m], y up
  std::vector<double> values;  // the quantity, per particle
  WallLines walls;             // [m], where they are at `time`
  double disc_diameter = 0;    // [m]: the run's initial particle spacing
  std::string label, units;    // for the colour bar ("p", "Pa")
  std::size_t snapshots = 0;   // in the file
};

// Snapshot `index` of an SPH result. InputError naming the file for a missing file,
// another kind, an index out of range (naming the range) or a 3-D run without a section;
// ConfigError naming the quantity for an unknown one (listing the known) or for a section
// of a 2-D run.
SnapshotField read_snapshot_field(const std::filesystem::path& path, std::size_t index,
                                  const std::string& quantity,
                                  std::optional<PlaneSection> section = std::nullopt);
// The number of snapshots in an SPH result (InputError naming the file).
std::size_t snapshot_count(const std::filesystem::path& path);

// Simulation metres to picture pixels: x right, y up, the longer side of the particles'
// and walls' bounding box (with a 4 % margin) `longer_side` pixels.
struct SnapshotView {
  double x_min = 0, y_max = 0;  // [m] at the picture's top-left corner
  double px_per_m = 1;
  cv::Size size;
  cv::Point2d pixel(double x, double y) const {
    return {(x - x_min) * px_per_m, (y_max - y) * px_per_m};
  }
};
SnapshotView fit_view(const SnapshotField& field, int longer_side);

struct SnapshotPanelParams {
  cv::Vec3b background{255, 255, 255};
  cv::Vec3b wall_colour{0, 0, 0};
  double wall_width = 2;  // [px]
};

// The panel alone: background, the discs in the colours of `scale`, the walls on top.
cv::Mat render_snapshot_panel(const SnapshotField& field, const SnapshotView& view,
                              const dic::ColourScale& scale,
                              const SnapshotPanelParams& params = {});

// The same panel as vector content (dic/vector_figure.h): one disc per particle with a
// finite value, one polyline per wall.
dic::VectorPanel snapshot_vector_panel(const SnapshotField& field, const SnapshotView& view,
                                       const dic::ColourScale& scale,
                                       const SnapshotPanelParams& params = {});

// Axes in mm for a panel drawn through `view` (dic::compose_figure's).
dic::PanelAxes snapshot_axes(const SnapshotView& view);

}  // namespace grainflow::compare
