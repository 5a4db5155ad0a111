#pragma once
// An input image series, read one frame at a time as it is needed (never the whole series
// in memory). Sources:
//   - a printf pattern with one integer conversion ("img_%04d.tif") and start/end/stride;
//     with end < 0 the series runs while consecutive files exist;
//   - a glob ("frames/*.png"; *, ? and [...] in the file name), natural-sorted so that
//     img_2 comes before img_10, then start/end/stride over that list;
//   - a multi-page TIFF (one file, pages as frames);
//   - a video file (.avi, .mp4, .mov, .mkv), frames decoded in order.
// 8- and 16-bit grey are kept at full precision (CV_32F grey levels, 0..255 or 0..65535);
// colour is converted to grey (BT.601). A missing or corrupt frame, or one whose size or
// bit depth differs from the first, is an InputError naming the file (and page or frame).
//
// Threading: not thread-safe (file and decoder state); read from one thread.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace grainflow::dic {

struct ImageSeriesParams {
  std::string source;  // pattern, glob, multi-page TIFF or video
  int start = 0;       // first index (pattern number; or position in the glob/pages/video)
  int end = -1;        // last index, inclusive; < 0: to the last available
  int stride = 1;      // > 0
};

class ImageSeries {
 public:
  enum class Kind { pattern, glob, multipage, video };

  // Resolves the frame list and reads the first frame (its size and depth define the
  // series). InputError when nothing matches, a listed file is missing, or the first
  // frame cannot be read; ConfigError for a stride <= 0.
  explicit ImageSeries(const ImageSeriesParams& params);
  ~ImageSeries();
  ImageSeries(ImageSeries&&) noexcept;
  ImageSeries& operator=(ImageSeries&&) noexcept;

  Kind kind() const { return kind_; }
  int size() const { return static_cast<int>(names_.size()); }
  cv::Size frame_size() const { return size_; }
  int bit_depth() const { return bit_depth_; }
  // "img_0007.tif", "stack.tif page 7", "movie.avi frame 7": for messages and files.
  const std::string& name(int i) const { return names_[static_cast<std::size_t>(i)]; }

  // Frame i (0-based position in the series) as CV_32F grey levels.
  cv::Mat read(int i);

 private:
  struct Video;
  Kind kind_ = Kind::pattern;
  std::vector<std::string> names_;  // per frame: what to report
  std::vector<std::string> files_;  // per frame: the file to open (pattern, glob)
  std::vector<int> pages_;          // per frame: page or video frame number
  std::string container_;           // multipage or video file
  cv::Size size_;
  int bit_depth_ = 8;
  std::unique_ptr<Video> video_;
};

// Natural order: digit runs compare as numbers ("a2" < "a10").
bool natural_less(const std::string& a, const std::string& b);

}  // namespace grainflow::dic
