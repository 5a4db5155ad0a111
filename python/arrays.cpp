#include "arrays.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

namespace grainflow::python {

namespace {

void check_2d(const py::array& array, const std::string& argument) {
  if (array.ndim() != 2)
    throw py::value_error(argument + ": expected a 2-D array (rows x columns), got " +
                          std::to_string(array.ndim()) + " dimensions");
  if (array.shape(0) < 1 || array.shape(1) < 1)
    throw py::value_error(argument + ": the array is empty");
}

// A C-contiguous copy of `array` as T, then viewed as a cv::Mat of `cv_type` and converted.
template <class T>
cv::Mat to_float_mat(const py::array& array, int cv_type) {
  const auto contiguous = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(array);
  const cv::Mat view(static_cast<int>(contiguous.shape(0)), static_cast<int>(contiguous.shape(1)),
                     cv_type, const_cast<T*>(contiguous.data()));
  cv::Mat out;
  view.convertTo(out, CV_32F);
  return out;
}

}  // namespace

cv::Mat grey_image(const py::array& image, const std::string& argument) {
  check_2d(image, argument);
  const py::dtype type = image.dtype();
  cv::Mat out;
  if (type.is(py::dtype::of<std::uint8_t>())) {
    out = to_float_mat<std::uint8_t>(image, CV_8U);
  } else if (type.is(py::dtype::of<std::uint16_t>())) {
    out = to_float_mat<std::uint16_t>(image, CV_16U);
  } else if (type.is(py::dtype::of<float>())) {
    out = to_float_mat<float>(image, CV_32F);
  } else if (type.is(py::dtype::of<double>())) {
    out = to_float_mat<double>(image, CV_64F);
  } else {
    throw py::value_error(argument + ": grey images are uint8, uint16, float32 or float64, not " +
                          type.attr("name").cast<std::string>());
  }
  if (!cv::checkRange(out))
    throw py::value_error(argument + ": the image holds NaN or infinite values");
  return out;
}

cv::Mat mask_image(const py::array& mask, const std::string& argument) {
  check_2d(mask, argument);
  const auto nonzero = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(
      mask.attr("astype")("bool"));
  cv::Mat out(static_cast<int>(nonzero.shape(0)), static_cast<int>(nonzero.shape(1)), CV_8U);
  std::memcpy(out.data, nonzero.data(), out.total());
  out *= 255;
  return out;
}

py::array image_array(const cv::Mat& image) {
  const std::vector<py::ssize_t> shape{image.rows, image.cols};
  if (image.type() == CV_16U) {
    py::array_t<std::uint16_t> out(shape);
    cv::Mat view(image.rows, image.cols, CV_16U, out.mutable_data());
    image.copyTo(view);
    return out;
  }
  py::array_t<std::uint8_t> out(shape);
  cv::Mat view(image.rows, image.cols, CV_8U, out.mutable_data());
  image.copyTo(view);
  return out;
}

}  // namespace grainflow::python
