#include "grainflow/dic/icgn.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "grainflow/common/error.h"
#include "simd.h"

namespace grainflow::dic {

namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Float4 = float __attribute__((vector_size(16)));
// Second order: u, ux, uy, v, vx, vy (the first-order parameters, in their order), then
// uxx, uxy, uyy, vxx, vxy, vyy.
using Matrix12 = Eigen::Matrix<double, 12, 12>;
using Vector12 = Eigen::Matrix<double, 12, 1>;

Eigen::Matrix3d warp_matrix(const std::array<double, 6>& p) {
  Eigen::Matrix3d m;
  m << 1.0 + p[1], p[2], p[0], p[4], 1.0 + p[5], p[3], 0.0, 0.0, 1.0;
  return m;
}

std::array<double, 6> warp_parameters(const Eigen::Matrix3d& m) {
  return {m(0, 2), m(0, 0) - 1.0, m(0, 1), m(1, 2), m(1, 0), m(1, 1) - 1.0};
}

// The four cubic B-spline weights of the samples at floor(x) - 1 ... floor(x) + 2 for
// t = x - floor(x), one polynomial per lane: (1-t)^3, 3t^3 - 6t^2 + 4,
// -3t^3 + 3t^2 + 3t + 1 and t^3, over 6.
inline Float4 spline_weights(float t) {
  constexpr float k = 1.0f / 6.0f;
  const Float4 c3 = {-k, 3 * k, -3 * k, k}, c2 = {3 * k, -6 * k, 3 * k, 0};
  const Float4 c1 = {-3 * k, 0, 3 * k, 0}, c0 = {k, 4 * k, k, 0};
  return ((c3 * t + c2) * t + c1) * t + c0;
}

// Bicubic B-spline value from the padded coefficient array (bspline.h), inlined here
// because it runs for every pixel of every facet in every iteration. `origin` points at
// the coefficient of pixel (0, 0), `step` is the row stride in floats; the 4 x 4
// coefficients are four 4-wide loads, weighted by rows, then by columns.
// (x, y) > -1 (the callers check the bounds first), so truncating x + 1 is the floor,
// without a call to floor() for every pixel of every iteration.
inline float spline_value(const float* origin, std::ptrdiff_t step, double x, double y) {
  const int fx = static_cast<int>(x + 1.0) - 1, fy = static_cast<int>(y + 1.0) - 1;
  const Float4 wx = spline_weights(static_cast<float>(x - fx));
  const Float4 wy = spline_weights(static_cast<float>(y - fy));
  const float* row = origin + (fy - 1) * step + (fx - 1);
  Float4 r0, r1, r2, r3;
  std::memcpy(&r0, row, sizeof r0);
  std::memcpy(&r1, row + step, sizeof r1);
  std::memcpy(&r2, row + 2 * step, sizeof r2);
  std::memcpy(&r3, row + 3 * step, sizeof r3);
  const Float4 p = (r0 * wy[0] + r1 * wy[1] + r2 * wy[2] + r3 * wy[3]) * wx;
  return (p[0] + p[1]) + (p[2] + p[3]);
}

// The eight lanes of a sum, added in a fixed order.
double lane_sum(const Float8& v) {
  double out = 0;
  for (int i = 0; i < 8; ++i)
    out += v[i];
  return out;
}

// Per-thread scratch buffers, reused from facet to facet. The facet is stored row by row,
// rows padded to a multiple of 8 pixels whose f, gx, gy and g stay 0, so that they add
// nothing to any sum. dx and dy (the offsets from the facet centre) depend on the facet
// size only.
struct Scratch {
  int width = 0, height = 0, padded_width = 0;
  std::vector<float> f, g, gx, gy, dx, dy;
  std::size_t size() const { return static_cast<std::size_t>(padded_width) * height; }
  void resize(int w, int h) {
    if (w == width && h == height)
      return;
    width = w;
    height = h;
    padded_width = (w + 7) / 8 * 8;
    for (auto* v : {&f, &g, &gx, &gy, &dx, &dy})
      v->assign(size(), 0.0f);
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        const std::size_t k = static_cast<std::size_t>(r) * padded_width + c;
        dx[k] = static_cast<float>(c - 0.5 * (w - 1));
        dy[k] = static_cast<float>(r - 0.5 * (h - 1));
      }
    }
  }
};

// Sums over the facet of the target values g (less an offset) alone, squared, with the
// reference's zero-mean values f and with the steepest-descent images: all one IC-GN
// iteration needs besides g itself. One pass in lanes of eight, in a fixed order.
struct TargetSums {
  double g = 0, gg = 0, fg = 0;
  Vector6 sd_g = Vector6::Zero();
};

GRAINFLOW_SIMD_CLONES
TargetSums target_sums(const Scratch& s) {
  Float8 g = {}, gg = {}, fg = {}, gx = {}, gx_dx = {}, gx_dy = {}, gy = {}, gy_dx = {}, gy_dy = {};
  for (std::size_t k = 0; k < s.size(); k += 8) {
    Float8 vg, vf, vgx, vgy, vdx, vdy;
    std::memcpy(&vg, s.g.data() + k, sizeof vg);
    std::memcpy(&vf, s.f.data() + k, sizeof vf);
    std::memcpy(&vgx, s.gx.data() + k, sizeof vgx);
    std::memcpy(&vgy, s.gy.data() + k, sizeof vgy);
    std::memcpy(&vdx, s.dx.data() + k, sizeof vdx);
    std::memcpy(&vdy, s.dy.data() + k, sizeof vdy);
    g += vg;
    gg += vg * vg;
    fg += vf * vg;
    const Float8 tx = vgx * vg, ty = vgy * vg;
    gx += tx;
    gx_dx += tx * vdx;
    gx_dy += tx * vdy;
    gy += ty;
    gy_dx += ty * vdx;
    gy_dy += ty * vdy;
  }
  TargetSums out;
  out.g = lane_sum(g);
  out.gg = lane_sum(gg);
  out.fg = lane_sum(fg);
  out.sd_g << lane_sum(gx), lane_sum(gx_dx), lane_sum(gx_dy), lane_sum(gy), lane_sum(gy_dx),
      lane_sum(gy_dy);
  return out;
}

// The reference side of one facet: the Hessian of the steepest-descent images
// sd = (gx, gx dx, gx dy, gy, gy dx, gy dy), and the sums of sd times f and of sd alone.
struct ReferenceSums {
  Matrix6 hessian = Matrix6::Zero();
  Vector6 sd_f = Vector6::Zero(), sd = Vector6::Zero();
};

GRAINFLOW_SIMD_CLONES
ReferenceSums reference_sums(const Scratch& s) {
  // The Hessian has 18 distinct entries: gx^2, gx gy and gy^2 times the moments
  // 1, dx, dy, dx^2, dx dy, dy^2.
  Float8 h[3][6] = {}, sd_f[6] = {}, sd[6] = {};
  const Float8 one = {1, 1, 1, 1, 1, 1, 1, 1};
  for (std::size_t k = 0; k < s.size(); k += 8) {
    Float8 vf, vgx, vgy, vdx, vdy;
    std::memcpy(&vf, s.f.data() + k, sizeof vf);
    std::memcpy(&vgx, s.gx.data() + k, sizeof vgx);
    std::memcpy(&vgy, s.gy.data() + k, sizeof vgy);
    std::memcpy(&vdx, s.dx.data() + k, sizeof vdx);
    std::memcpy(&vdy, s.dy.data() + k, sizeof vdy);
    const Float8 moments[6] = {one, vdx, vdy, vdx * vdx, vdx * vdy, vdy * vdy};
    const Float8 products[3] = {vgx * vgx, vgx * vgy, vgy * vgy};
    for (int p = 0; p < 3; ++p) {
      for (int m = 0; m < 6; ++m)
        h[p][m] += products[p] * moments[m];
    }
    const Float8 images[6] = {vgx, vgx * vdx, vgx * vdy, vgy, vgy * vdx, vgy * vdy};
    for (int i = 0; i < 6; ++i) {
      sd_f[i] += images[i] * vf;
      sd[i] += images[i];
    }
  }
  ReferenceSums out;
  double sums[3][6];
  for (int p = 0; p < 3; ++p) {
    for (int m = 0; m < 6; ++m)
      sums[p][m] = lane_sum(h[p][m]);
  }
  // Entry (i, j) is the gradient product of the two images (gx for 0-2, gy for 3-5)
  // times the product of their moments (1, dx, dy).
  constexpr int moment_of[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j)
      out.hessian(i, j) = sums[i / 3 + j / 3][moment_of[i % 3][j % 3]];
  }
  for (int i = 0; i < 6; ++i) {
    out.sd_f(i) = lane_sum(sd_f[i]);
    out.sd(i) = lane_sum(sd[i]);
  }
  return out;
}

// The second-order warp as the 6 x 6 matrix of Gao et al. 2015 (eq. 8): the coefficients
// of the warped point's monomials (dx'^2, dx' dy', dy'^2, dx', dy', 1) in those of the
// reference point, cubic and quartic terms dropped. Rows 3 and 4 are the warp itself.
Matrix6 second_order_matrix(const Vector12& p) {
  const double u = p(0), a = 1.0 + p(1), b = p(2), v = p(3), c = p(4), d = 1.0 + p(5);
  const double uxx = p(6), uxy = p(7), uyy = p(8), vxx = p(9), vxy = p(10), vyy = p(11);
  Matrix6 m;
  m.row(0) << a * a + u * uxx, 2 * (a * b + u * uxy), b * b + u * uyy, 2 * u * a, 2 * u * b, u * u;
  m.row(1) << a * c + 0.5 * (u * vxx + v * uxx), a * d + b * c + u * vxy + v * uxy,
      b * d + 0.5 * (u * vyy + v * uyy), u * c + v * a, u * d + v * b, u * v;
  m.row(2) << c * c + v * vxx, 2 * (c * d + v * vxy), d * d + v * vyy, 2 * v * c, 2 * v * d, v * v;
  m.row(3) << 0.5 * uxx, uxy, 0.5 * uyy, a, b, u;
  m.row(4) << 0.5 * vxx, vxy, 0.5 * vyy, c, d, v;
  m.row(5) << 0, 0, 0, 0, 0, 1;
  return m;
}

Vector12 second_order_parameters(const Matrix6& m) {
  Vector12 p;
  p << m(3, 5), m(3, 3) - 1.0, m(3, 4), m(4, 5), m(4, 3), m(4, 4) - 1.0, 2 * m(3, 0), m(3, 1),
      2 * m(3, 2), 2 * m(4, 0), m(4, 1), 2 * m(4, 2);
  return p;
}

// The warped position of the point (dx, dy) from the facet centre (cx, cy).
inline void second_order_point(const Vector12& p, double cx, double cy, double dx, double dy,
                               double& x, double& y) {
  const double xx = 0.5 * dx * dx, xy = dx * dy, yy = 0.5 * dy * dy;
  x = cx + dx + p(0) + p(1) * dx + p(2) * dy + p(6) * xx + p(7) * xy + p(8) * yy;
  y = cy + dy + p(3) + p(4) * dx + p(5) * dy + p(9) * xx + p(10) * xy + p(11) * yy;
}

// The scratch buffers of the facet being refined, shared by both orders (one facet at a
// time per thread).
Scratch& thread_scratch() {
  thread_local Scratch scratch;
  return scratch;
}

// The reference facet of w x h pixels at (x0, y0) into the scratch buffers: its values
// less their mean and its gradients; the mean, and the sums of the zero-mean values and
// of their squares.
struct FacetValues {
  double mean = 0, sum = 0, norm_sq = 0;
};
FacetValues load_reference_facet(const IcgnReference& reference, int x0, int y0, int width,
                                 int height, Scratch& scratch) {
  const int n = width * height;
  const int pw = scratch.padded_width;
  FacetValues out;
  for (int r = 0; r < height; ++r) {
    const float* v = reference.values.ptr<float>(y0 + r) + x0;
    for (int c = 0; c < width; ++c)
      out.mean += v[c];
  }
  out.mean /= n;
  for (int r = 0; r < height; ++r) {
    const float* v = reference.values.ptr<float>(y0 + r) + x0;
    const float* gx = reference.grad_x.ptr<float>(y0 + r) + x0;
    const float* gy = reference.grad_y.ptr<float>(y0 + r) + x0;
    const std::size_t row = static_cast<std::size_t>(r) * pw;
    for (int c = 0; c < width; ++c) {
      const auto f = static_cast<float>(v[c] - out.mean);
      scratch.f[row + c] = f;
      scratch.gx[row + c] = gx[c];
      scratch.gy[row + c] = gy[c];
      out.sum += f;
      out.norm_sq += static_cast<double>(f) * f;
    }
  }
  return out;
}

// Second order: parameter i (icgn.h order) is the gradient component (i / 3) % 2 (gx, gy)
// times the monomial i % 3 + 3 (i / 6) of (1, dx, dy, dx^2 / 2, dx dy, dy^2 / 2).
constexpr int component_of(int i) {
  return (i / 3) % 2;
}
constexpr int monomial_of(int i) {
  return i % 3 + 3 * (i / 6);
}
// The 21 products m_a m_b (a <= b) of two monomials, numbered row by row.
constexpr int product_index(int a, int b) {
  return a <= b ? a * 6 - a * (a - 1) / 2 + (b - a) : product_index(b, a);
}

// The reference side at second order, as reference_sums: the 12 x 12 Hessian from the 63
// sums of the three gradient products times the 21 monomial products, and the sums of
// the steepest-descent images times f and alone.
struct SecondOrderReferenceSums {
  Matrix12 hessian = Matrix12::Zero();
  Vector12 sd_f = Vector12::Zero(), sd = Vector12::Zero();
};

inline void monomials(const Float8& dx, const Float8& dy, Float8 (&m)[6]) {
  const Float8 half = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
  const Float8 one = {1, 1, 1, 1, 1, 1, 1, 1};
  m[0] = one;
  m[1] = dx;
  m[2] = dy;
  m[3] = half * dx * dx;
  m[4] = dx * dy;
  m[5] = half * dy * dy;
}

GRAINFLOW_SIMD_CLONES
SecondOrderReferenceSums second_order_reference_sums(const Scratch& s) {
  Float8 h[3][21] = {}, sd_f[2][6] = {}, sd[2][6] = {};
  for (std::size_t k = 0; k < s.size(); k += 8) {
    Float8 vf, vgx, vgy, vdx, vdy;
    std::memcpy(&vf, s.f.data() + k, sizeof vf);
    std::memcpy(&vgx, s.gx.data() + k, sizeof vgx);
    std::memcpy(&vgy, s.gy.data() + k, sizeof vgy);
    std::memcpy(&vdx, s.dx.data() + k, sizeof vdx);
    std::memcpy(&vdy, s.dy.data() + k, sizeof vdy);
    Float8 m[6];
    monomials(vdx, vdy, m);
    const Float8 products[3] = {vgx * vgx, vgx * vgy, vgy * vgy};
    for (int p = 0; p < 3; ++p) {
      int q = 0;
      for (int a = 0; a < 6; ++a) {
        const Float8 pa = products[p] * m[a];
        for (int b = a; b < 6; ++b)
          h[p][q++] += pa * m[b];
      }
    }
    const Float8 gradients[2] = {vgx, vgy};
    for (int c = 0; c < 2; ++c) {
      for (int a = 0; a < 6; ++a) {
        const Float8 image = gradients[c] * m[a];
        sd_f[c][a] += image * vf;
        sd[c][a] += image;
      }
    }
  }
  SecondOrderReferenceSums out;
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) {
      out.hessian(i, j) = lane_sum(
          h[component_of(i) + component_of(j)][product_index(monomial_of(i), monomial_of(j))]);
    }
    out.sd_f(i) = lane_sum(sd_f[component_of(i)][monomial_of(i)]);
    out.sd(i) = lane_sum(sd[component_of(i)][monomial_of(i)]);
  }
  return out;
}

// target_sums at second order: g, g^2, f g and the twelve steepest-descent images times g.
struct SecondOrderTargetSums {
  double g = 0, gg = 0, fg = 0;
  Vector12 sd_g = Vector12::Zero();
};

GRAINFLOW_SIMD_CLONES
SecondOrderTargetSums second_order_target_sums(const Scratch& s) {
  Float8 g = {}, gg = {}, fg = {}, sd_g[2][6] = {};
  for (std::size_t k = 0; k < s.size(); k += 8) {
    Float8 vg, vf, vgx, vgy, vdx, vdy;
    std::memcpy(&vg, s.g.data() + k, sizeof vg);
    std::memcpy(&vf, s.f.data() + k, sizeof vf);
    std::memcpy(&vgx, s.gx.data() + k, sizeof vgx);
    std::memcpy(&vgy, s.gy.data() + k, sizeof vgy);
    std::memcpy(&vdx, s.dx.data() + k, sizeof vdx);
    std::memcpy(&vdy, s.dy.data() + k, sizeof vdy);
    g += vg;
    gg += vg * vg;
    fg += vf * vg;
    Float8 m[6];
    monomials(vdx, vdy, m);
    const Float8 t[2] = {vgx * vg, vgy * vg};
    for (int c = 0; c < 2; ++c) {
      for (int a = 0; a < 6; ++a)
        sd_g[c][a] += t[c] * m[a];
    }
  }
  SecondOrderTargetSums out;
  out.g = lane_sum(g);
  out.gg = lane_sum(gg);
  out.fg = lane_sum(fg);
  for (int i = 0; i < 12; ++i)
    out.sd_g(i) = lane_sum(sd_g[component_of(i)][monomial_of(i)]);
  return out;
}

}  // namespace

ShapeFunction shape_function_from_name(const std::string& name) {
  if (name == "first")
    return ShapeFunction::first;
  if (name == "second")
    return ShapeFunction::second;
  if (name == "auto")
    return ShapeFunction::automatic;
  throw ConfigError("unknown shape function '" + name + "' (choose first, second or auto)");
}

std::string shape_function_name(ShapeFunction shape) {
  switch (shape) {
    case ShapeFunction::second:
      return "second";
    case ShapeFunction::automatic:
      return "auto";
    case ShapeFunction::first:
      break;
  }
  return "first";
}

IcgnReference::IcgnReference(const BsplineImage& reference)
    : width(reference.width()), height(reference.height()) {
  reference.pixel_values_gradients(values, grad_x, grad_y);
}

IcgnRefiner::IcgnRefiner(const BsplineImage& reference, const BsplineImage& target,
                         const IcgnParams& params)
    : own_reference_(std::make_unique<const IcgnReference>(reference)),
      reference_(*own_reference_),
      target_(target),
      params_(params) {
  CV_Assert(reference.width() == target.width() && reference.height() == target.height());
}

IcgnRefiner::IcgnRefiner(const IcgnReference& reference, const BsplineImage& target,
                         const IcgnParams& params)
    : reference_(reference), target_(target), params_(params) {
  CV_Assert(reference.width == target.width() && reference.height == target.height());
}

IcgnResult IcgnRefiner::refine(int x0, int y0, int width, int height,
                               const std::array<double, 6>& initial) const {
  switch (params_.shape_function) {
    case ShapeFunction::first:
      break;
    case ShapeFunction::second: {
      IcgnResult start;
      start.p = initial;
      return refine_second(x0, y0, width, height, start, 0.0);
    }
    case ShapeFunction::automatic: {
      const IcgnResult first = refine_first(x0, y0, width, height, initial);
      if (!first.ok || !first.converged)
        return first;
      IcgnResult second = refine_second(x0, y0, width, height, first, params_.curvature_f_limit);
      if (!second.ok || !second.converged)
        return first;
      second.iterations += first.iterations;
      return second;
    }
  }
  return refine_first(x0, y0, width, height, initial);
}

IcgnResult IcgnRefiner::refine_first(int x0, int y0, int width, int height,
                                     const std::array<double, 6>& initial) const {
  IcgnResult result;
  result.p = initial;
  const int n = width * height;
  const double cx = x0 + 0.5 * (width - 1), cy = y0 + 0.5 * (height - 1);

  // Reference facet: zero-mean values and gradients, then the Hessian and the sums of
  // the steepest-descent images, once per facet.
  Scratch& scratch = thread_scratch();
  scratch.resize(width, height);
  const int pw = scratch.padded_width;
  const FacetValues facet = load_reference_facet(reference_, x0, y0, width, height, scratch);
  const double f_mean = facet.mean, f_sum = facet.sum, f_norm_sq = facet.norm_sq;
  const ReferenceSums reference_sum = reference_sums(scratch);
  const Eigen::LDLT<Matrix6> solver(reference_sum.hessian);
  const double f_norm = std::sqrt(f_norm_sq);
  if (solver.info() != Eigen::Success || !(f_norm > 0) || solver.vectorD().minCoeff() <= 0) {
    return result;
  }

  const cv::Mat& coeff = target_.coefficients();
  const float* origin = coeff.ptr<float>(BsplineImage::pad()) + BsplineImage::pad();
  const auto row_step = static_cast<std::ptrdiff_t>(coeff.step1());
  // The target values are summed less the reference mean: sums of values near zero keep
  // more of their digits in single precision.
  const auto g_offset = static_cast<float>(f_mean);
  // Beyond the outer pixel centres the spline is only a mirror image of the inside, which
  // would bias the match: the final warp must keep the facet inside, to a tenth of a pixel
  // (several times the random error under noise, so that a border facet at rest is kept;
  // a sliver that thin adds no measurable bias). Iterates may reach half a pixel further.
  constexpr double final_tolerance = 0.1, iterate_tolerance = 0.5;
  const double min_xy = -iterate_tolerance, max_x = target_.width() - 1.0 + iterate_tolerance,
               max_y = target_.height() - 1.0 + iterate_tolerance;
  const double half_w = 0.5 * width, half_h = 0.5 * height;
  Eigen::Matrix3d warp = warp_matrix(result.p);
  for (int iter = 1; iter <= params_.max_iterations; ++iter) {
    const auto& p = result.p;
    const double a = 1.0 + p[1], b = p[2], e = p[4], d = 1.0 + p[5];
    const double tx = cx + p[0], ty = cy + p[3];
    // An affine warp takes the facet's extremes to its corners: checking those four keeps
    // every warped point inside.
    for (double dx : {x0 - cx, x0 + width - 1 - cx}) {
      for (double dy : {y0 - cy, y0 + height - 1 - cy}) {
        const double x = tx + a * dx + b * dy, y = ty + e * dx + d * dy;
        if (!(x >= min_xy && y >= min_xy && x <= max_x && y <= max_y)) {
          result.left_image = true;
          return result;
        }
      }
    }
    for (int r = 0; r < height; ++r) {
      const double dy = y0 + r - cy;
      const double row_x = tx + b * dy, row_y = ty + d * dy;
      float* g = scratch.g.data() + static_cast<std::size_t>(r) * pw;
      for (int c = 0; c < width; ++c) {
        const double dx = x0 + c - cx;
        g[c] = spline_value(origin, row_step, row_x + a * dx, row_y + e * dx) - g_offset;
      }
    }
    const TargetSums sums = target_sums(scratch);
    const double g_mean = sums.g / n;
    const double g_norm_sq = sums.gg - sums.g * g_mean;
    const double g_norm = std::sqrt(std::max(g_norm_sq, 0.0));
    if (!(g_norm > 0))
      return result;
    // The ZNSSD gradient sum_k sd_k (f_k - ratio (g_k - g_mean)) from the sums, and the
    // ZNCC (1 - ZNSSD / 2 for the normalised residual).
    const double ratio = f_norm / g_norm;
    const Vector6 gradient = reference_sum.sd_f - ratio * (sums.sd_g - g_mean * reference_sum.sd);
    result.zncc = (sums.fg - g_mean * f_sum) / (f_norm * g_norm);
    result.iterations = iter;
    result.intensity_ratio = ratio;
    const Vector6 dp = -solver.solve(gradient);
    std::array<double, 6> delta{};
    for (int i = 0; i < 6; ++i)
      delta[i] = dp(i);
    warp = warp * warp_matrix(delta).inverse();
    result.p = warp_parameters(warp);
    const double step = std::sqrt(dp(0) * dp(0) + dp(3) * dp(3) + std::pow(dp(1) * half_w, 2) +
                                  std::pow(dp(2) * half_h, 2) + std::pow(dp(4) * half_w, 2) +
                                  std::pow(dp(5) * half_h, 2));
    if (!std::isfinite(step))
      return result;
    if (step < params_.tolerance) {
      result.converged = true;
      break;
    }
  }
  // An affine warp takes the facet's extremes to the warped corners.
  const auto& p = result.p;
  for (double dx : {x0 - cx, x0 + width - 1 - cx}) {
    for (double dy : {y0 - cy, y0 + height - 1 - cy}) {
      const double x = cx + p[0] + (1.0 + p[1]) * dx + p[2] * dy;
      const double y = cy + p[3] + p[4] * dx + (1.0 + p[5]) * dy;
      if (x < -final_tolerance || y < -final_tolerance ||
          x > target_.width() - 1.0 + final_tolerance ||
          y > target_.height() - 1.0 + final_tolerance) {
        result.left_image = true;
        return result;
      }
    }
  }
  // What the uncertainty needs, once per facet: the Hessian already made, and the residual
  // from the last iteration's sums (sum r^2 = 2 |f|^2 (1 - ZNCC) for r = f - ratio
  // (g - g_mean); the last step was below the tolerance, so the parameters it was computed
  // at are the converged ones to well under the random error).
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j)
      result.hessian[static_cast<std::size_t>(6 * i + j)] = reference_sum.hessian(i, j);
  }
  const int dof = std::max(n - 8, 1);
  result.residual_variance = std::max(2.0 * f_norm_sq * (1.0 - result.zncc), 0.0) / dof;
  result.ok = true;
  return result;
}

IcgnResult IcgnRefiner::refine_second(int x0, int y0, int width, int height,
                                      const IcgnResult& start, double f_limit) const {
  IcgnResult result;
  result.shape_order = 2;
  result.p = start.p;
  result.curvature = start.curvature;
  const int n = width * height;
  const double cx = x0 + 0.5 * (width - 1), cy = y0 + 0.5 * (height - 1);
  Scratch& scratch = thread_scratch();
  scratch.resize(width, height);
  const int pw = scratch.padded_width;
  const FacetValues facet = load_reference_facet(reference_, x0, y0, width, height, scratch);
  const double f_mean = facet.mean, f_sum = facet.sum, f_norm_sq = facet.norm_sq;
  const SecondOrderReferenceSums reference_sum = second_order_reference_sums(scratch);
  const Eigen::LDLT<Matrix12> solver(reference_sum.hessian);
  const double f_norm = std::sqrt(f_norm_sq);
  if (solver.info() != Eigen::Success || !(f_norm > 0) || solver.vectorD().minCoeff() <= 0)
    return result;

  const cv::Mat& coeff = target_.coefficients();
  const float* origin = coeff.ptr<float>(BsplineImage::pad()) + BsplineImage::pad();
  const auto row_step = static_cast<std::ptrdiff_t>(coeff.step1());
  const auto g_offset = static_cast<float>(f_mean);
  // The same bounds as at first order (refine_first). A quadratic warp need not take the
  // facet's extremes to its corners, but along each pixel row x' and y' are quadratics in
  // dx, whose extremes lie at the row's ends or at their vertex: those are checked.
  constexpr double final_tolerance = 0.1, iterate_tolerance = 0.5;
  const double dx_min = x0 - cx, dx_max = x0 + width - 1 - cx;
  const double dy_min = y0 - cy;
  auto inside = [&](const Vector12& p, double margin) {
    const double x_max = target_.width() - 1.0 + margin, y_max = target_.height() - 1.0 + margin;
    auto check = [&](double dx, double dy) {
      double x, y;
      second_order_point(p, cx, cy, dx, dy, x, y);
      return x >= -margin && y >= -margin && x <= x_max && y <= y_max;
    };
    for (int r = 0; r < height; ++r) {
      const double dy = dy_min + r;
      if (!check(dx_min, dy) || !check(dx_max, dy))
        return false;
      // d/ddx of x' and y' along the row vanish at these dx.
      for (const auto& [linear, quadratic] :
           {std::pair{1.0 + p(1) + p(7) * dy, p(6)}, std::pair{p(4) + p(10) * dy, p(9)}}) {
        if (quadratic != 0) {
          const double vertex = -linear / quadratic;
          if (vertex > dx_min && vertex < dx_max && !check(vertex, dy))
            return false;
        }
      }
    }
    return true;
  };
  const double half_w = 0.5 * width, half_h = 0.5 * height;
  Vector12 p;
  p << start.p[0], start.p[1], start.p[2], start.p[3], start.p[4], start.p[5], start.curvature[0],
      start.curvature[1], start.curvature[2], start.curvature[3], start.curvature[4],
      start.curvature[5];
  Matrix6 warp = second_order_matrix(p);
  for (int iter = 1; iter <= params_.max_iterations; ++iter) {
    if (!inside(p, iterate_tolerance)) {
      result.left_image = true;
      return result;
    }
    for (int r = 0; r < height; ++r) {
      const double dy = dy_min + r;
      float* g = scratch.g.data() + static_cast<std::size_t>(r) * pw;
      for (int c = 0; c < width; ++c) {
        double x, y;
        second_order_point(p, cx, cy, dx_min + c, dy, x, y);
        g[c] = spline_value(origin, row_step, x, y) - g_offset;
      }
    }
    const SecondOrderTargetSums sums = second_order_target_sums(scratch);
    const double g_mean = sums.g / n;
    const double g_norm = std::sqrt(std::max(sums.gg - sums.g * g_mean, 0.0));
    if (!(g_norm > 0))
      return result;
    const double ratio = f_norm / g_norm;
    const Vector12 gradient = reference_sum.sd_f - ratio * (sums.sd_g - g_mean * reference_sum.sd);
    result.zncc = (sums.fg - g_mean * f_sum) / (f_norm * g_norm);
    result.iterations = iter;
    result.intensity_ratio = ratio;
    const Vector12 dp = -solver.solve(gradient);
    if (iter == 1 && f_limit > 0) {
      // The residual sum of squares and the Gauss-Newton prediction of what the step
      // would take off it (icgn.h, automatic).
      const double residual = 2.0 * f_norm_sq * (1.0 - result.zncc);
      const double reduction = -gradient.dot(dp);
      const double f_statistic =
          (reduction / 6.0) / (std::max(residual - reduction, 1e-300) / std::max(n - 14, 1));
      if (!(f_statistic > f_limit))
        return result;
    }
    warp = warp * second_order_matrix(dp).inverse();
    p = second_order_parameters(warp);
    const double step = std::sqrt(
        dp(0) * dp(0) + dp(3) * dp(3) + std::pow(dp(1) * half_w, 2) + std::pow(dp(2) * half_h, 2) +
        std::pow(dp(4) * half_w, 2) + std::pow(dp(5) * half_h, 2) +
        std::pow(0.5 * dp(6) * half_w * half_w, 2) + std::pow(dp(7) * half_w * half_h, 2) +
        std::pow(0.5 * dp(8) * half_h * half_h, 2) + std::pow(0.5 * dp(9) * half_w * half_w, 2) +
        std::pow(dp(10) * half_w * half_h, 2) + std::pow(0.5 * dp(11) * half_h * half_h, 2));
    for (int i = 0; i < 6; ++i) {
      result.p[static_cast<std::size_t>(i)] = p(i);
      result.curvature[static_cast<std::size_t>(i)] = p(6 + i);
    }
    if (!std::isfinite(step))
      return result;
    if (step < params_.tolerance) {
      result.converged = true;
      break;
    }
  }
  if (!inside(p, final_tolerance)) {
    result.left_image = true;
    return result;
  }
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j)
      result.hessian[static_cast<std::size_t>(12 * i + j)] = reference_sum.hessian(i, j);
  }
  const int dof = std::max(n - 14, 1);
  result.residual_variance = std::max(2.0 * f_norm_sq * (1.0 - result.zncc), 0.0) / dof;
  result.ok = true;
  return result;
}

}  // namespace grainflow::dic
