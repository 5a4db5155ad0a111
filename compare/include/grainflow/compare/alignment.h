#pragma once
// The mapping between a camera image and a simulation: space (pixels <-> metres) and time
// (DIC stage time <-> simulation time).
//
// Image axes: x = column (right), y = row (down), in pixels from the centre of the
// top-left pixel. Simulation axes: metres, y up by default (gravity along -y). A point of
// the simulation at (X, Y) is seen at the affine image
//   p = origin + A (X, Y),   A = R(rotation) [1 shear; 0 1] diag(1/scale_x, 1/scale_y) F,
// F = diag(1, y_up ? -1 : 1), R the rotation counter-clockwise on screen. With
// scale_x = scale_y and shear 0 it is a similarity: a camera square on to the plane; the
// general A covers a camera tilted about an image axis or pixels that are not square,
// as far as an affine map does (no perspective).
//
// Vector components (velocities, displacements) in image axes keep their unit: they are
// A v times the mean pixel size sqrt(scale_x scale_y), so only the shape of the mapping
// (rotation, flip, aspect, shear) acts on them, the size being the measurement's own
// calibration; with a similarity that is R F v.
//
// Time: t_sim = time_offset + time_rate t_stage.
//
// Threading: a plain value; the functions are pure.

#include <array>
#include <optional>
#include <vector>

namespace grainflow::compare {

struct Alignment {
  double scale_x = 1e-4, scale_y = 1e-4;  // object size of one pixel along X, Y [m/px]
  double shear = 0;                       // of the simulation's y axis on screen [-]
  double origin_x = 0, origin_y = 0;      // pixel position of the simulation origin [px]
  bool y_up = true;                       // simulation y points up, image y down
  double rotation_deg = 0;                // simulation axes rotated on screen, counter-clockwise
  double time_offset = 0;                 // simulation time at stage time 0 [s]
  double time_rate = 1;                   // simulation seconds per stage second [-]
};

// Both scales set to `metres_per_px`: a similarity's.
void set_scale(Alignment& a, double metres_per_px);
// sqrt(scale_x scale_y), the pixel size of the image axes' vectors [m/px].
double mean_scale(const Alignment& a);
bool is_similarity(const Alignment& a);

// Throws ConfigError for a scale that is not positive and finite, a shear, rotation or
// time offset that is not finite, or a time rate that is not positive and finite.
void validate(const Alignment& alignment);

std::array<double, 2> sim_to_pixel(const Alignment& a, double X, double Y);
std::array<double, 2> pixel_to_sim(const Alignment& a, double x, double y);
// A vector (velocity, displacement) from simulation axes to image axes, keeping its unit.
std::array<double, 2> sim_vector_to_image(const Alignment& a, double vx, double vy);
std::array<double, 2> image_vector_to_sim(const Alignment& a, double vx, double vy);
// A vector in metres (or m/s) to pixels (px/s): A v.
std::array<double, 2> sim_vector_to_pixels(const Alignment& a, double vx, double vy);
inline double stage_to_sim_time(const Alignment& a, double t) {
  return a.time_rate == 1 ? t + a.time_offset : a.time_offset + a.time_rate * t;
}

// A control point: where a feature is seen in the image [px] and where it lies in the
// simulation [m] (a rig's corner, a marker on its wall).
struct ControlPoint {
  double x = 0, y = 0;  // [px]
  double X = 0, Y = 0;  // [m]
};

enum class RegistrationModel { similarity, affine };

struct Registration {
  Alignment alignment;      // scales, shear, origin, rotation and y direction; no time
  double rms_residual = 0;  // of the points against the fitted mapping [px]
  double max_residual = 0;  // [px]
};

// The mapping that takes the control points' simulation positions onto their pixels in
// the least-squares sense.
//
// similarity: p = o + M F (X, Y), M = [a b; -b a] (the on-screen rotation over the
// scale) and F = diag(1, -+1), linear in (a, b, o). `y_up` given: that direction;
// otherwise both are fitted and the one with the smaller residual kept.
// affine: p = o + A (X, Y) with all six numbers free, then A split as above (QR of A F:
// rotation, the upper triangle's diagonal the scales, its corner the shear); the y
// direction is the sign of det A, and a `y_up` that contradicts it is an InputError.
//
// InputError for fewer than three points, non-finite points, or points that do not fix a
// mapping (similarity: all at one place; affine: on one line).
Registration register_control_points(const std::vector<ControlPoint>& points,
                                     std::optional<bool> y_up,
                                     RegistrationModel model = RegistrationModel::similarity);

}  // namespace grainflow::compare
