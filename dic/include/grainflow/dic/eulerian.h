#pragma once
// The Eulerian (PIV-like) mode: velocity on the fixed facet grid from frame pairs
// (n, n + delta). Pairing schemes:
//   sliding   (0, d), (1, 1 + d), (2, 2 + d), ...       every frame starts a pair
//   disjoint  (0, d), (d + 1, 2d + 1), ...              no frame is used twice
//   fixed     (r, b) for every b != r with |b - r| a multiple of d: all against frame r
//             (frames before r give a negative dt and the velocity keeps its sign)
// Velocity = displacement * scale / dt with dt = t(b) - t(a), the frames' times: their
// camera's own time stamps where the series has them (PhysicalParams::frame_times: a
// Phantom cine's time block), else t(n) = n * stride / fps (stride: the image series' frame
// stride), in m/s; strain-rate components and vorticity from the local plane fit of
// strain.h over the physical velocity, in 1/s.
//
// Physical coordinates: x_m = (x - origin_x) * scale, y_m = (y - origin_y) * scale with
// y down (as the image) or, with y_up, y_m = (origin_y - y) * scale and vy = -v * scale/dt.
//
// Threading: EulerianAnalysis reads frames through its ImageSeries and is used from one
// thread; each pair's correlation runs in parallel inside (correlator.h).

#include <memory>
#include <string>
#include <vector>

#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/strain.h"

namespace grainflow::dic {

struct PairingParams {
  enum class Scheme { sliding, disjoint, fixed };
  Scheme scheme = Scheme::sliding;
  int delta = 1;      // frames between the two images of a pair (>= 1)
  int reference = 0;  // fixed scheme: the reference frame (position in the series)
};
PairingParams::Scheme pairing_scheme_from_name(const std::string& name);  // ConfigError
std::string pairing_scheme_name(PairingParams::Scheme scheme);

struct FramePair {
  int first = 0, second = 0;  // positions in the image series
};

// The pairs of a series of `frame_count` frames; ConfigError when there is none.
std::vector<FramePair> make_pairs(int frame_count, const PairingParams& params);

struct PhysicalParams {
  double fps = 1.0;                   // frame rate of the camera [1/s]
  int stride = 1;                     // the image series' stride (frames skipped on reading)
  double metres_per_px = 1e-3;        // scale [m/px]
  double origin_x = 0, origin_y = 0;  // pixel position of the physical origin [px]
  bool y_up = false;                  // physical y points up (image rows point down)
  double start_time = 0;              // time of the series' first frame [s]
  // False for a run given no frame rate (no scale): fps (metres_per_px) is then 1, so
  // that times are counted in frames (lengths in px), and the units below say so.
  bool fps_known = true;
  bool scale_known = true;
  // Per position in the series, the time the camera stamped on the frame [s]; empty: the
  // frames are stride / fps apart. Where set, the time of position n is
  // start_time + frame_times[n] - frame_times[0] and a pair's dt the difference of its
  // frames' stamps, so that a dropped frame or a changed rate gives the true velocity.
  std::vector<double> frame_times;
};

// The time of the frame at `position` in the series [s]: start_time plus its time since the
// first frame, from the stamps or from the frame rate.
double frame_time(const PhysicalParams& physical, int position);
// Time from the frame at position `a` to the one at `b` [s] (negative for b before a).
double frame_interval(const PhysicalParams& physical, int a, int b);
// "time stamps" where frame_times are set, else "frame rate": the clock the times came from.
std::string clock_name(const PhysicalParams& physical);

// The units of a run's physical quantities: length "m" or "px", time "s" or "frame",
// velocity "m/s", "m/frame", "px/s" or "px/frame", strain rate "1/s" or "1/frame".
std::string length_unit(const PhysicalParams& physical);
std::string time_unit(const PhysicalParams& physical);
std::string velocity_unit(const PhysicalParams& physical);
std::string rate_unit(const PhysicalParams& physical);

// Physical coordinates of image point (x, y) [px] (origin, scale, y direction), written
// to xy[0], xy[1].
void physical_position(const PhysicalParams& physical, double x, double y, double* xy);

struct Kinematics {
  double time = 0;             // midpoint of the pair [s]
  double dt = 0;               // time between the two frames [s]
  std::vector<double> vx, vy;  // [m/s]
  // Standard uncertainty of vx, vy: sigma_u, sigma_v times scale / |dt| (the velocity is
  // the displacement times scale / dt; the frame times are exact) [m/s]; NaN where the
  // field has none.
  std::vector<double> sigma_vx, sigma_vy;
  StrainField strain;  // [1/s]
};

// Physical coordinates of the grid points [m] (row-major ny x nx).
void physical_coordinates(const FacetGrid& grid, const PhysicalParams& physical,
                          std::vector<double>& x_m, std::vector<double>& y_m);

Kinematics kinematics(const Field& field, const FacetGrid& grid, const FramePair& pair,
                      const PhysicalParams& physical, const StrainParams& strain);

struct PairResult {
  FramePair pair;
  Field field;
  Kinematics kinematics;
};

class EulerianAnalysis {
 public:
  // `series` and `grid` must outlive the analysis. Throws ConfigError for bad params.
  // Reads the two frames of the first pair, so that an unreadable or mismatched one is an
  // InputError here, before the caller makes any output file.
  EulerianAnalysis(ImageSeries& series, const FacetGrid& grid, const CorrelationParams& params,
                   const PairingParams& pairing, const PhysicalParams& physical,
                   const StrainParams& strain);
  ~EulerianAnalysis();

  const std::vector<FramePair>& pairs() const { return pairs_; }
  // Reads the pair's frames (reusing the previous pair's where they coincide) and
  // correlates them. InputError from the series for a bad frame.
  PairResult run(std::size_t index);

 private:
  struct Frame;
  std::shared_ptr<const Frame> frame(int position);

  ImageSeries& series_;
  const FacetGrid& grid_;
  PairCorrelator correlator_;
  std::vector<FramePair> pairs_;
  PhysicalParams physical_;
  StrainParams strain_;
  bool splines_ = false;
  std::vector<std::shared_ptr<const Frame>> cache_;  // the last frames read
};

}  // namespace grainflow::dic
