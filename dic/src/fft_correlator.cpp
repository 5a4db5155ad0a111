#include "grainflow/dic/fft_correlator.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "simd.h"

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

bool negligible_variance(double variance, double mean) {
  return variance <= 1e-8 * std::max(1.0, mean * mean);
}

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

// The 1-D complex transforms of a window row, forward and backward. Each carries two
// real rows at once (one as the real part, one as the imaginary part), which FFTW does
// faster than one real row in a real transform. The window width alone sets them.
struct FftCorrelator::Plans {
  int width = 0;
  fftwf_plan forward = nullptr, backward = nullptr;
  int bins() const { return width / 2 + 1; }  // of the spectrum of one real row

  explicit Plans(int w) : width(w) {
    auto in = fftw_alloc<fftwf_complex>(static_cast<std::size_t>(width));
    auto out = fftw_alloc<fftwf_complex>(static_cast<std::size_t>(width));
    std::lock_guard lock(planner_mutex());
    forward = fftwf_plan_dft_1d(width, in.get(), out.get(), FFTW_FORWARD, FFTW_MEASURE);
    backward = fftwf_plan_dft_1d(width, in.get(), out.get(), FFTW_BACKWARD, FFTW_MEASURE);
  }
  ~Plans() {
    std::lock_guard lock(planner_mutex());
    fftwf_destroy_plan(forward);
    fftwf_destroy_plan(backward);
  }
  Plans(const Plans&) = delete;
  Plans& operator=(const Plans&) = delete;

  // One set of plans per window width for the whole process, shared while in use.
  static std::shared_ptr<const Plans> get(int w) {
    static std::mutex cache_mutex;
    static std::map<int, std::weak_ptr<const Plans>> cache;
    std::lock_guard lock(cache_mutex);
    auto& slot = cache[w];
    if (auto existing = slot.lock())
      return existing;
    auto made = std::make_shared<const Plans>(w);
    slot = made;
    return made;
  }
};

namespace {

// Spectra of image rows, each of one segment of its row. Facets in one column of the grid
// use the same rows at the same x, so each row is transformed once for all of them. Rows
// are transformed in fixed pairs (2j, 2j + 1), so a row's spectrum is always the same
// bits whichever facet asked for it first: which facets share it changes no result.
// The spectra are twice the true ones (the pair's separation leaves out a factor 1/2).
struct RowSpectra {
  std::vector<int> segment_x;  // x of the segment whose spectrum a row holds; kNone: none
  std::vector<float> re, im;   // row-major, `stride` bins per row (zero beyond the last bin)
  int stride = 0;              // a multiple of 8
  static constexpr int kNone = std::numeric_limits<int>::min();

  void reset(int rows, int row_stride) {
    stride = row_stride;
    segment_x.assign(static_cast<std::size_t>(rows), kNone);
    re.assign(static_cast<std::size_t>(rows) * stride, 0.0f);
    im.assign(static_cast<std::size_t>(rows) * stride, 0.0f);
  }
  float* re_row(int r) { return re.data() + static_cast<std::size_t>(r) * stride; }
  float* im_row(int r) { return im.data() + static_cast<std::size_t>(r) * stride; }
  const float* re_row(int r) const { return re.data() + static_cast<std::size_t>(r) * stride; }
  const float* im_row(int r) const { return im.data() + static_cast<std::size_t>(r) * stride; }
};

// The two buffers of a transform, aligned for FFTW's SIMD plans (a plan runs only on
// arrays aligned as those it was made with).
struct Workspace {
  explicit Workspace(int width)
      : in(fftw_alloc<fftwf_complex>(static_cast<std::size_t>(width))),
        out(fftw_alloc<fftwf_complex>(static_cast<std::size_t>(width))) {}
  FftwBuffer<fftwf_complex> in, out;
};

// Row caches, correlation sums and the surface, kept per thread from call to call: fresh
// memory for every pair would cost a page fault per page (see summed_area_tables below).
struct ThreadBuffers {
  RowSpectra reference_rows, target_rows;
  std::vector<float> sum_re, sum_im;  // per vertical lag, `stride` bins each
  std::vector<float> products;        // per lag: correlation of the offset images
  std::vector<float> surface;         // ZNCC at every lag
};

ThreadBuffers& thread_buffers() {
  thread_local ThreadBuffers buffers;
  return buffers;
}

// Makes row r of `rows` hold the spectrum of `count` pixels of `image` from x, less
// `offset`, zero-padded to the plan's width: transforms r with its partner row.
void transform_row_pair(fftwf_plan forward, int width, Workspace& ws, const cv::Mat& image, int x,
                        int count, float offset, int r, RowSpectra& rows) {
  const int even = r & ~1, odd = even + 1;
  const float* a = image.ptr<float>(even) + x;
  const float* b = odd < image.rows ? image.ptr<float>(odd) + x : nullptr;
  fftwf_complex* in = ws.in.get();
  for (int c = 0; c < count; ++c) {
    in[c][0] = a[c] - offset;
    in[c][1] = b != nullptr ? b[c] - offset : 0.0f;
  }
  for (int c = count; c < width; ++c)
    in[c][0] = in[c][1] = 0.0f;
  fftwf_execute_dft(forward, in, ws.out.get());
  // The spectra of the real part and of the imaginary part from the Hermitian symmetry
  // of each: A = X(k) + conj X(n - k), B = -i (X(k) - conj X(n - k)), both times 2.
  const fftwf_complex* out = ws.out.get();
  float *are = rows.re_row(even), *aim = rows.im_row(even);
  float* bre = odd < image.rows ? rows.re_row(odd) : nullptr;
  float* bim = odd < image.rows ? rows.im_row(odd) : nullptr;
  const int bins = width / 2 + 1;
  for (int k = 0; k < bins; ++k) {
    const fftwf_complex& p = out[k];
    const fftwf_complex& q = out[k == 0 ? 0 : width - k];
    are[k] = p[0] + q[0];
    aim[k] = p[1] - q[1];
    if (bre != nullptr) {
      bre[k] = p[1] + q[1];
      bim[k] = q[0] - p[0];
    }
  }
  rows.segment_x[even] = x;
  if (odd < image.rows)
    rows.segment_x[odd] = x;
}

// Starts fetching `bytes` from `begin` into the caches.
void prefetch(const void* begin, std::size_t bytes) {
  const char* p = static_cast<const char*>(begin);
  for (std::size_t at = 0; at < bytes; at += 64)
    __builtin_prefetch(p + at);
  __builtin_prefetch(p + bytes - 1);
}

// Starts fetching the pixels that ensure_rows() with the same arguments will transform.
void prefetch_rows(const cv::Mat& image, int x, int segment, int first, int count,
                   const RowSpectra& rows) {
  for (int r = first; r < first + count; ++r) {
    if (rows.segment_x[r] != x)
      prefetch(image.ptr<float>(r) + x, sizeof(float) * segment);
  }
}

// Makes rows [first, first + count) of `rows` hold the spectra of the segments at x.
void ensure_rows(fftwf_plan forward, int width, Workspace& ws, const cv::Mat& image, int x,
                 int segment, float offset, int first, int count, RowSpectra& rows) {
  for (int r = first; r < first + count; ++r) {
    if (rows.segment_x[r] != x)
      transform_row_pair(forward, width, ws, image, x, segment, offset, r, rows);
  }
}

// sum over y < rows of conj(F[first_f + y]) G[first_g + y], bin by bin: the correlation
// along y at one vertical lag, for every horizontal frequency. Eight bins at a time keep
// their sums in registers over the whole column.
GRAINFLOW_SIMD_CLONES
void correlate_columns(const RowSpectra& f, int first_f, const RowSpectra& g, int first_g, int rows,
                       float* out_re, float* out_im) {
  for (int b0 = 0; b0 < f.stride; b0 += 8) {
    Float8 sum_re = {}, sum_im = {};
    for (int y = 0; y < rows; ++y) {
      Float8 fr, fi, gr, gi;
      std::memcpy(&fr, f.re_row(first_f + y) + b0, sizeof fr);
      std::memcpy(&fi, f.im_row(first_f + y) + b0, sizeof fi);
      std::memcpy(&gr, g.re_row(first_g + y) + b0, sizeof gr);
      std::memcpy(&gi, g.im_row(first_g + y) + b0, sizeof gi);
      sum_re += fr * gr + fi * gi;
      sum_im += fr * gi - fi * gr;
    }
    std::memcpy(out_re + b0, &sum_re, sizeof sum_re);
    std::memcpy(out_im + b0, &sum_im, sizeof sum_im);
  }
}

// The correlations along x of two vertical lags from their half spectra P1, P2 (Hermitian
// signals: real results) with one complex transform of P1 + i P2: the real part of the
// result is the first, the imaginary part the second. Unnormalised, as FFTW's are.
void inverse_pair(fftwf_plan backward, int width, Workspace& ws, const float* p1_re,
                  const float* p1_im, const float* p2_re, const float* p2_im, int lags,
                  float* first, float* second) {
  fftwf_complex* in = ws.in.get();
  const int bins = width / 2 + 1;
  for (int k = 0; k < bins; ++k) {
    in[k][0] = p1_re[k] - p2_im[k];
    in[k][1] = p1_im[k] + p2_re[k];
  }
  for (int k = 1; k < width - bins + 1; ++k) {
    in[width - k][0] = p1_re[k] + p2_im[k];
    in[width - k][1] = p2_re[k] - p1_im[k];
  }
  fftwf_execute_dft(backward, in, ws.out.get());
  const fftwf_complex* out = ws.out.get();
  for (int l = 0; l < lags; ++l) {
    first[l] = out[l][0];
    if (second != nullptr)
      second[l] = out[l][1];
  }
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
  // Two rows at a time: their running sums along the row are independent chains of
  // additions, which the processor then overlaps.
  int r = 0;
  for (; r + 1 < image.rows; r += 2) {
    const float* src0 = image.ptr<float>(r);
    const float* src1 = image.ptr<float>(r + 1);
    const double* s_prev = sum.ptr<double>(r);
    const double* q_prev = sum_sq.ptr<double>(r);
    double* s0 = sum.ptr<double>(r + 1);
    double* q0 = sum_sq.ptr<double>(r + 1);
    double* s1 = sum.ptr<double>(r + 2);
    double* q1 = sum_sq.ptr<double>(r + 2);
    double line_s0 = 0, line_q0 = 0, line_s1 = 0, line_q1 = 0;
    s0[0] = q0[0] = s1[0] = q1[0] = 0;
    for (int c = 0; c < image.cols; ++c) {
      const double g0 = src0[c], g1 = src1[c];
      line_s0 += g0;
      line_q0 += g0 * g0;
      line_s1 += g1;
      line_q1 += g1 * g1;
      s0[c + 1] = s_prev[c + 1] + line_s0;
      q0[c + 1] = q_prev[c + 1] + line_q0;
      s1[c + 1] = s0[c + 1] + line_s1;
      q1[c + 1] = q0[c + 1] + line_q1;
    }
  }
  for (; r < image.rows; ++r) {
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

// Threads a parallel region may use here.
int max_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// Sum of a summed-area table over the box [x, x + w) x [y, y + h).
double box_sum(const cv::Mat& table, int x, int y, int w, int h) {
  return table.at<double>(y + h, x + w) - table.at<double>(y + h, x) - table.at<double>(y, x + w) +
         table.at<double>(y, x);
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
  window_width_ = search_window_size(params.facet_width, params.search_margin);
  window_height_ = search_window_size(params.facet_height, params.search_margin);
  plans_ = Plans::get(window_width_);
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
  const int ww = window_width_, wh = window_height_;
  if (ww > target.cols || wh > target.rows) {
    throw ConfigError("search window " + std::to_string(ww) + "x" + std::to_string(wh) +
                      " px (facet plus twice the search margin) is larger than the image (" +
                      std::to_string(target.cols) + "x" + std::to_string(target.rows) + " px)");
  }
  const Plans& plans = *plans_;
  const int lags_x = ww - fw + 1, lags_y = wh - fh + 1;
  const int stride = (plans.bins() + 7) / 8 * 8;  // whole SIMD vectors per row
  const double n = static_cast<double>(fw) * fh;
  // FFTW's transforms are unnormalised, and both row spectra are twice the true ones.
  const double inverse_scale = 0.25 / ww;
  const auto count = static_cast<std::ptrdiff_t>(centres.size());
  std::vector<PeakResult> results(centres.size());

  // Summed-area tables of both images, once per call: the facet's mean and norm and the
  // window's local sums of g and g^2 under the facet footprint at every lag are four
  // lookups each (double: the variance is a difference of large sums).
  // Kept per calling thread: fresh megabytes for every pair would cost a page fault per
  // page, which is most of the time of a small pair on a virtual machine.
  thread_local cv::Mat own_sum, own_sum_sq, own_ref_sum, own_ref_sum_sq;
  // The OpenMP threads below fill and read the calling thread's tables, not their own.
  cv::Mat& sum_table = own_sum;
  cv::Mat& sum_sq_table = own_sum_sq;
  cv::Mat& ref_sum_table = own_ref_sum;
  cv::Mat& ref_sum_sq_table = own_ref_sum_sq;
  const bool same_images = reference.data == target.data && reference.step == target.step;
  // The two images' tables at once where a second thread is allowed (each is one
  // sequential pass, the part of a pair that the facet loop cannot share out).
#pragma omp parallel sections if (!same_images && max_threads() > 1)
  {
#pragma omp section
    summed_area_tables(target, sum_table, sum_sq_table);
#pragma omp section
    {
      if (!same_images)
        summed_area_tables(reference, ref_sum_table, ref_sum_sq_table);
    }
  }
  const cv::Mat& sum = sum_table;
  const cv::Mat& sum_sq = sum_sq_table;
  const cv::Mat& ref_sum = same_images ? sum_table : ref_sum_table;
  const cv::Mat& ref_sum_sq = same_images ? sum_sq_table : ref_sum_sq_table;
  // Each image less its mean before the transforms, so that the correlation sums carry no
  // large constant part whose cancellation would cost single-precision digits.
  const double pixels = static_cast<double>(target.rows) * target.cols;
  const auto ref_offset =
      static_cast<float>(ref_sum.at<double>(ref_sum.rows - 1, ref_sum.cols - 1) / pixels);
  const auto target_offset =
      static_cast<float>(sum.at<double>(sum.rows - 1, sum.cols - 1) / pixels);

  // Facet and window positions; facets in the same column of positions are correlated
  // one after another by one thread, so that they share the transforms of their rows.
  struct Placement {
    int x0 = 0, y0 = 0, wx = 0, wy = 0;
  };
  std::vector<Placement> placement(centres.size());
  std::vector<std::ptrdiff_t> order;
  order.reserve(centres.size());
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    if (!active[i]) {
      results[i].status = FacetStatus::masked;
      continue;
    }
    Placement& at = placement[i];
    // A facet reaching past the image (a coarse pass at a border) is moved inside.
    at.x0 = std::clamp(static_cast<int>(std::lround(centres[i].x - 0.5 * (fw - 1))), 0,
                       reference.cols - fw);
    at.y0 = std::clamp(static_cast<int>(std::lround(centres[i].y - 0.5 * (fh - 1))), 0,
                       reference.rows - fh);
    int shift_x = 0, shift_y = 0;
    if (predictor != nullptr) {
      shift_x = static_cast<int>(std::lround((*predictor)[i].x));
      shift_y = static_cast<int>(std::lround((*predictor)[i].y));
    }
    // The window is centred on the predicted position; it may be a little larger than
    // facet + 2 margin (an FFT-friendly size), which only widens the search.
    at.wx = std::clamp(at.x0 + shift_x - (ww - fw) / 2, 0, target.cols - ww);
    at.wy = std::clamp(at.y0 + shift_y - (wh - fh) / 2, 0, target.rows - wh);
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::ptrdiff_t a, std::ptrdiff_t b) {
    const Placement &pa = placement[a], &pb = placement[b];
    return std::tie(pa.x0, pa.wx, pa.y0) < std::tie(pb.x0, pb.wx, pb.y0);
  });
  // Runs of facets with one facet column (x0 and wx): the unit of work of a thread.
  std::vector<std::size_t> run_begin;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k == 0 || placement[order[k]].x0 != placement[order[k - 1]].x0 ||
        placement[order[k]].wx != placement[order[k - 1]].wx) {
      run_begin.push_back(k);
    }
  }
  run_begin.push_back(order.size());
  const auto runs = static_cast<std::ptrdiff_t>(run_begin.size()) - 1;

#pragma omp parallel
  {
    Workspace ws(ww);
    ThreadBuffers& tb = thread_buffers();
    tb.reference_rows.reset(reference.rows, stride);
    tb.target_rows.reset(target.rows, stride);
    const std::vector<float> zeros(static_cast<std::size_t>(stride), 0.0f);
    tb.sum_re.assign(static_cast<std::size_t>(lags_y) * stride, 0.0f);
    tb.sum_im.assign(static_cast<std::size_t>(lags_y) * stride, 0.0f);
    tb.products.resize(static_cast<std::size_t>(lags_x) * lags_y);
    tb.surface.resize(static_cast<std::size_t>(lags_x) * lags_y);
#pragma omp for schedule(dynamic, 1)
    for (std::ptrdiff_t run = 0; run < runs; ++run) {
      for (std::size_t k = run_begin[run]; k < run_begin[run + 1]; ++k) {
        const std::ptrdiff_t i = order[k];
        PeakResult& out = results[i];
        const auto [x0, y0, wx, wy] = placement[i];
        // The rows of a facet lie a whole image width apart, which the hardware prefetchers
        // do not follow: the next facet's pixels and table entries are asked for now, to
        // arrive while this one is computed.
        if (k + 1 < run_begin[run + 1]) {
          const Placement& next = placement[order[k + 1]];
          prefetch_rows(reference, next.x0, fw, next.y0, fh, tb.reference_rows);
          prefetch_rows(target, next.wx, ww, next.wy, wh, tb.target_rows);
          for (int ly = 0; ly < lags_y; ++ly) {
            for (const cv::Mat* table : {&sum, &sum_sq}) {
              for (int r : {next.wy + ly, next.wy + ly + fh}) {
                prefetch(table->ptr<double>(r) + next.wx, sizeof(double) * lags_x);
                prefetch(table->ptr<double>(r) + next.wx + fw, sizeof(double) * lags_x);
              }
            }
          }
        }

        const double facet_sum = box_sum(ref_sum, x0, y0, fw, fh);
        const double mean = facet_sum / n;
        const double norm_sq =
            std::max(0.0, box_sum(ref_sum_sq, x0, y0, fw, fh) - facet_sum * mean);
        if (negligible_variance(norm_sq / n, mean)) {
          out.status = FacetStatus::no_texture;
          continue;
        }

        // The cross-correlation is a product of spectra along x (the rows, transformed
        // once per row and segment) and a plain sum along y, over the facet's rows and
        // each vertical lag: exact at every lag, and cheaper than 2-D transforms when the
        // window is only a little taller than the facet.
        ensure_rows(plans.forward, ww, ws, reference, x0, fw, ref_offset, y0, fh,
                    tb.reference_rows);
        ensure_rows(plans.forward, ww, ws, target, wx, ww, target_offset, wy, wh, tb.target_rows);
        for (int ly = 0; ly < lags_y; ++ly) {
          correlate_columns(tb.reference_rows, y0, tb.target_rows, wy + ly, fh,
                            tb.sum_re.data() + static_cast<std::size_t>(ly) * stride,
                            tb.sum_im.data() + static_cast<std::size_t>(ly) * stride);
        }
        for (int ly = 0; ly < lags_y; ly += 2) {
          const bool pair = ly + 1 < lags_y;
          const std::size_t a = static_cast<std::size_t>(ly) * stride;
          const std::size_t b = pair ? a + stride : a;
          float* first = tb.products.data() + static_cast<std::size_t>(ly) * lags_x;
          inverse_pair(plans.backward, ww, ws, tb.sum_re.data() + a, tb.sum_im.data() + a,
                       pair ? tb.sum_re.data() + b : zeros.data(),
                       pair ? tb.sum_im.data() + b : zeros.data(), lags_x, first,
                       pair ? first + lags_x : nullptr);
        }

        // Lewis's normalisation: the correlation of the offset images less the facet's
        // mean offset times the window's local sum is the covariance sum.
        const double mean_offset = mean - static_cast<double>(ref_offset);
        const double target_shift = n * static_cast<double>(target_offset);
        int best = 0;
        float best_value = -std::numeric_limits<float>::infinity();
        for (int ly = 0; ly < lags_y; ++ly) {
          const double* s0 = sum.ptr<double>(wy + ly) + wx;
          const double* s1 = sum.ptr<double>(wy + ly + fh) + wx;
          const double* q0 = sum_sq.ptr<double>(wy + ly) + wx;
          const double* q1 = sum_sq.ptr<double>(wy + ly + fh) + wx;
          const float* prod = tb.products.data() + static_cast<std::size_t>(ly) * lags_x;
          float* surf = tb.surface.data() + static_cast<std::size_t>(ly) * lags_x;
          for (int lx = 0; lx < lags_x; ++lx) {
            const double s = s1[lx + fw] - s1[lx] - s0[lx + fw] + s0[lx];
            const double q = q1[lx + fw] - q1[lx] - q0[lx + fw] + q0[lx];
            const double var_n = q - s * s / n;
            double zncc = 0;
            if (!negligible_variance(var_n / n, s / n)) {
              const double covariance = prod[lx] * inverse_scale - mean_offset * (s - target_shift);
              zncc = covariance / std::sqrt(norm_sq * var_n);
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
        auto at = [&](int x, int y) {
          return tb.surface[static_cast<std::size_t>(y) * lags_x + x];
        };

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
            for (int kk = 0; kk < 3; ++kk)
              c[j][kk] = at(px + kk - 1, py + j - 1);
          }
          const auto offset = subpixel_offset(params_.subpixel, c);
          dx = offset[0];
          dy = offset[1];
        } else {
          dx = axis_offset(
              params_.subpixel, [&](int kk) { return at(kk, py); }, px, lags_x);
          dy = axis_offset(
              params_.subpixel, [&](int kk) { return at(px, kk); }, py, lags_y);
        }
        out.u = (wx + px - x0) + dx;
        out.v = (wy + py - y0) + dy;
        out.status = FacetStatus::valid;
      }
    }
  }
  return results;
}

}  // namespace grainflow::dic
