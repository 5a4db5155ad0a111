#include "grainflow/sph/solver_core.h"

#include <utility>

#include "particle_steps.h"

namespace grainflow::sph {

template <int D>
SolverCore<D>::SolverCore(SolverSetup setup, Particles particles, double time, std::int64_t step,
                          double discharged_mass)
    : setup_(std::move(setup)),
      p_(std::move(particles)),
      time_(time),
      discharged_mass_(discharged_mass),
      step_(step) {
  const SolverParams& sp = setup_.params;
  kernel_ = make_kernel(sp.kernel, D, sp.h_factor * sp.spacing);
  w_dx_ = kernel_value(kernel_, sp.spacing);
  steps::MaterialTable table(setup_.materials, sp.min_density_ratio);
  dp_ = std::move(table.cone);
  sound_speed_ = std::move(table.sound_speed);
  min_density_ = std::move(table.min_density);
  inv_rest_density_.resize(setup_.materials.size());
  for (std::size_t m = 0; m < setup_.materials.size(); ++m)
    inv_rest_density_[m] = 1.0 / setup_.materials[m].density;
}

template <int D>
const std::vector<typename WallStage<D>::WallType>& SolverCore<D>::walls() const {
  if constexpr (D == 2)
    return setup_.walls;
  else
    return setup_.walls_3d;
}

template <int D>
double SolverCore<D>::stable_dt() const {
  return steps::cfl_step<D>(p_, sound_speed_, setup_.params.cfl, kernel_.h);
}

template <int D>
double SolverCore<D>::total_mass() const {
  return steps::total_mass(p_);
}

template <int D>
double SolverCore<D>::kinetic_energy() const {
  return steps::kinetic_energy<D>(p_);
}

template <int D>
double SolverCore<D>::begin_step() {
  const SolverParams& sp = setup_.params;
  const double dt = sp.fixed_dt > 0.0 ? sp.fixed_dt : stable_dt();
  steps::kick_drift<D>(p_, 0.5 * dt, dt);
  time_ += dt;
  ++step_;
  return dt;
}

template <int D>
void SolverCore<D>::end_step(double dt) {
  steps::kick<D>(p_, 0.5 * dt);
  last_dt_ = dt;
}

template <int D>
bool SolverCore<D>::resort_due() const {
  const int every = setup_.params.resort_every;
  return every > 0 && step_ % every == 0;
}

template <int D>
bool SolverCore<D>::candidates_stale() const {
  const SolverParams& sp = setup_.params;
  return candidates_origin_.stale(p_, walls_.wall_d, sp.neighbour_skin * sp.spacing);
}

template <int D>
void SolverCore<D>::check_domain() const {
  steps::check_domain<D>(p_, setup_.domain, time_);
}

template <int D>
bool SolverCore<D>::discharge_outlets() {
  bool removed = false;
  if constexpr (D == 2) {
    if (setup_.outlets.empty())
      return false;
    auto in_outlet = [this](std::size_t i) {
      for (const Outlet& o : setup_.outlets)
        if (p_.x[i] > o.x_min && p_.x[i] < o.x_max && p_.y[i] < o.y_max)
          return true;
      return false;
    };
    removed = steps::remove_particles(p_, in_outlet, discharged_mass_);
  } else {
    if (setup_.outlets_3d.empty())
      return false;
    auto in_outlet = [this](std::size_t i) {
      const Eigen::Vector3d x(p_.x[i], p_.y[i], p_.z[i]);
      for (const Outlet3& o : setup_.outlets_3d)
        if ((x.array() > o.min.array()).all() && (x.array() < o.max.array()).all())
          return true;
      return false;
    };
    removed = steps::remove_particles(p_, in_outlet, discharged_mass_);
  }
  if (removed)
    candidates_origin_.invalidate();
  return removed;
}

template <int D>
void SolverCore<D>::sort_particles() {
  steps::sort_by_cell<D>(cells_, p_, kernel_.support());
  candidates_origin_.invalidate();
}

template class SolverCore<2>;
template class SolverCore<3>;

}  // namespace grainflow::sph
