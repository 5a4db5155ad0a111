#pragma once
// Pressure-dependent elastic-plastic model after Krieg (1972), as used in the thesis,
// paper C §3.2 (an LS-DYNA "soil and foam" type of model):
//   yield f(p, q) = q − √(3 (a₀ + a₁ p + a₂ p²)),  p = −tr(σ)/3,  q = √(3/2 s:s);
//   pressure from a piecewise-linear curve of p against the compressive volumetric
//   strain −ε_v; unloading and reloading below the most compressed state so far
//   follow the bulk modulus K (permanent compaction); a hydrostatic tension cut-off:
//   where p drops below −tension_cutoff, p is set to it and the deviator to zero.
// The deviator follows the elastic Jaumann rate with G and is scaled back radially onto
// the yield surface (no plastic volume change from shear).
// Paper C, table 1: granular MOP ρ = 1.00 g/cm³, a₀ = a₁ = 0, a₂ = 0.5; crystalline MOP
// ρ = 1.11 g/cm³, a₂ = 0.4; G = 7 MPa, K = 15 MPa.
//
// Threading: value types and pure functions.

#include <vector>

#include "grainflow/sph/stress.h"

namespace grainflow::sph {

struct Krieg {
  double a0 = 0.0;  // [Pa²]
  double a1 = 0.0;  // [Pa]
  double a2 = 0.5;  // [-]
  // Loading curve: compressive volumetric strain −ε_v (increasing, starting at 0) and
  // the pressure there. Empty: a straight line of slope K.
  std::vector<double> curve_strain;
  std::vector<double> curve_pressure;  // [Pa]
  double tension_cutoff = 0.0;         // largest hydrostatic tension allowed [Pa], ≥ 0
};

// Pressure on the loading curve at compressive volumetric strain e (≥ 0); beyond the
// last point the curve continues with the slope of its last segment.
double krieg_loading_pressure(const Krieg& m, const Elastic& e, double compressive_strain);
// The compressive volumetric strain at which the loading curve reaches pressure p.
double krieg_loading_strain(const Krieg& m, const Elastic& e, double pressure);

// The yield stress q_y(p) = √(3 (a₀ + a₁ p + a₂ p²)), zero where the bracket is negative.
double krieg_yield_stress(const Krieg& m, double pressure);

struct KriegState {
  double volumetric_strain = 0.0;      // ε_v, tension positive
  double volumetric_strain_min = 0.0;  // most compressive ε_v reached
};

// A grain that loses its neighbours (a free grain, solver.h) carries no pressure: its
// volumetric strain goes to where the unloading line from its most compressed state
// reaches p = 0, so that it does not regain its former pressure on landing.
void krieg_release(const Krieg& m, const Elastic& e, KriegState& state);

// One update over dt; returns the increment of accumulated equivalent plastic strain.
double krieg_update(const Krieg& m, const Elastic& e, const Deformation& d, double dt,
                    KriegState& state, Stress& s);

}  // namespace grainflow::sph
