#pragma once
// The mapping between a camera image and a simulation: space (pixels <-> metres) and time
// (DIC stage time <-> simulation time).
//
// Image axes: x = column (right), y = row (down), in pixels from the centre of the
// top-left pixel. Simulation axes: metres, y up by default (gravity along -y). A point of
// the simulation at (X, Y) is seen at
//   p = origin + R(rotation) * diag(1, y_up ? -1 : 1) * (X, Y) / scale,
// where R is the rotation counter-clockwise on screen.
//
// Threading: a plain value; the functions are pure.

#include <array>
#include <optional>
#include <vector>

namespace grainflow::compare {

struct Alignment {
  double scale = 1e-4;                // object size of one pixel [m/px]
  double origin_x = 0, origin_y = 0;  // pixel position of the simulation origin [px]
  bool y_up = true;                   // simulation y points up, image y down
  double rotation_deg = 0;            // simulation axes rotated on screen, counter-clockwise
  double time_offset = 0;             // simulation time at stage time 0 [s]
};

// Throws ConfigError for a scale that is not positive and finite.
void validate(const Alignment& alignment);

std::array<double, 2> sim_to_pixel(const Alignment& a, double X, double Y);
std::array<double, 2> pixel_to_sim(const Alignment& a, double x, double y);
// A vector (velocity, displacement) from simulation axes to image axes, keeping its unit.
std::array<double, 2> sim_vector_to_image(const Alignment& a, double vx, double vy);
std::array<double, 2> image_vector_to_sim(const Alignment& a, double vx, double vy);
inline double stage_to_sim_time(const Alignment& a, double t) {
  return t + a.time_offset;
}

// A control point: where a feature is seen in the image [px] and where it lies in the
// simulation [m] (a rig's corner, a marker on its wall).
struct ControlPoint {
  double x = 0, y = 0;  // [px]
  double X = 0, Y = 0;  // [m]
};

struct Registration {
  Alignment alignment;      // scale, origin, rotation and y direction; no time offset
  double rms_residual = 0;  // of the points against the fitted mapping [px]
  double max_residual = 0;  // [px]
};

// The similarity (scale, rotation, translation, and the y direction) that maps the
// control points' simulation positions onto their pixels in the least-squares sense:
// with p = o + M F (X, Y), M = [a b; −b a] (the on-screen rotation over the scale) and
// F = diag(1, ∓1), linear in (a, b, o). `y_up` given: that direction; otherwise both are
// fitted and the one with the smaller residual kept. InputError for fewer than three
// points or points that do not fix a mapping (all at one place, or non-finite).
Registration register_control_points(const std::vector<ControlPoint>& points,
                                     std::optional<bool> y_up);

}  // namespace grainflow::compare
