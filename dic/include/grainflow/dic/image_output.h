#pragma once
// Writing an image series: a printf-pattern series of PNG/TIFF files (8 or 16 bit), one
// multi-page TIFF, or a video file. Every file appears under its final name only when it
// is complete (temporary name, then rename), so a failed run leaves no half-written image;
// the frames of a series that was not finished (an error or interrupt before finish())
// are removed again when the writer goes, so a failed run leaves no partial series either.
//
// Threading: one writer per thread; OpenCV's encoders are called from the caller's thread.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace grainflow::dic {

struct ImageOutputParams {
  enum class Format { automatic, series, multipage, video };
  std::string path;  // "out/frame_%04d.png", "out/stack.tif", "out/movie.avi"
  Format format = Format::automatic;
  double fps = 25;      // video only
  int first_index = 0;  // number given to the first frame of a series
};

// The format `automatic` resolves to for a path: a '%' makes a series; .avi/.mp4/.mkv a
// video; .tif/.tiff a multi-page TIFF. Throws ConfigError for anything else.
ImageOutputParams::Format resolve_image_format(const std::string& path,
                                               ImageOutputParams::Format format);
ImageOutputParams::Format image_format_from_name(const std::string& name);

// Formats a printf pattern with one integer ("frame_%04d.png", 7) -> "frame_0007.png";
// ConfigError unless the pattern holds exactly one integer conversion, of a field width
// below 100.
std::string format_frame_name(const std::string& pattern, int index);

class ImageSeriesWriter {
 public:
  // Checks the output folder (OutputError) and the format (ConfigError).
  explicit ImageSeriesWriter(const ImageOutputParams& params);
  ~ImageSeriesWriter();  // removes the frames written unless finish() succeeded
  ImageSeriesWriter(const ImageSeriesWriter&) = delete;
  ImageSeriesWriter& operator=(const ImageSeriesWriter&) = delete;

  // Appends a CV_8U or CV_16U grey frame. Videos take 8-bit frames only.
  void write(const cv::Mat& frame);
  // Completes the output (multi-page TIFF and video are renamed into place here).
  void finish();
  // What was written, for the summary: one path, or the pattern and the count.
  std::string describe() const;
  std::vector<std::filesystem::path> files() const { return files_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::filesystem::path> files_;
};

}  // namespace grainflow::dic
