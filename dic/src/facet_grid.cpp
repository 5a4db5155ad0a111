#include "grainflow/dic/facet_grid.h"

#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grainflow/common/error.h"
#include "image_header.h"

namespace grainflow::dic {

namespace {

std::string size_text(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

}  // namespace

FacetGrid::FacetGrid(cv::Size image_size, const FacetGridParams& params, const cv::Mat& mask)
    : params_(params), image_size_(image_size) {
  const auto& p = params_;
  if (p.facet_width <= 0 || p.facet_height <= 0) {
    throw ConfigError("facet size " + size_text(p.facet_width, p.facet_height) +
                      " px: must be positive");
  }
  if (p.step_x <= 0 || p.step_y <= 0) {
    throw ConfigError("step " + size_text(p.step_x, p.step_y) + " px: must be positive");
  }
  if (p.min_active_fraction < 0 || p.min_active_fraction > 1) {
    throw ConfigError("active fraction " + std::to_string(p.min_active_fraction) +
                      ": must be in [0, 1]");
  }
  const cv::Rect image(0, 0, image_size.width, image_size.height);
  region_ = image;
  if (p.roi) {
    region_ = *p.roi & image;
    if (region_.area() == 0 || region_ != *p.roi) {
      throw ConfigError("region of interest x=" + std::to_string(p.roi->x) +
                        " y=" + std::to_string(p.roi->y) + " " +
                        size_text(p.roi->width, p.roi->height) + " px: not inside the image (" +
                        size_text(image.width, image.height) + " px)");
    }
  }
  material_ = cv::Mat::zeros(image_size, CV_8U);
  material_(region_).setTo(255);
  if (!p.polygon.empty()) {
    if (p.polygon.size() < 3) {
      throw ConfigError("region polygon: needs at least 3 vertices, got " +
                        std::to_string(p.polygon.size()));
    }
    // Vertices are pixel-centre coordinates; fillPoly works in 1/16 px to keep fractions.
    std::vector<cv::Point> vertices;
    constexpr int shift = 4;
    for (const auto& v : p.polygon) {
      vertices.emplace_back(cvRound(v.x * (1 << shift)), cvRound(v.y * (1 << shift)));
    }
    cv::Mat inside = cv::Mat::zeros(image_size, CV_8U);
    cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{vertices}, cv::Scalar(255), cv::LINE_8,
                 shift);
    cv::bitwise_and(material_, inside, material_);
    if (!p.roi)
      region_ = cv::boundingRect(inside) & image;
  }
  if (!mask.empty()) {
    CV_Assert(mask.type() == CV_8U);
    if (mask.size() != image_size) {
      throw InputError("mask is " + size_text(mask.cols, mask.rows) + " px, the images are " +
                       size_text(image_size.width, image_size.height) + " px");
    }
    cv::Mat material_mask = mask != 0;
    cv::bitwise_and(material_, material_mask, material_);
  }
  if (region_.width < p.facet_width || region_.height < p.facet_height) {
    throw ConfigError("facet " + size_text(p.facet_width, p.facet_height) +
                      " px is larger than the region of interest (" +
                      size_text(region_.width, region_.height) + " px)");
  }
  x0_ = region_.x;
  y0_ = region_.y;
  nx_ = (region_.width - p.facet_width) / p.step_x + 1;
  ny_ = (region_.height - p.facet_height) / p.step_y + 1;

  cv::Mat integral;
  cv::integral(material_ / 255, integral, CV_32S);
  active_.assign(size(), 0);
  const double needed = p.min_active_fraction * p.facet_width * p.facet_height;
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const int fx = x0_ + ix * p.step_x, fy = y0_ + iy * p.step_y;
      const int inside = integral.at<int>(fy + p.facet_height, fx + p.facet_width) -
                         integral.at<int>(fy, fx + p.facet_width) -
                         integral.at<int>(fy + p.facet_height, fx) + integral.at<int>(fy, fx);
      // A facet with no material pixel is never active, whatever the fraction.
      if (inside > 0 && inside >= needed - 1e-9) {
        active_[index(ix, iy)] = 1;
        ++active_count_;
      }
    }
  }
  if (active_count_ == 0) {
    throw InputError("no active facet: the region of interest, polygon and mask leave no " +
                     std::string("facet with enough material"));
  }
}

cv::Mat load_mask(const std::filesystem::path& path, cv::Size expected) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (status.type() == std::filesystem::file_type::not_found)
    throw InputError("mask '" + path.string() + "': no such file");
  if (ec)
    throw InputError("mask '" + path.string() + "': " + ec.message());
  // A FIFO or a device would block the decoder or feed it forever.
  if (!std::filesystem::is_regular_file(status))
    throw InputError("mask '" + path.string() + "': not a regular file");
  // A mask of another size is refused from its header, before a huge one is decoded.
  const bool any_size = expected.empty();
  if (const auto extent = read_image_extent(path.string());
      !any_size && extent &&
      (extent->width != expected.width || extent->height != expected.height)) {
    throw InputError("mask '" + path.string() + "' is " +
                     size_text(static_cast<int>(extent->width), static_cast<int>(extent->height)) +
                     " px, the images are " + size_text(expected.width, expected.height) + " px");
  }
  cv::Mat raw = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (raw.empty())
    throw InputError("mask '" + path.string() + "': cannot read the image");
  if (!any_size && raw.size() != expected) {
    throw InputError("mask '" + path.string() + "' is " + size_text(raw.cols, raw.rows) +
                     " px, the images are " + size_text(expected.width, expected.height) + " px");
  }
  if (cv::countNonZero(raw) == 0) {
    throw InputError("mask '" + path.string() + "' is empty: no non-zero (material) pixel");
  }
  return raw;
}

}  // namespace grainflow::dic
