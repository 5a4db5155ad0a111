#pragma once
// Colour checks of the figure tests.
#include <algorithm>
#include <cstdlib>

#include <opencv2/core.hpp>

namespace grainflow::test {

// The largest difference of two BGR pixels over their channels [grey levels].
inline int max_channel_difference(const cv::Vec3b& a, const cv::Vec3b& b) {
  int d = 0;
  for (int c = 0; c < 3; ++c)
    d = std::max(d, std::abs(int(a[c]) - int(b[c])));
  return d;
}

}  // namespace grainflow::test
