#include "grainflow/dic/image_series.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <optional>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "camera_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/dic/file_series.h"
#include "grainflow/dic/image_output.h"
#include "image_header.h"

namespace grainflow::dic {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool is_video(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == ".avi" || ext == ".mp4" || ext == ".mov" || ext == ".mkv";
}

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// Grey CV_32F at full precision from whatever the decoder gave.
cv::Mat to_grey_float(const cv::Mat& raw) {
  cv::Mat grey;
  if (raw.channels() == 3) {
    cv::cvtColor(raw, grey, cv::COLOR_BGR2GRAY);
  } else if (raw.channels() == 4) {
    cv::cvtColor(raw, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = raw;
  }
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

int depth_bits(const cv::Mat& raw) {
  switch (raw.depth()) {
    case CV_8U:
      return 8;
    case CV_16U:
      return 16;
    default:
      return 32;
  }
}

constexpr int kReadFlags = cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR;

// ConfigError when the image `name` of `width` x `height` px needs more than `max_mb`
// once decoded to float grey levels; said before the decoder allocates anything.
void check_decoded_size(const std::string& name, std::int64_t width, std::int64_t height,
                        double max_mb) {
  const double mb = static_cast<double>(width) * static_cast<double>(height) * 4.0 / 1048576.0;
  if (mb > max_mb) {
    char sizes[96];
    std::snprintf(sizes, sizeof sizes, "%.4g MB decoded, more than run.max_image_mb = %.4g", mb,
                  max_mb);
    throw ConfigError("image '" + name + "' is " + std::to_string(width) + "x" +
                      std::to_string(height) + " px, " + sizes + ": raise it to read the image");
  }
}

}  // namespace

struct ImageSeries::Video {
  cv::VideoCapture capture;
  int next = 0;  // frame number the next read() of the capture returns
};

ImageSeries::ImageSeries(const ImageSeriesParams& params) : max_image_mb_(params.max_image_mb) {
  if (params.stride <= 0) {
    throw ConfigError("image stride " + std::to_string(params.stride) + ": must be positive");
  }
  if (params.start < 0) {
    throw ConfigError("image start " + std::to_string(params.start) + ": must not be negative");
  }
  const std::string& source = params.source;
  if (source.empty())
    throw ConfigError("no image series given");

  // The indices start, start + stride, ... up to end (inclusive) or `available`.
  auto indices = [&](int available) {
    std::vector<int> out;
    const int last = params.end < 0 ? available - 1 : std::min(params.end, available - 1);
    for (int k = params.start; k <= last; k += params.stride)
      out.push_back(k);
    return out;
  };

  if (is_file_pattern(source) || is_file_glob(source)) {
    kind_ = is_file_pattern(source) ? Kind::pattern : Kind::glob;
    FileSeriesParams listing;
    listing.source = source;
    listing.start = params.start;
    listing.end = params.end;
    listing.stride = params.stride;
    listing.allow_gaps = params.allow_gaps;
    files_ = list_file_series(listing);
    names_ = files_;
  } else {
    if (!regular_file_present(source, "image series"))
      throw InputError("image series '" + source + "': no such file");
    container_ = source;
    if (is_camera_file(source)) {
      kind_ = Kind::camera;
      camera_ = std::make_unique<CameraFile>(source);
      check_decoded_size(source, camera_->size().width, camera_->size().height,
                         params.max_image_mb);
      pages_ = indices(camera_->frames());
      const CameraInfo& recorded = camera_->info();
      CameraInfo info = recorded;
      info.frame_numbers.clear();
      info.times.clear();
      for (int k : pages_) {
        names_.push_back(source + " frame " + std::to_string(k));
        info.frame_numbers.push_back(recorded.frame_numbers[static_cast<std::size_t>(k)]);
        info.times.push_back(recorded.times[static_cast<std::size_t>(k)]);
      }
      camera_info_ = std::move(info);
    } else if (is_video(source)) {
      kind_ = Kind::video;
      video_ = std::make_unique<Video>();
      // File backends only: with CAP_ANY OpenCV also tries camera backends on a file it
      // cannot decode (gPhoto2 probes the USB bus, and leaks doing so).
      if (!video_->capture.open(source, cv::CAP_FFMPEG) &&
          !video_->capture.open(source, cv::CAP_OPENCV_MJPEG)) {
        throw InputError("video '" + source + "': cannot open (corrupt or unsupported codec)");
      }
      check_decoded_size(source,
                         static_cast<std::int64_t>(video_->capture.get(cv::CAP_PROP_FRAME_WIDTH)),
                         static_cast<std::int64_t>(video_->capture.get(cv::CAP_PROP_FRAME_HEIGHT)),
                         params.max_image_mb);
      const int frames = static_cast<int>(video_->capture.get(cv::CAP_PROP_FRAME_COUNT));
      if (frames <= 0)
        throw InputError("video '" + source + "': no frames");
      pages_ = indices(frames);
      for (int k : pages_)
        names_.push_back(source + " frame " + std::to_string(k));
    } else {
      kind_ = Kind::multipage;
      if (const auto extent = read_image_extent(source))
        check_decoded_size(source, extent->width, extent->height, params.max_image_mb);
      std::size_t pages = 0;
      try {
        pages = cv::imcount(source, kReadFlags);
      } catch (const cv::Exception&) {
        pages = 0;
      }
      if (pages == 0)
        throw InputError("image '" + source + "': cannot read (corrupt or not an image)");
      pages_ = indices(static_cast<int>(pages));
      for (int k : pages_)
        names_.push_back(source + " page " + std::to_string(k));
    }
    if (pages_.empty()) {
      throw InputError("image series '" + source + "': no frame at index " +
                       std::to_string(params.start));
    }
  }

  // The first frame fixes size and depth.
  size_ = cv::Size();
  const cv::Mat first = read(0);
  size_ = first.size();
}

ImageSeries ImageSeries::from_frames(std::vector<cv::Mat> frames, const std::string& label) {
  if (frames.empty())
    throw InputError(label + ": no frame");
  ImageSeries series;
  series.kind_ = Kind::memory;
  series.frames_ = std::move(frames);
  for (std::size_t i = 0; i < series.frames_.size(); ++i)
    series.names_.push_back(label + " frame " + std::to_string(i));
  // The checks every frame gets when it is read, on all of them now: the caller hands
  // over the whole series at once.
  for (int i = 0; i < series.size(); ++i) {
    const cv::Mat frame = series.read(i);
    if (i == 0)
      series.size_ = frame.size();
  }
  return series;
}

std::vector<std::string> ImageSeries::files() const {
  if (kind_ == Kind::memory)
    return {};
  if (camera_)
    return camera_->files();
  return container_.empty() ? files_ : std::vector<std::string>{container_};
}

ImageSeries::~ImageSeries() = default;
ImageSeries::ImageSeries(ImageSeries&&) noexcept = default;
ImageSeries& ImageSeries::operator=(ImageSeries&&) noexcept = default;

cv::Mat ImageSeries::read(int i) {
  CV_Assert(i >= 0 && i < size());
  const std::string& name = names_[static_cast<std::size_t>(i)];
  cv::Mat raw;
  try {
    switch (kind_) {
      case Kind::pattern:
      case Kind::glob: {
        const std::string& file = files_[static_cast<std::size_t>(i)];
        if (!fs::exists(file))
          throw InputError("image '" + file + "': no such file");
        if (const auto extent = read_image_extent(file))
          check_decoded_size(file, extent->width, extent->height, max_image_mb_);
        raw = cv::imread(file, kReadFlags);
        break;
      }
      case Kind::multipage: {
        std::vector<cv::Mat> pages;
        if (cv::imreadmulti(container_, pages, pages_[static_cast<std::size_t>(i)], 1,
                            kReadFlags) &&
            !pages.empty()) {
          raw = pages.front();
        }
        break;
      }
      case Kind::video: {
        const int wanted = pages_[static_cast<std::size_t>(i)];
        if (wanted < video_->next || wanted - video_->next > 64) {
          video_->capture.set(cv::CAP_PROP_POS_FRAMES, wanted);
          video_->next = wanted;
        }
        while (video_->next < wanted && video_->capture.grab())
          ++video_->next;
        if (video_->next == wanted && video_->capture.read(raw))
          ++video_->next;
        break;
      }
      case Kind::camera:
        raw = camera_->read(pages_[static_cast<std::size_t>(i)]);
        break;
      case Kind::memory:
        raw = frames_[static_cast<std::size_t>(i)];
        break;
    }
  } catch (const cv::Exception&) {
    raw.release();
  }
  if (raw.empty())
    throw InputError("image '" + name + "': cannot read (missing or corrupt)");
  if (!size_.empty() && raw.size() != size_) {
    throw InputError("image '" + name + "' is " + size_text(raw.size()) + " px, the first frame '" +
                     names_.front() + "' is " + size_text(size_) + " px");
  }
  // Grey levels of 8- and 16-bit frames differ by a factor of 256: a series that mixes
  // them is not one recording. A camera file's depth is its header's.
  const int bits = camera_info_ ? camera_info_->bit_depth : depth_bits(raw);
  if (!size_.empty() && bits != bit_depth_) {
    throw InputError("image '" + name + "' is " + std::to_string(bits) + "-bit, the first frame '" +
                     names_.front() + "' is " + std::to_string(bit_depth_) + "-bit");
  }
  if (size_.empty())
    bit_depth_ = bits;
  return to_grey_float(raw);
}

}  // namespace grainflow::dic
