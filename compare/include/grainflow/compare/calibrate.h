#pragma once
// Material parameters identified from a measured flow (`grainflow calibrate`): the
// scenario is simulated (in-process, through sph/run.h) with trial values of chosen
// scenario keys, each run compared with the measurement on its grid (comparison.h), and
// the trial values moved by a bounded derivative-free optimiser (NLopt's BOBYQA, Powell
// 2009, on the parameters scaled to [0, 1] by their bounds) until the objective settles.
//
// Objective: Σ_s (RMSE_s / V_s)² over the chosen stages s, RMSE_s the velocity RMSE
// sqrt(RMSE_vx² + RMSE_vy²) over the points both cover, V_s the measured RMS speed of the
// stage (so every stage weighs alike, whatever its speed). A stage the simulation does
// not cover at all counts 1, as if it had simulated rest. With named regions
// (ComparisonParams::regions) the sum runs over the stages and the regions, each with its
// own RMSE and measured RMS speed, so that every region weighs alike, whatever its size
// and speed: Σ_s Σ_r (RMSE_s,r / V_s,r)²; points outside every region do not count, and a
// point in several regions counts in each.
//
// Windows (CalibrationParams::window > 1): the stages are taken in consecutive groups of
// `window` (the last holds the remainder), and each group counts as one stage of the sums
// above, with per point the mean measured and the mean simulated velocity over the
// group's stages where both cover it (the point counted where that is at least half of
// them). A flow whose particle-scale motion is chaotic (a stream falling into a die)
// decorrelates between runs that differ in the last digit of a parameter: stage by stage
// its misfit then has a floor that hides the parameters' effect, while the mean flow over
// a few stages is what the parameters determine (docs/validation.md, "paper A's rig").
// The measured σ of a window mean is √(Σ σ²)/n over the stages it averages (stages taken
// as independent).
//
// Polish: Gauss–Newton steps from BOBYQA's optimum, each kept where it lowers the
// objective; a particle run's objective has small bumps that can hold BOBYQA's last,
// small trust region, which the stencil's secant slopes step over.
//
// Uncertainty: Gauss–Newton at the optimum. The residual vector holds every compared
// point's normalised velocity difference (its squares sum to the objective); its Jacobian
// by central differences gives the covariance s² (JᵀJ)⁻¹, s² = rᵀr / (m − p) the residual
// variance. Points are taken where all runs of the stencil cover them, so that the
// residual vectors have one length. Neighbouring residuals are not independent (facets
// share pixels, the integration matrix averages them, a stage's misfit persists into the
// next): the covariance is scaled by the variance inflation of the residual's measured
// lag-one autocorrelations along x, y and the stages, Π (1 + ρ) / (1 − ρ).
//
// The measurement's own noise, carried into the parameters: where the measurement gives a
// standard uncertainty per point (a grainflow DIC result's sigma_vx, sigma_vy), the
// covariance of the least-squares estimate due to it is the sandwich
// (JᵀJ)⁻¹ Jᵀ Σ J (JᵀJ)⁻¹, the covariance A Σ Aᵀ of the linearised estimate A r with
// A = (JᵀJ)⁻¹ Jᵀ (Seber & Wild 1989, Nonlinear Regression), Σ the covariance of the
// weighted measured velocities: (w σ)² on its diagonal, w the point's weight in the residual; two
// facets whose windows overlap share pixels and so noise, correlated by the share of
// pixels in common (1 − |Δx|/w)(1 − |Δy|/h), carried through the DIC's k × k integration
// matrix (the model of the DIC's own σ after integration); the two components and the
// stages are taken as independent. The residual's autocorrelation widening does not
// apply to this part: it measures the structure of the misfit, whose noise share this
// part already holds. The reported covariance is the sum of the two parts. The residual
// part already contains the noise's share of the misfit, so the sum counts it twice: it
// errs on the wide side, by about √2 where the noise dominates the residual.
//
// Every evaluation is appended to the calibration file (docs/formats.md, kind
// "calibration") and flushed, so an interrupted calibration resumes: recorded points are
// replayed without simulating (BOBYQA is deterministic, so it follows the same path) and
// the result is bit for bit that of an uninterrupted calibration.
//
// Threading: one calibration per process at a time (HDF5, the solver's OpenMP threads).
// The optimiser's evaluations run one after another; the Jacobian's stencil and the
// profile run `parallel_runs` simulations at once (std::async, each its own scratch file;
// only with a thread-safe HDF5 library, else one after another), recorded in the order a
// sequential calibration records them, so the file and the result are the same bits.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "grainflow/common/config.h"
#include "grainflow/compare/comparison.h"
#include "grainflow/compare/measurement.h"

namespace grainflow::compare {

// 1: /evaluations, /curvature, /result (docs/formats.md).
// 2: /result/sigma_residual, /result/sigma_measurement; /result/sigma their sum's root.
inline constexpr int kCalibrationFormatVersion = 2;

struct CalibrationParameter {
  std::string key;  // a real-valued scenario key ("material.friction_angle")
  double lower = 0, upper = 1, start = 0;
};

struct CalibrationParams {
  std::filesystem::path scenario_file;
  std::vector<config::Override> scenario_overrides;  // on top of the file
  std::vector<CalibrationParameter> parameters;
  std::vector<std::size_t> stages;  // indices into the measurement's stages (all: every one)
  std::int64_t window = 1;          // stages averaged into one term of the objective (above)
  ComparisonParams comparison;      // alignment, resampling, filter, region, named regions
  double tolerance = 1e-3;          // BOBYQA's step tolerance on the scaled parameters
  // BOBYQA's first trust region, scaled: wide, so that its first quadratic models span the
  // small bumps a particle simulation's objective has.
  double initial_step = 0.25;
  std::int64_t max_evaluations = 100;
  double curvature_step = 0.02;           // central-difference step, scaled
  std::int64_t polish_steps = 3;          // Gauss–Newton steps after BOBYQA (0: none)
  std::int64_t profile_points = 9;        // objective along each parameter's bounds (0: none)
  // Simulations at once for the Jacobian's stencil and the profile, whose runs do not
  // depend on each other (1: one after another); each run keeps its own solver.threads.
  std::int64_t parallel_runs = 1;
  std::filesystem::path output;           // the calibration file (HDF5)
  std::filesystem::path best_simulation;  // the best run's simulation file
  std::filesystem::path plot;             // PNG of the objective along each parameter
  bool resume = false;
  std::string config_toml;  // the calibration's resolved configuration, stored in the file
  // On resume: throws ConfigError where the file's stored configuration differs from this
  // calibration's in a key that changes the result.
  std::function<void(const std::string& stored_toml)> check_stored_config;
};

struct CalibrationResult {
  std::vector<double> best;        // the parameters at the optimum, the scenario's units
  double objective = 0;            // there [-]
  std::vector<double> stage_rmse;  // velocity RMSE per chosen stage (window) there [m/s]
  bool converged = false;          // the tolerance was met (not the evaluation budget)
  std::string stop_reason;
  std::size_t evaluations = 0;   // of the optimiser
  std::size_t polish_steps = 0;  // Gauss–Newton steps kept
  std::size_t replayed = 0;      // evaluations of every kind read back from the file
  std::size_t simulated = 0;     // evaluations of every kind that ran a simulation
  // Standard uncertainty of each parameter (infinite where the velocity field does not
  // determine it) and their correlation (p × p, row-major); empty without convergence.
  std::vector<double> sigma, correlation;
  // The two parts of sigma² (each infinite or NaN where sigma is): the residual's,
  // s² (JᵀJ)⁻¹ widened by `independence`, and the measurement noise's through the
  // sandwich (NaN where the measurement gives no uncertainty).
  std::vector<double> sigma_residual, sigma_measurement;
  std::size_t measured_points = 0;    // compared velocity components with a measured σ
  std::size_t unmeasured_points = 0;  // and without one (left out of the measurement part)
  double residual_rms = 0;  // s, the normalised residual's standard deviation
  double independence = 1;  // grid points per independent error, Π (1 + ρ) / (1 − ρ)
  std::array<double, 3> autocorrelation{};  // ρ of the residual along x, y, the stages
  // The objective along each parameter's bounds, the others at the optimum.
  std::vector<std::vector<double>> profile_values, profile_objective;
  double seconds = 0;
  bool already_complete = false;  // resume found a finished calibration and did nothing
};

// ConfigError naming the key for a parameter that is not a real-valued key of the
// scenario, bounds that exclude the start or leave the key's range, a stage the
// measurement does not have and a window longer than the chosen stages; InputError for a stage outside the simulated time or a
// measurement that does not overlap the simulation after alignment (naming align.*).
CalibrationResult calibrate(const MeasurementSeries& measurement, const CalibrationParams& params);

// Reads the result of a finished calibration file (InputError naming the file).
CalibrationResult read_calibration_result(const std::filesystem::path& path);

}  // namespace grainflow::compare
