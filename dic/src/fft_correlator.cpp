#include "grainflow/dic/fft_correlator.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <string>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"

namespace grainflow::dic {

namespace {

// FFTW's planner is not thread-safe; executing a finished plan is.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

template <class T>
struct FftwFree {
  void operator()(T* p) const { fftwf_free(p); }
};
template <class T>
using FftwBuffer = std::unique_ptr<T[], FftwFree<T>>;

template <class T>
FftwBuffer<T> fftw_alloc(std::size_t n) {
  auto* p = static_cast<T*>(fftwf_malloc(sizeof(T) * n));
  if (p == nullptr)
    throw std::bad_alloc();
  return FftwBuffer<T>(p);
}

}  // namespace

std::string export_fft_wisdom() {
  std::lock_guard lock(planner_mutex());
  char* text = fftwf_export_wisdom_to_string();
  if (text == nullptr)
    return {};
  std::string out(text);
  std::free(text);  // FFTW allocates it with malloc
  return out;
}

bool import_fft_wisdom(const std::string& wisdom) {
  std::lock_guard lock(planner_mutex());
  return fftwf_import_wisdom_from_string(wisdom.c_str()) != 0;
}

void import_fft_wisdom_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return;
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof())
    throw InputError(path.string() + ": cannot read the FFTW wisdom file");
  if (!import_fft_wisdom(text))
    throw InputError(path.string() + ": not FFTW wisdom of this FFTW build");
}

void export_fft_wisdom_file(const std::filesystem::path& path) {
  write_text_file_atomic(path, export_fft_wisdom());
}

struct FftCorrelator::Plans {
  int width = 0, height = 0;  // window size
  fftwf_plan forward = nullptr, inverse = nullptr;
  std::size_t real_size() const { return static_cast<std::size_t>(width) * height; }
  std::size_t complex_size() const { return static_cast<std::size_t>(width / 2 + 1) * height; }

  Plans(int w, int h) : width(w), height(h) {
    auto real = fftw_alloc<float>(real_size());
    auto spec = fftw_alloc<fftwf_complex>(complex_size());
    std::lock_guard lock(planner_mutex());
    forward = fftwf_plan_dft_r2c_2d(height, width, real.get(), spec.get(), FFTW_MEASURE);
    inverse = fftwf_plan_dft_c2r_2d(height, width, spec.get(), real.get(), FFTW_MEASURE);
  }
  ~Plans() {
    std::lock_guard lock(planner_mutex());
    fftwf_destroy_plan(forward);
    fftwf_destroy_plan(inverse);
  }
  Plans(const Plans&) = delete;
  Plans& operator=(const Plans&) = delete;

  // One set of plans per window size for the whole process, shared while in use.
  static std::shared_ptr<const Plans> get(int w, int h) {
    static std::mutex cache_mutex;
    static std::map<std::pair<int, int>, std::weak_ptr<const Plans>> cache;
    std::lock_guard lock(cache_mutex);
    auto& slot = cache[{w, h}];
    if (auto existing = slot.lock())
      return existing;
    auto made = std::make_shared<const Plans>(w, h);
    slot = made;
    return made;
  }
};

namespace {

// The buffers one thread needs for one window size, aligned for FFTW's SIMD plans.
struct Workspace {
  explicit Workspace(std::size_t real_n, std::size_t complex_n, std::size_t lags)
      : facet(fftw_alloc<float>(real_n)),
        window(fftw_alloc<float>(real_n)),
        product(fftw_alloc<float>(real_n)),
        facet_spectrum(fftw_alloc<fftwf_complex>(complex_n)),
        window_spectrum(fftw_alloc<fftwf_complex>(complex_n)),
        surface(lags) {}
  FftwBuffer<float> facet, window, product;
  FftwBuffer<fftwf_complex> facet_spectrum, window_spectrum;
  std::vector<float> surface;  // ZNCC at every lag
};

// Constant grey levels (up to rounding) carry no texture.
bool negligible_variance(double variance, double mean) {
  return variance <= 1e-8 * std::max(1.0, mean * mean);
}

// Subpixel offset along one axis of the peak at `peak` of n samples. On the first or last
// sample the fit uses the three samples next to it, whose centre is then not the peak.
template <class Sample>
double axis_offset(SubpixelMethod method, Sample sample, int peak, int n) {
  if (n < 3)
    return 0.0;
  const int centre = std::clamp(peak, 1, n - 2);
  const double m = sample(centre - 1), z = sample(centre), p = sample(centre + 1);
  std::optional<double> d;
  if (method != SubpixelMethod::parabolic)
    d = gaussian_peak_3pt(m, z, p);
  if (!d)
    d = parabolic_peak_3pt(m, z, p);
  if (!d)
    return 0.0;
  const double offset = (centre - peak) + *d;
  return std::abs(offset) < 1.0 ? offset : 0.0;
}

// Summed-area tables (rows + 1) x (cols + 1) of an image and of its square, written here
// rather than with cv::integral so that no OpenCV worker pool competes with the OpenMP
// threads of the facet loop.
void summed_area_tables(const cv::Mat& image, cv::Mat& sum, cv::Mat& sum_sq) {
  sum.create(image.rows + 1, image.cols + 1, CV_64F);
  sum_sq.create(image.rows + 1, image.cols + 1, CV_64F);
  std::fill(sum.ptr<double>(0), sum.ptr<double>(0) + sum.cols, 0.0);
  std::fill(sum_sq.ptr<double>(0), sum_sq.ptr<double>(0) + sum_sq.cols, 0.0);
  for (int r = 0; r < image.rows; ++r) {
    const float* src = image.ptr<float>(r);
    const double* s_prev = sum.ptr<double>(r);
    const double* q_prev = sum_sq.ptr<double>(r);
    double* s_row = sum.ptr<double>(r + 1);
    double* q_row = sum_sq.ptr<double>(r + 1);
    double line_s = 0, line_q = 0;
    s_row[0] = q_row[0] = 0;
    for (int c = 0; c < image.cols; ++c) {
      const double g = src[c];
      line_s += g;
      line_q += g * g;
      s_row[c + 1] = s_prev[c + 1] + line_s;
      q_row[c + 1] = q_prev[c + 1] + line_q;
    }
  }
}

// The smallest n' >= n whose prime factors are 2, 3, 5 and 7: FFTW is several times
// slower on sizes with large prime factors (41 = 33 + 2 * 4 is prime).
int fft_friendly_size(int n) {
  for (int m = std::max(n, 1);; ++m) {
    int r = m;
    for (int p : {2, 3, 5, 7}) {
      while (r % p == 0)
        r /= p;
    }
    if (r == 1)
      return m;
  }
}

}  // namespace

int search_window_size(int facet, int margin) {
  return fft_friendly_size(facet + 2 * margin);
}

FftCorrelator::FftCorrelator(const CorrelatorParams& params) : params_(params) {
  if (params.facet_width <= 0 || params.facet_height <= 0) {
    throw ConfigError("facet size " + std::to_string(params.facet_width) + "x" +
                      std::to_string(params.facet_height) + " px: must be positive");
  }
  if (params.search_margin < 0) {
    throw ConfigError("search margin " + std::to_string(params.search_margin) +
                      " px: must not be negative");
  }
  plans_ = Plans::get(fft_friendly_size(params.facet_width + 2 * params.search_margin),
                      fft_friendly_size(params.facet_height + 2 * params.search_margin));
}

FftCorrelator::~FftCorrelator() = default;

std::vector<PeakResult> FftCorrelator::correlate(const cv::Mat& reference, const cv::Mat& target,
                                                 const std::vector<cv::Point2d>& centres,
                                                 const std::vector<unsigned char>& active,
                                                 const std::vector<cv::Point2d>* predictor) const {
  CV_Assert(reference.type() == CV_32F && target.type() == CV_32F);
  CV_Assert(reference.size() == target.size() && active.size() == centres.size());
  CV_Assert(predictor == nullptr || predictor->size() == centres.size());
  const int fw = params_.facet_width, fh = params_.facet_height;
  const int ww = plans_->width, wh = plans_->height;
  if (ww > target.cols || wh > target.rows) {
    throw ConfigError("search window " + std::to_string(ww) + "x" + std::to_string(wh) +
                      " px (facet plus twice the search margin) is larger than the image (" +
                      std::to_string(target.cols) + "x" + std::to_string(target.rows) + " px)");
  }
  const int lags_x = ww - fw + 1, lags_y = wh - fh + 1;
  const double n = static_cast<double>(fw) * fh;
  const double fft_scale = 1.0 / static_cast<double>(plans_->real_size());
  const auto count = static_cast<std::ptrdiff_t>(centres.size());
  std::vector<PeakResult> results(centres.size());
  // Summed-area tables of g and g^2 over the whole target, once per call: the local sums
  // under the facet footprint at every lag of every window are four lookups each
  // (double: the variance is a difference of large sums).
  // Kept per calling thread: fresh megabytes for every pair would cost a page fault per
  // page, which is most of the time of a small pair on a virtual machine.
  thread_local cv::Mat own_sum, own_sum_sq;
  summed_area_tables(target, own_sum, own_sum_sq);
  // The OpenMP threads below read the calling thread's tables, not their own.
  const cv::Mat& sum = own_sum;
  const cv::Mat& sum_sq = own_sum_sq;

#pragma omp parallel
  {
    Workspace ws(plans_->real_size(), plans_->complex_size(),
                 static_cast<std::size_t>(lags_x) * lags_y);
#pragma omp for schedule(dynamic, 8)
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      PeakResult& out = results[i];
      if (!active[i]) {
        out.status = FacetStatus::masked;
        continue;
      }
      // A facet reaching past the image (a coarse pass at a border) is moved inside.
      const int x0 = std::clamp(static_cast<int>(std::lround(centres[i].x - 0.5 * (fw - 1))), 0,
                                reference.cols - fw);
      const int y0 = std::clamp(static_cast<int>(std::lround(centres[i].y - 0.5 * (fh - 1))), 0,
                                reference.rows - fh);

      // Zero-mean facet, zero-padded to the window size.
      double mean = 0;
      for (int r = 0; r < fh; ++r) {
        const float* src = reference.ptr<float>(y0 + r) + x0;
        for (int c = 0; c < fw; ++c)
          mean += src[c];
      }
      mean /= n;
      double norm_sq = 0;
      std::fill(ws.facet.get(), ws.facet.get() + plans_->real_size(), 0.0f);
      for (int r = 0; r < fh; ++r) {
        const float* src = reference.ptr<float>(y0 + r) + x0;
        float* dst = ws.facet.get() + static_cast<std::size_t>(r) * ww;
        for (int c = 0; c < fw; ++c) {
          const double d = src[c] - mean;
          dst[c] = static_cast<float>(d);
          norm_sq += d * d;
        }
      }
      if (negligible_variance(norm_sq / n, mean)) {
        out.status = FacetStatus::no_texture;
        continue;
      }

      int shift_x = 0, shift_y = 0;
      if (predictor != nullptr) {
        shift_x = static_cast<int>(std::lround((*predictor)[i].x));
        shift_y = static_cast<int>(std::lround((*predictor)[i].y));
      }
      // The window is centred on the predicted position; it may be a little larger than
      // facet + 2 margin (an FFT-friendly size), which only widens the search.
      const int wx = std::clamp(x0 + shift_x - (ww - fw) / 2, 0, target.cols - ww);
      const int wy = std::clamp(y0 + shift_y - (wh - fh) / 2, 0, target.rows - wh);

      for (int r = 0; r < wh; ++r) {
        const float* src = target.ptr<float>(wy + r) + wx;
        std::copy(src, src + ww, ws.window.get() + static_cast<std::size_t>(r) * ww);
      }

      fftwf_execute_dft_r2c(plans_->forward, ws.facet.get(), ws.facet_spectrum.get());
      fftwf_execute_dft_r2c(plans_->forward, ws.window.get(), ws.window_spectrum.get());
      // conj(F) G: the correlation sum_x f(x) g(x + lag).
      for (std::size_t k = 0; k < plans_->complex_size(); ++k) {
        const float fr = ws.facet_spectrum[k][0], fi = ws.facet_spectrum[k][1];
        const float gr = ws.window_spectrum[k][0], gi = ws.window_spectrum[k][1];
        ws.window_spectrum[k][0] = fr * gr + fi * gi;
        ws.window_spectrum[k][1] = fr * gi - fi * gr;
      }
      fftwf_execute_dft_c2r(plans_->inverse, ws.window_spectrum.get(), ws.product.get());

      int best = 0;
      float best_value = -std::numeric_limits<float>::infinity();
      for (int ly = 0; ly < lags_y; ++ly) {
        const double* s0 = sum.ptr<double>(wy + ly) + wx;
        const double* s1 = sum.ptr<double>(wy + ly + fh) + wx;
        const double* q0 = sum_sq.ptr<double>(wy + ly) + wx;
        const double* q1 = sum_sq.ptr<double>(wy + ly + fh) + wx;
        const float* prod = ws.product.get() + static_cast<std::size_t>(ly) * ww;
        float* surf = ws.surface.data() + static_cast<std::size_t>(ly) * lags_x;
        for (int lx = 0; lx < lags_x; ++lx) {
          const double s = s1[lx + fw] - s1[lx] - s0[lx + fw] + s0[lx];
          const double q = q1[lx + fw] - q1[lx] - q0[lx + fw] + q0[lx];
          const double var_n = q - s * s / n;
          double zncc = 0;
          if (!negligible_variance(var_n / n, s / n)) {
            zncc = prod[lx] * fft_scale / std::sqrt(norm_sq * var_n);
            zncc = std::clamp(zncc, -1.0, 1.0);
          }
          surf[lx] = static_cast<float>(zncc);
          if (surf[lx] > best_value) {
            best_value = surf[lx];
            best = ly * lags_x + lx;
          }
        }
      }
      const int px = best % lags_x, py = best / lags_x;
      auto at = [&](int x, int y) { return ws.surface[static_cast<std::size_t>(y) * lags_x + x]; };

      // Second peak: the highest local maximum outside the 3x3 block of the first.
      float second = -std::numeric_limits<float>::infinity();
      for (int y = 0; y < lags_y; ++y) {
        for (int x = 0; x < lags_x; ++x) {
          if (std::abs(x - px) <= 1 && std::abs(y - py) <= 1)
            continue;
          const float c = at(x, y);
          if (c <= second)
            continue;
          bool is_max = true;
          for (int dy = -1; dy <= 1 && is_max; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const int xx = x + dx, yy = y + dy;
              if ((dx != 0 || dy != 0) && xx >= 0 && yy >= 0 && xx < lags_x && yy < lags_y &&
                  at(xx, yy) > c) {
                is_max = false;
                break;
              }
            }
          }
          if (is_max)
            second = c;
        }
      }
      out.zncc = best_value;
      out.peak_ratio = second > 0 ? best_value / second : std::numeric_limits<float>::infinity();

      // A peak on the border of the tested lags may have its true maximum beyond, unless
      // that border is the image's own (no lag beyond it exists).
      const bool edge_x = px == 0 || px == lags_x - 1, edge_y = py == 0 || py == lags_y - 1;
      const bool image_edge_x =
          (px == 0 && wx == 0) || (px == lags_x - 1 && wx == target.cols - ww);
      const bool image_edge_y =
          (py == 0 && wy == 0) || (py == lags_y - 1 && wy == target.rows - wh);
      out.at_search_edge = (edge_x && !image_edge_x) || (edge_y && !image_edge_y);
      double dx = 0, dy = 0;
      if (px > 0 && py > 0 && px < lags_x - 1 && py < lags_y - 1) {
        std::array<std::array<double, 3>, 3> c{};
        for (int j = 0; j < 3; ++j) {
          for (int k = 0; k < 3; ++k)
            c[j][k] = at(px + k - 1, py + j - 1);
        }
        const auto offset = subpixel_offset(params_.subpixel, c);
        dx = offset[0];
        dy = offset[1];
      } else {
        dx = axis_offset(
            params_.subpixel, [&](int k) { return at(k, py); }, px, lags_x);
        dy = axis_offset(
            params_.subpixel, [&](int k) { return at(px, k); }, py, lags_y);
      }
      out.u = (wx + px - x0) + dx;
      out.v = (wy + py - y0) + dy;
      out.status = FacetStatus::valid;
    }
  }
  return results;
}

}  // namespace grainflow::dic
