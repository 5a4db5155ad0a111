#pragma once
// The facet field: facets of w x h pixels (non-square allowed, paper A used 60x20) whose
// centres lie every step_x, step_y pixels inside a region of interest, a facet being
// active where at least `min_active_fraction` of its pixels are material (inside the
// rectangle, inside the polygon and non-zero in the mask image).
//
// A facet covers the pixels [x0, x0 + w) x [y0, y0 + h); its centre, the point its
// displacement refers to, is (x0 + (w - 1)/2, y0 + (h - 1)/2) (half-integer for even w).
//
// Threading: immutable after construction; safe to read from any thread.

#include <filesystem>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace grainflow::dic {

struct FacetGridParams {
  int facet_width = 32, facet_height = 32;  // [px]
  int step_x = 16, step_y = 16;             // [px]
  std::optional<cv::Rect> roi;              // default: the whole image
  std::vector<cv::Point2d> polygon;         // vertices [px]; empty: no polygon
  double min_active_fraction = 0.5;         // share of material pixels for an active facet
};

class FacetGrid {
 public:
  // `mask`: CV_8U of the image size, non-zero = material; empty: everything is material.
  // Throws ConfigError for a zero step, a facet larger than the region, a polygon with
  // fewer than three vertices or a region outside the image; InputError when no facet is
  // active (empty mask).
  FacetGrid(cv::Size image_size, const FacetGridParams& params, const cv::Mat& mask = {});

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  std::size_t size() const { return static_cast<std::size_t>(nx_) * ny_; }
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * nx_ + ix; }
  double x(int ix) const { return x0_ + ix * params_.step_x + 0.5 * (params_.facet_width - 1); }
  double y(int iy) const { return y0_ + iy * params_.step_y + 0.5 * (params_.facet_height - 1); }
  double centre_x(std::size_t i) const { return x(static_cast<int>(i % nx_)); }
  double centre_y(std::size_t i) const { return y(static_cast<int>(i / nx_)); }
  bool active(std::size_t i) const { return active_[i] != 0; }
  std::size_t active_count() const { return active_count_; }

  const FacetGridParams& params() const { return params_; }
  cv::Size image_size() const { return image_size_; }
  const cv::Rect& region() const { return region_; }
  // Material pixels (CV_8U, 255 = material) combining ROI, polygon and mask.
  const cv::Mat& material() const { return material_; }

 private:
  FacetGridParams params_;
  cv::Size image_size_;
  cv::Rect region_;
  cv::Mat material_;
  int nx_ = 0, ny_ = 0, x0_ = 0, y0_ = 0;
  std::vector<unsigned char> active_;
  std::size_t active_count_ = 0;
};

// Reads a mask image (non-zero = material). InputError naming the file when it cannot be
// read, has a size other than `expected` (an empty `expected`: any size), or holds no
// material at all.
cv::Mat load_mask(const std::filesystem::path& path, cv::Size expected);

}  // namespace grainflow::dic
