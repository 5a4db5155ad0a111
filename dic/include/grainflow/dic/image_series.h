#pragma once
// An input image series, read one frame at a time as it is needed (never the whole series
// in memory). Sources:
//   - a printf pattern with one integer conversion ("img_%04d.tif") or a glob
//     ("frames/*.png"), with start/end/stride, listed by file_series.h (start 0: from the
//     lowest number on disk; a hole in the range or an unreadable match is an InputError
//     unless allow_gaps);
//   - a multi-page TIFF (one file, pages as frames);
//   - a video file (.avi, .mp4, .mov, .mkv), frames decoded in order;
//   - a high-speed camera recording: Photron FASTCAM (.cih or .cihx header, given or found
//     beside the .mraw of the same name) or Phantom (.cine); start/end/stride are positions
//     in the file, and its header's frame rate, trigger-relative frame numbers and bit depth
//     are kept in camera() (docs/formats.md says which variants are read);
//   - frames already in memory (from_frames(): a NumPy stack handed over from Python),
//     which the series holds and which name no file.
// 8- and 16-bit grey are kept at full precision (CV_32F grey levels, 0..255 or 0..65535);
// colour is converted to grey (BT.601); a camera's 10..16-bit grey levels are kept as
// stored (0..4095 for 12 bits; a packed 10-bit cine's codes become Phantom's 12-bit linear
// levels). A missing or corrupt frame, or one whose size or bit depth
// differs from the first, is an InputError naming the file (and page or frame); so is a
// camera file whose header lacks a field, declares a variant that is not read, or
// promises more frames than the file holds (the message names the file and the field).
//
// Threading: not thread-safe (file and decoder state); read from one thread.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/file_series.h"

namespace grainflow::dic {

struct ImageSeriesParams {
  std::string source;       // pattern, glob, multi-page TIFF or video
  int start = 0;            // first index (pattern number; or position in the glob/pages/video)
  int end = -1;             // last index, inclusive; < 0: to the last available
  int stride = 1;           // > 0
  bool allow_gaps = false;  // skip missing frames of a pattern, unreadable glob matches
  // A frame whose header declares more than this, decoded as 4-byte grey levels, is a
  // ConfigError naming the file before it is decoded (PNG, JPEG, TIFF, BMP, PNM, video,
  // camera files).
  double max_image_mb = 1024;
};

class CameraFile;  // the reader of camera files, internal to the library

// What a camera file's header says about the frames of a series read from it.
struct CameraInfo {
  std::string format;  // "Photron MRAW" or "Phantom cine"
  double fps = 0;      // record rate [1/s]
  int bit_depth = 0;   // significant bits per pixel (8, 10, 12, 14 or 16)
  // Per frame of the series: its number counted from the trigger (frame 0; negative before
  // it), and its time from the trigger [s]: the file's time stamp where it has one (a
  // Phantom time block, times_recorded: correlate's clock, eulerian.h), else frame number /
  // fps.
  std::vector<std::int64_t> frame_numbers;
  std::vector<double> times;
  bool times_recorded = false;
};

class ImageSeries {
 public:
  enum class Kind { pattern, glob, multipage, video, camera, memory };

  // Resolves the frame list and reads the first frame (its size and depth define the
  // series). InputError when nothing matches, a listed file is missing or not a regular
  // file (a FIFO would block the read), or the first frame cannot be read; ConfigError
  // for a stride <= 0.
  explicit ImageSeries(const ImageSeriesParams& params);
  ~ImageSeries();
  ImageSeries(ImageSeries&&) noexcept;
  ImageSeries& operator=(ImageSeries&&) noexcept;
  // A series of frames in memory (grey CV_8U, CV_16U or CV_32F, one size and depth), frame
  // i named "<label> frame i". InputError for no frame or one of another size or depth.
  static ImageSeries from_frames(std::vector<cv::Mat> frames, const std::string& label);

  Kind kind() const { return kind_; }
  int size() const { return static_cast<int>(names_.size()); }
  cv::Size frame_size() const { return size_; }
  int bit_depth() const { return bit_depth_; }
  // "img_0007.tif", "stack.tif page 7", "movie.avi frame 7": for messages and files.
  const std::string& name(int i) const { return names_[static_cast<std::size_t>(i)]; }

  // The files the series reads: one per frame (pattern, glob), the one container
  // (multi-page TIFF, video, cine) or a header and its data (.cih and .mraw); for checking
  // that no output of a run overwrites them. None for frames in memory.
  std::vector<std::string> files() const;
  // Set for a camera file (Kind::camera), empty otherwise.
  const std::optional<CameraInfo>& camera() const { return camera_info_; }
  // Frame i (0-based position in the series) as CV_32F grey levels.
  cv::Mat read(int i);

 private:
  struct Video;
  ImageSeries() = default;
  Kind kind_ = Kind::pattern;
  std::vector<std::string> names_;  // per frame: what to report
  std::vector<std::string> files_;  // per frame: the file to open (pattern, glob)
  std::vector<int> pages_;          // per frame: page or video frame number
  std::string container_;           // multipage or video file
  cv::Size size_;
  int bit_depth_ = 8;
  std::unique_ptr<Video> video_;
  std::unique_ptr<CameraFile> camera_;
  std::optional<CameraInfo> camera_info_;
  std::vector<cv::Mat> frames_;  // Kind::memory
  double max_image_mb_ = 1024;
};

}  // namespace grainflow::dic
