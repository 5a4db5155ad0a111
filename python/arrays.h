#pragma once
// Conversions between the libraries' containers and NumPy arrays, for the bindings.
// Arrays handed to Python own their data (moved from the vector, no copy); arrays taken
// from Python are checked here so that a wrong shape or type is a ValueError naming the
// argument.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <opencv2/core.hpp>

namespace grainflow::python {

namespace py = pybind11;

// `values` as an array of `shape` (row-major; the product of shape must be its size).
template <class T>
py::array_t<T> to_array(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), free_when_done);
}

template <class T>
py::array_t<T> to_array(const std::vector<T>& values, std::vector<py::ssize_t> shape) {
  return to_array(std::vector<T>(values), std::move(shape));
}

// A 2-D grey image (uint8, uint16, float32 or float64) as CV_32F grey levels, the way the
// image series reads frames (0..255 or 0..65535 kept as they are). ValueError naming
// `argument` for another type, another number of dimensions, or a NaN.
cv::Mat grey_image(const py::array& image, const std::string& argument);

// A 2-D mask (any integer or boolean type; non-zero = material) as CV_8U.
cv::Mat mask_image(const py::array& mask, const std::string& argument);

// A CV_8U or CV_16U image as a NumPy array of its type (copied).
py::array image_array(const cv::Mat& image);

}  // namespace grainflow::python
