#include "grainflow/dic/image_output.h"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/log.h"

namespace fs = std::filesystem;

namespace grainflow::dic {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool is_video_extension(const std::string& ext) {
  return ext == ".avi" || ext == ".mp4" || ext == ".mkv" || ext == ".mov";
}

}  // namespace

ImageOutputParams::Format image_format_from_name(const std::string& name) {
  using F = ImageOutputParams::Format;
  if (name == "auto")
    return F::automatic;
  if (name == "series")
    return F::series;
  if (name == "multipage")
    return F::multipage;
  if (name == "video")
    return F::video;
  throw ConfigError("unknown image output format '" + name + "' (auto, series, multipage, video)");
}

ImageOutputParams::Format resolve_image_format(const std::string& path,
                                               ImageOutputParams::Format format) {
  using F = ImageOutputParams::Format;
  if (format != F::automatic)
    return format;
  const std::string ext = lower_extension(path);
  if (path.find('%') != std::string::npos)
    return F::series;
  if (is_video_extension(ext))
    return F::video;
  if (ext == ".tif" || ext == ".tiff")
    return F::multipage;
  throw ConfigError("cannot tell the image output format of '" + path +
                    "': use a printf pattern (frame_%04d.png), a .tif file or a video file");
}

std::string format_frame_name(const std::string& pattern, int index) {
  // Exactly one conversion of the form %[0][width]d; "%%" is a literal percent.
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%')
      continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])))
      ++j;
    // A frame number has at most 10 digits; a field of 10^9 would be a name of a gigabyte.
    std::size_t width_at = i + 1;
    while (width_at < j && pattern[width_at] == '0')
      ++width_at;
    if (j - width_at > 2) {
      throw ConfigError("image pattern '" + pattern + "': the field width " +
                        pattern.substr(width_at, j - width_at) + " is too large (at most 99)");
    }
    if (j >= pattern.size() || (pattern[j] != 'd' && pattern[j] != 'i' && pattern[j] != 'u')) {
      throw ConfigError("image pattern '" + pattern +
                        "': only integer conversions like %04d are allowed");
    }
    ++conversions;
    i = j;
  }
  if (conversions != 1) {
    throw ConfigError("image pattern '" + pattern +
                      "' must hold exactly one frame number (e.g. %04d)");
  }
  const int n = std::snprintf(nullptr, 0, pattern.c_str(), index);
  std::string out(static_cast<std::size_t>(n), '\0');
  std::snprintf(out.data(), out.size() + 1, pattern.c_str(), index);
  return out;
}

namespace {

// Frames a video file holds, counted by reading it through (container headers estimate).
int frames_in_video(const fs::path& path) {
  cv::VideoCapture capture(path.string(), cv::CAP_FFMPEG);
  if (!capture.isOpened())
    return 0;
  int frames = 0;
  while (capture.grab())
    ++frames;
  return frames;
}

}  // namespace

struct ImageSeriesWriter::Impl {
  ImageOutputParams params;
  ImageOutputParams::Format format;
  int count = 0;
  std::unique_ptr<AtomicOutput> single;  // multipage or video
  std::vector<cv::Mat> pages;            // multi-page TIFF is encoded at the end
  cv::VideoWriter video;
  bool finished = false;
};

ImageSeriesWriter::ImageSeriesWriter(const ImageOutputParams& params)
    : impl_(std::make_unique<Impl>()) {
  impl_->params = params;
  impl_->format = resolve_image_format(params.path, params.format);
  using F = ImageOutputParams::Format;
  if (impl_->format == F::series) {
    const std::string first = format_frame_name(params.path, params.first_index);
    const std::string ext = lower_extension(first);
    if (ext != ".png" && ext != ".tif" && ext != ".tiff" && ext != ".bmp" && ext != ".pgm") {
      throw ConfigError("image series '" + params.path + "': use .png, .tif or .pgm files");
    }
    check_output_folder(first);
  } else {
    impl_->single = std::make_unique<AtomicOutput>(params.path);
  }
}

ImageSeriesWriter::~ImageSeriesWriter() {
  if (impl_->finished || impl_->format != ImageOutputParams::Format::series)
    return;  // a multi-page TIFF or video is still under its temporary name, removed by `single`
  for (const fs::path& file : files_) {
    std::error_code ec;
    fs::remove(file, ec);
  }
}

void ImageSeriesWriter::write(const cv::Mat& frame) {
  using F = ImageOutputParams::Format;
  const int index = impl_->params.first_index + impl_->count;
  switch (impl_->format) {
    case F::series: {
      const fs::path path = format_frame_name(impl_->params.path, index);
      AtomicOutput out(path);
      if (!cv::imwrite(out.temp_path().string(), frame)) {
        throw OutputError("cannot write image '" + path.string() + "'");
      }
      out.commit();
      files_.push_back(path);
      break;
    }
    case F::multipage:
      impl_->pages.push_back(frame.clone());
      break;
    case F::video: {
      if (frame.depth() != CV_8U) {
        throw ConfigError("video output '" + impl_->params.path +
                          "' takes 8-bit frames only: use image.bit_depth = 8 or an image series");
      }
      if (!impl_->video.isOpened()) {
        const std::string ext = lower_extension(impl_->params.path);
        // FFV1 is lossless (DIC needs that); mp4 containers only take lossy codecs.
        const int fourcc = ext == ".mp4" || ext == ".mov"
                               ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                               : cv::VideoWriter::fourcc('F', 'F', 'V', '1');
        if (ext == ".mp4" || ext == ".mov") {
          log::warn("'", impl_->params.path, "' uses a lossy codec: DIC on it loses accuracy");
        }
        impl_->video.open(impl_->single->temp_path().string(), cv::CAP_FFMPEG, fourcc,
                          impl_->params.fps, frame.size(), false);
        if (!impl_->video.isOpened()) {
          throw OutputError("cannot open video '" + impl_->params.path + "' for writing");
        }
      }
      impl_->video.write(frame);
      break;
    }
    case F::automatic:
      break;
  }
  ++impl_->count;
}

void ImageSeriesWriter::finish() {
  using F = ImageOutputParams::Format;
  if (impl_->format == F::multipage) {
    if (!cv::imwritemulti(impl_->single->temp_path().string(), impl_->pages)) {
      throw OutputError("cannot write multi-page TIFF '" + impl_->params.path + "'");
    }
    impl_->pages.clear();
    impl_->single->commit();
    files_.push_back(impl_->params.path);
  } else if (impl_->format == F::video) {
    impl_->video.release();
    // cv::VideoWriter reports no failed write: on a full disk it left a truncated video
    // and the run said "wrote". So the video is read back and its frames counted before
    // it is renamed into place (a device or pipe, written in place, cannot be read back).
    const fs::path& temp = impl_->single->temp_path();
    if (temp != impl_->single->final_path()) {
      const int frames = frames_in_video(temp);
      if (frames != impl_->count)
        throw OutputError("cannot write video '" + impl_->params.path + "': it holds " +
                          std::to_string(frames) + " of its " + std::to_string(impl_->count) +
                          " frames (a full disk or a file-size limit?)");
    }
    impl_->single->commit();
    files_.push_back(impl_->params.path);
  }
  impl_->finished = true;
}

std::string ImageSeriesWriter::describe() const {
  if (impl_->format == ImageOutputParams::Format::series) {
    return std::to_string(impl_->count) + " images " + impl_->params.path;
  }
  return impl_->params.path + " (" + std::to_string(impl_->count) + " frames)";
}

}  // namespace grainflow::dic
