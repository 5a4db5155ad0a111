#include "grainflow/dic/image_series.h"

#include <fnmatch.h>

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

bool has_glob_characters(const std::string& s) {
  return s.find_first_of("*?[") != std::string::npos;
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

// Missing frames and unreadable matches reported one by one, up to this many.
constexpr std::int64_t kReportedGaps = 100;

std::string type_text(fs::file_type type) {
  switch (type) {
    case fs::file_type::directory:
      return "a folder";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::character:
      return "a character device";
    case fs::file_type::block:
      return "a block device";
    case fs::file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

// Whether a frame's file is there, found without opening it: a FIFO or a device given as
// a frame would block the decoder or feed it forever, so anything but a regular file is an
// InputError naming it, as is a path that cannot be resolved (a symlink loop, a name too
// long). A dangling symbolic link is missing.
bool regular_file_present(const std::string& file, const std::string& what) {
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (status.type() == fs::file_type::not_found)
    return false;
  if (ec)
    throw InputError(what + " '" + file + "': " + ec.message());
  if (!fs::is_regular_file(status))
    throw InputError(what + " '" + file + "': " + type_text(status.type()) + ", not an image file");
  return true;
}

// The numbers k in [start, end] (end < 0: no bound), k = start + n * stride, for which the
// folder of `pattern` holds an entry named format_frame_name(pattern, k), in order; nullopt
// when the conversion is in the folder part of the pattern (no one folder to list).
std::optional<std::vector<int>> listed_numbers(const std::string& pattern, int start, int end,
                                               int stride) {
  const fs::path path(pattern);
  if (path.parent_path().string().find('%') != std::string::npos)
    return std::nullopt;
  const std::string name_pattern = path.filename().string();
  std::vector<int> found;
  std::error_code ec;
  fs::directory_iterator it(path.parent_path().empty() ? fs::path(".") : path.parent_path(), ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    // Each run of digits may be the frame number; the name must be the pattern's for it.
    for (std::size_t i = 0; i < name.size();) {
      if (!std::isdigit(static_cast<unsigned char>(name[i]))) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j])))
        ++j;
      const std::size_t first = std::min(name.find_first_not_of('0', i), j - 1);
      if (j - first <= 9) {
        const int k = std::stoi(name.substr(first, j - first));
        if (k >= start && (end < 0 || k <= end) && (k - start) % stride == 0 &&
            format_frame_name(name_pattern, k) == name) {
          found.push_back(k);
          break;
        }
      }
      i = j;
    }
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  return found;
}

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie])))
        ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je])))
        ++je;
      // Compare the runs as numbers without overflow: strip leading zeros, then length.
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0')
        ++is;
      while (js + 1 < je && b[js] == '0')
        ++js;
      if (ie - is != je - js)
        return ie - is < je - js;
      const int cmp = a.compare(is, ie - is, b, js, je - js);
      if (cmp != 0)
        return cmp < 0;
      if (ie - i != je - j)
        return ie - i < je - j;  // fewer leading zeros first
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j])
        return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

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

  if (source.find('%') != std::string::npos) {
    kind_ = Kind::pattern;
    // The frames start, start + stride, ... to end, or to the highest number the folder
    // holds: a hole in the range is seen, not taken for the end of the series.
    std::int64_t missing = 0;
    std::string first_missing;
    auto gap = [&](const std::string& file) {
      if (++missing == 1)
        first_missing = file;
      if (params.allow_gaps && missing <= kReportedGaps)
        log::warn("image series '", source, "': frame '", file, "' is missing, skipped");
    };
    if (const auto listed = listed_numbers(source, params.start, params.end, params.stride)) {
      const std::int64_t last =
          params.end >= 0 ? params.end : (listed->empty() ? params.start - 1 : listed->back());
      auto next = listed->begin();
      for (std::int64_t k = params.start; k <= last; k += params.stride) {
        const std::string file = format_frame_name(source, static_cast<int>(k));
        const bool is_listed = next != listed->end() && *next == k;
        if (is_listed)
          ++next;
        if (is_listed && regular_file_present(file, "image"))
          files_.push_back(file);
        else
          gap(file);
      }
    } else {
      for (std::int64_t k = params.start; params.end < 0 || k <= params.end; k += params.stride) {
        const std::string file = format_frame_name(source, static_cast<int>(k));
        if (regular_file_present(file, "image"))
          files_.push_back(file);
        else if (params.end < 0)
          break;  // no one folder to list: the series ends at the first missing file
        else
          gap(file);
      }
    }
    if (missing > 0 && params.allow_gaps && missing > kReportedGaps) {
      log::warn("image series '", source, "': ", missing - kReportedGaps,
                " more missing frames skipped");
    }
    if (missing > 0 && !params.allow_gaps && !files_.empty()) {
      const std::string later =
          params.end < 0 ? ", though the series goes on to '" + files_.back() + "'" : std::string();
      throw InputError("image '" + first_missing + "' of the series '" + source +
                       "': no such file" + later + " (" + std::to_string(missing) +
                       " missing in all; input.allow_gaps skips missing frames)");
    }
    if (files_.empty()) {
      throw InputError("image series '" + source + "': no file '" +
                       format_frame_name(source, params.start) + "'");
    }
    names_ = files_;
  } else if (has_glob_characters(fs::path(source).filename().string())) {
    kind_ = Kind::glob;
    fs::path folder = fs::path(source).parent_path();
    const std::string name_pattern = fs::path(source).filename().string();
    if (folder.empty())
      folder = ".";
    std::vector<std::string> found;
    std::error_code ec;
    std::int64_t unreadable = 0;
    std::string first_unreadable;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string name = entry.path().filename().string();
      if (fnmatch(name_pattern.c_str(), name.c_str(), 0) != 0)
        continue;
      std::error_code type_ec;
      if (entry.is_directory(type_ec))
        continue;  // a folder is no frame
      if (entry.is_regular_file(type_ec)) {
        found.push_back(name);
        continue;
      }
      // A dangling link, a FIFO, a device: a hole in the recording, not a frame to skip
      // in silence (neighbours in the list would be frames far apart).
      const std::string why = entry.is_symlink(type_ec) && !fs::exists(entry.path(), type_ec)
                                  ? "a dangling symbolic link"
                                  : type_text(entry.status(type_ec).type());
      if (++unreadable == 1)
        first_unreadable.append("'").append(entry.path().string()).append("' is ").append(why);
      if (params.allow_gaps && unreadable <= kReportedGaps) {
        log::warn("image series '", source, "': '", entry.path().string(), "' is ", why,
                  ", skipped");
      }
    }
    if (ec)
      throw InputError("image series '" + source + "': cannot list '" + folder.string() + "'");
    if (unreadable > 0 && !params.allow_gaps) {
      throw InputError("image series '" + source + "': " + first_unreadable + " (" +
                       std::to_string(unreadable) +
                       " unreadable matches in all; input.allow_gaps skips them)");
    }
    if (unreadable > kReportedGaps && params.allow_gaps) {
      log::warn("image series '", source, "': ", unreadable - kReportedGaps,
                " more unreadable matches skipped");
    }
    std::sort(found.begin(), found.end(), natural_less);
    for (int k : indices(static_cast<int>(found.size()))) {
      files_.push_back(
          (fs::path(source).parent_path() / found[static_cast<std::size_t>(k)]).string());
    }
    if (files_.empty())
      throw InputError("image series '" + source + "': no file matches");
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

std::vector<std::string> ImageSeries::files() const {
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
