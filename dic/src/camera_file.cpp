#include "camera_file.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string_view>
#include <tuple>

#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "phantom_lut.h"

namespace grainflow::dic {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string lower_extension(const std::string& path) {
  return lower(fs::path(path).extension().string());
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())))
    s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
    s.remove_suffix(1);
  return s;
}

std::uint64_t size_of(const std::string& path, const std::string& what) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec)
    throw InputError(what + " '" + path + "': " + ec.message());
  return size;
}

// A header file whole; headers are kilobytes, so a larger file is not one.
std::string read_header_file(const std::string& path, const std::string& what) {
  constexpr std::uint64_t kLargest = 16u << 20;
  if (size_of(path, what) > kLargest)
    throw InputError(what + " '" + path + "': larger than 16 MB, not a camera header");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(what + " '" + path + "': cannot open");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// `n` bytes at `offset`, or false where the file ends before.
bool read_at(std::ifstream& in, std::uint64_t offset, unsigned char* out, std::size_t n) {
  in.clear();
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
  return static_cast<std::size_t>(in.gcount()) == n;
}

// Phantom's structures are little-endian whatever the machine reading them.
std::uint64_t little(const unsigned char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i)
    v = (v << 8) | p[i];
  return v;
}
std::int32_t little_i32(const unsigned char* p) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(little(p, 4)));
}
double little_f64(const unsigned char* p) {
  const std::uint64_t bits = little(p, 8);
  double v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// ---- Photron headers ----------------------------------------------------------------------

// A field as a .cih names it ("Record Rate(fps)") and where a .cihx keeps it
// ("recordInfo/recordRate"), so that a message names it as the file spells it.
struct PhotronField {
  const char* cih;
  const char* cihx;
};
constexpr PhotronField kRecordRate{"Record Rate(fps)", "recordInfo/recordRate"};
constexpr PhotronField kWidth{"Image Width", "imageDataInfo/resolution/width"};
constexpr PhotronField kHeight{"Image Height", "imageDataInfo/resolution/height"};
constexpr PhotronField kTotalFrame{"Total Frame", "frameInfo/totalFrame"};
constexpr PhotronField kStartFrame{"Start Frame", "frameInfo/startFrame"};
constexpr PhotronField kColorBit{"Color Bit", "imageDataInfo/colorInfo/bit"};
constexpr PhotronField kColorType{"Color Type", "imageDataInfo/colorInfo/type"};
constexpr PhotronField kFileFormat{"File Format", "imageFileInfo/fileFormat"};
constexpr PhotronField kEffectiveDepth{"EffectiveBit Depth", "imageDataInfo/effectiveBit/depth"};
constexpr PhotronField kEffectiveSide{"EffectiveBit Side", "imageDataInfo/effectiveBit/side"};

// The content of the first element `name` in [begin, end) of `xml`, as offsets into it.
std::optional<std::pair<std::size_t, std::size_t>> xml_element(const std::string& xml,
                                                               std::size_t begin, std::size_t end,
                                                               std::string_view name) {
  // Built by appending: GCC 12 misreports "<" + std::string(name) as an overlapping copy.
  std::string open = "<", close = "</";
  open.append(name);
  close.append(name).append(">");
  for (std::size_t at = xml.find(open, begin); at != std::string::npos && at < end;
       at = xml.find(open, at + 1)) {
    const std::size_t after = at + open.size();
    if (after >= end || (xml[after] != '>' && xml[after] != ' ' && xml[after] != '/'))
      continue;  // <widthOffset> is not <width>
    const std::size_t content = xml.find('>', after);
    if (content == std::string::npos || content >= end)
      return std::nullopt;
    if (xml[content - 1] == '/')
      return std::pair{content + 1, content + 1};  // <comment/>
    const std::size_t stop = xml.find(close, content + 1);
    if (stop == std::string::npos || stop > end)
      return std::nullopt;
    return std::pair{content + 1, stop};
  }
  return std::nullopt;
}

class PhotronHeader {
 public:
  explicit PhotronHeader(const std::string& path) : path_(path) {
    const std::string text = read_header_file(path, "Photron header");
    xml_ = lower_extension(path) == ".cihx";
    if (xml_) {
      // The XML follows a binary preamble; the <cih> element holds every field.
      const std::size_t begin = text.find("<cih>");
      const std::size_t end = text.find("</cih>");
      if (begin == std::string::npos || end == std::string::npos || end < begin)
        throw InputError("Photron header '" + path + "': no <cih> element (not a .cihx header)");
      text_ = text.substr(begin + 5, end - begin - 5);
      return;
    }
    // "Key : Value" lines; the first of a key counts. Comment lines start with '#'.
    std::size_t line_start = 0;
    while (line_start < text.size()) {
      std::size_t line_end = text.find('\n', line_start);
      if (line_end == std::string::npos)
        line_end = text.size();
      const std::string_view line(text.data() + line_start, line_end - line_start);
      line_start = line_end + 1;
      const std::size_t colon = line.find(':');
      if (line.empty() || line.front() == '#' || colon == std::string_view::npos)
        continue;
      fields_.emplace(std::string(trim(line.substr(0, colon))),
                      std::string(trim(line.substr(colon + 1))));
    }
    if (fields_.empty())
      throw InputError("Photron header '" + path + "': no 'Key : Value' lines (not a .cih header)");
  }

  const std::string& path() const { return path_; }
  std::string name(const PhotronField& field) const {
    return xml_ ? std::string("<") + field.cihx + ">" : std::string("'") + field.cih + "'";
  }

  std::optional<std::string> find(const PhotronField& field) const {
    if (!xml_) {
      const auto it = fields_.find(field.cih);
      if (it == fields_.end())
        return std::nullopt;
      return it->second;
    }
    std::size_t begin = 0, end = text_.size();
    const std::string_view element_path = field.cihx;
    for (std::size_t from = 0; from <= element_path.size();) {
      std::size_t slash = element_path.find('/', from);
      if (slash == std::string_view::npos)
        slash = element_path.size();
      const auto range = xml_element(text_, begin, end, element_path.substr(from, slash - from));
      if (!range)
        return std::nullopt;
      std::tie(begin, end) = *range;
      from = slash + 1;
    }
    return std::string(trim(std::string_view(text_).substr(begin, end - begin)));
  }

  std::string text(const PhotronField& field) const {
    if (auto value = find(field))
      return *value;
    throw InputError("Photron header '" + path_ + "': no field " + name(field));
  }

  // A field that must be a number in [min, max]; `integral`: a whole one.
  double number(const PhotronField& field, double min, double max, bool integral) const {
    const std::string value = text(field);
    double v = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(v) ||
        (integral && v != std::floor(v))) {
      throw InputError("Photron header '" + path_ + "': " + name(field) + " is '" + value +
                       "', not " + (integral ? "a whole number" : "a number"));
    }
    if (v < min || v > max) {
      char range[64];
      std::snprintf(range, sizeof range, "%.17g and %.17g", min, max);
      throw InputError("Photron header '" + path_ + "': " + name(field) + " is " + value +
                       ", not between " + range);
    }
    return v;
  }

 private:
  std::string path_;
  bool xml_ = false;
  std::map<std::string, std::string> fields_;  // .cih
  std::string text_;                           // .cihx: the content of <cih>
};

// The first of `candidates` that exists, or "".
std::string existing(const std::vector<fs::path>& candidates) {
  for (const fs::path& p : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec))
      return p.string();
  }
  return {};
}

std::vector<fs::path> with_extensions(const std::string& path,
                                      std::initializer_list<const char*> extensions) {
  std::vector<fs::path> out;
  for (const char* ext : extensions)
    out.push_back(fs::path(path).replace_extension(ext));
  return out;
}

// ---- Phantom cine -------------------------------------------------------------------------

// Offsets in the structures of Vision Research's Cine File Format (all little-endian): the
// CINEFILEHEADER (44 bytes) at the start of the file, the BITMAPINFOHEADER (40 bytes) at
// OffImageHeader and the SETUP at OffSetup. The SETUP offsets are those of its packed
// (1-byte aligned) C layout, as pycine's ctypes transcription (pycine/cine.py, _pack_ = 1)
// lays it out: FrameRate16 at 0, Mark "ST" at 140, Length at 142, FrameRate at 768,
// RealBPP at 896 and, in files from software 751 on, dFrameRate (double) at 13472.
constexpr std::size_t kCineHeaderBytes = 44;
constexpr std::size_t kBitmapHeaderBytes = 40;
constexpr std::size_t kSetupLength = 142;
constexpr std::size_t kSetupFrameRate = 768;
constexpr std::size_t kSetupRealBpp = 896;
constexpr std::size_t kSetupFrameRateDouble = 13472;
constexpr std::uint32_t kTimeOnlyBlock = 1002;              // tagged block: a TIME64 per image
constexpr std::uint32_t kPacked10 = 256, kPacked12 = 1024;  // biCompression

// TIME64: 32.32 fixed-point seconds since 1970, the fraction first.
double time64_difference(const unsigned char* t, const unsigned char* reference) {
  const auto seconds = static_cast<std::int64_t>(little(t + 4, 4)) -
                       static_cast<std::int64_t>(little(reference + 4, 4));
  const double fraction =
      (static_cast<double>(little(t, 4)) - static_cast<double>(little(reference, 4))) /
      4294967296.0;
  return static_cast<double>(seconds) + fraction;
}

}  // namespace

bool is_camera_file(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == ".cih" || ext == ".cihx" || ext == ".mraw" || ext == ".cine";
}

CameraFile::CameraFile(const std::string& path) {
  if (lower_extension(path) == ".cine")
    open_cine(path);
  else
    open_photron(path);
  info_.times.resize(info_.frame_numbers.size());
  if (!info_.times_recorded) {
    for (std::size_t k = 0; k < info_.times.size(); ++k)
      info_.times[k] = static_cast<double>(info_.frame_numbers[k]) / info_.fps;
  }
  open_data();
}

void CameraFile::open_photron(const std::string& path) {
  std::string header_file = path, data_file = path;
  if (lower_extension(path) == ".mraw") {
    header_file = existing(with_extensions(path, {".cihx", ".cih", ".CIHX", ".CIH"}));
    if (header_file.empty()) {
      throw InputError("Photron data '" + path + "': no header '" +
                       fs::path(path).replace_extension(".cihx").string() + "' or '" +
                       fs::path(path).replace_extension(".cih").string() + "' beside it");
    }
  } else {
    data_file = existing(with_extensions(path, {".mraw", ".MRAW"}));
    if (data_file.empty()) {
      throw InputError("Photron header '" + path + "': no data file '" +
                       fs::path(path).replace_extension(".mraw").string() + "' beside it");
    }
  }
  const PhotronHeader header(header_file);
  const std::string format = header.text(kFileFormat);
  if (lower(format) != "mraw") {
    throw InputError("Photron header '" + header_file + "': " + header.name(kFileFormat) + " is '" +
                     format + "': only MRaw recordings are read (a recording saved as " +
                     "TIFF or other images is read as a pattern or a glob)");
  }
  info_.format = "Photron MRAW";
  info_.fps = header.number(kRecordRate, 1e-9, 1e12, false);
  size_.width = static_cast<int>(header.number(kWidth, 1, 1 << 20, true));
  size_.height = static_cast<int>(header.number(kHeight, 1, 1 << 20, true));
  const auto frames = static_cast<std::int64_t>(header.number(kTotalFrame, 1, 1 << 30, true));
  const auto start = static_cast<std::int64_t>(header.number(kStartFrame, -1e15, 1e15, true));
  const int bits = static_cast<int>(header.number(kColorBit, 1, 64, true));
  if (bits != 8 && bits != 12 && bits != 16) {
    throw InputError("Photron header '" + header_file + "': " + header.name(kColorBit) + " is " +
                     std::to_string(bits) +
                     ": unsupported bit depth (8, 12 and 16-bit grey are read; 24 and more are " +
                     "colour)");
  }
  packing_ = bits == 8 ? Packing::u8 : bits == 12 ? Packing::u12_big : Packing::u16_little;
  if (packing_ == Packing::u12_big && (static_cast<std::int64_t>(size_.width) * size_.height) % 2) {
    throw InputError("Photron header '" + header_file + "': a 12-bit frame of " +
                     std::to_string(size_.width) + "x" + std::to_string(size_.height) +
                     " px has an odd number of pixels, which 2-in-3-byte packing cannot hold");
  }
  // In 16-bit files the camera's 10..14 significant bits are the lower ones (Lower) or
  // the upper ones (Higher); the grey levels are kept as stored either way.
  info_.bit_depth = bits;
  if (header.find(kEffectiveDepth)) {
    const int effective = static_cast<int>(header.number(kEffectiveDepth, 1, bits, true));
    const auto side = header.find(kEffectiveSide);
    if (!side || lower(*side) == "lower")
      info_.bit_depth = effective;
    else if (lower(*side) != "higher")
      throw InputError("Photron header '" + header_file + "': " + header.name(kEffectiveSide) +
                       " is '" + *side + "', not Lower or Higher");
  }
  if (const auto type = header.find(kColorType); type && lower(*type) != "mono") {
    log::warn("Photron header '", header_file, "': ", header.name(kColorType), " is '", *type,
              "': the frames are read as grey levels (a colour sensor's mosaic as it is)");
  }
  data_file_ = data_file;
  files_ = {header_file, data_file};
  // Checked before anything is sized by the header: a corrupt Total Frame or resolution
  // is then a message, not an allocation of gigabytes. Divided, not multiplied: 2^30
  // frames of 2^40 bytes do not fit in 64 bits.
  const std::uint64_t size = size_of(data_file, "Photron data");
  if (frame_bytes() > size / static_cast<std::uint64_t>(frames)) {
    throw InputError("Photron data '" + data_file + "': " + std::to_string(size) +
                     " bytes, fewer than the " + std::to_string(frames) + " frames of " +
                     std::to_string(frame_bytes()) + " bytes that " + header.name(kTotalFrame) +
                     " in '" + header_file + "' declares: truncated");
  }
  info_.frame_numbers.resize(static_cast<std::size_t>(frames));
  for (std::int64_t k = 0; k < frames; ++k)
    info_.frame_numbers[static_cast<std::size_t>(k)] = start + k;
}

void CameraFile::open_cine(const std::string& path) {
  data_file_ = path;
  files_ = {path};
  info_.format = "Phantom cine";
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError("Phantom cine '" + path + "': cannot open");
  const std::uint64_t file_size = size_of(path, "Phantom cine");
  auto fail = [&path](const std::string& what) -> InputError {
    return InputError("Phantom cine '" + path + "': " + what);
  };

  unsigned char head[kCineHeaderBytes];
  if (!read_at(in, 0, head, sizeof head) || head[0] != 'C' || head[1] != 'I')
    throw fail("no CINEFILEHEADER (a cine starts with 'CI')");
  const auto compression = little(head + 4, 2);
  const auto version = little(head + 6, 2);
  const std::int32_t first_image = little_i32(head + 16);
  const auto image_count = little(head + 20, 4);
  const auto off_image_header = little(head + 24, 4);
  const auto off_setup = little(head + 28, 4);
  const auto off_image_offsets = little(head + 32, 4);
  const unsigned char* trigger_time = head + 36;
  if (version < 1)
    throw fail("Version " + std::to_string(version) + " (32-bit image offsets) is not read");
  if (compression != 0) {
    throw fail("Compression " + std::to_string(compression) +
               (compression == 1   ? " (JPEG)"
                : compression == 2 ? " (colour sensor raw)"
                                   : "") +
               " is not read: only uncompressed grey cines (Compression 0)");
  }
  if (image_count == 0 || image_count > (1u << 30))
    throw fail("ImageCount " + std::to_string(image_count) + ": no frames to read");

  unsigned char bitmap[kBitmapHeaderBytes];
  if (!read_at(in, off_image_header, bitmap, sizeof bitmap))
    throw fail("OffImageHeader " + std::to_string(off_image_header) + " lies past the end");
  const std::int32_t width = little_i32(bitmap + 4), height = little_i32(bitmap + 8);
  const auto bit_count = little(bitmap + 14, 2);
  const auto bi_compression = little(bitmap + 16, 4);
  if (width <= 0 || width > (1 << 20) || height == 0 || height < -(1 << 20) || height > (1 << 20)) {
    throw fail("biWidth " + std::to_string(width) + ", biHeight " + std::to_string(height) +
               ": not an image size");
  }
  size_ = cv::Size(width, std::abs(height));
  // A positive biHeight is a bottom-up bitmap, as in Windows' BITMAPINFOHEADER.
  bottom_up_ = height > 0;
  if (bi_compression == kPacked10) {
    // Rows top first whatever biHeight says: the two public readers of packed cines
    // (pycine's raw.py, and NASA's uPSP CineReader, checked there against camera
    // recordings) read packed frames unflipped.
    packing_ = Packing::p10_big;
    bottom_up_ = false;
  } else if (bi_compression == kPacked12) {
    packing_ = Packing::u12_big;
    if ((static_cast<std::int64_t>(width) * size_.height) % 2)
      throw fail("packed 12-bit frames with an odd number of pixels are not read");
  } else if (bi_compression != 0) {
    throw fail("biCompression " + std::to_string(bi_compression) + " is not read");
  } else if (bit_count == 8) {
    packing_ = Packing::u8;
  } else if (bit_count == 16) {
    packing_ = Packing::u16_little;
  } else {
    throw fail("biBitCount " + std::to_string(bit_count) +
               ": unsupported bit depth (8 and 16-bit grey are read; 24 and 48 are colour)");
  }

  unsigned char setup[kSetupRealBpp + 4];
  if (!read_at(in, off_setup, setup, sizeof setup))
    throw fail("the SETUP at OffSetup " + std::to_string(off_setup) + " is cut short");
  const auto setup_length = little(setup + kSetupLength, 2);
  double fps = static_cast<double>(little(setup + kSetupFrameRate, 4));
  if (setup_length >= kSetupFrameRateDouble + 8) {
    unsigned char precise[8];
    if (read_at(in, off_setup + kSetupFrameRateDouble, precise, 8)) {
      const double value = little_f64(precise);
      if (std::isfinite(value) && value > 0)
        fps = value;
    }
  }
  if (!(fps > 0))
    throw fail("SETUP FrameRate is 0: no frame rate");
  info_.fps = fps;
  const auto real_bpp = little(setup + kSetupRealBpp, 4);
  info_.bit_depth = packing_ == Packing::u8                                        ? 8
                    : packing_ == Packing::u12_big || packing_ == Packing::p10_big ? 12
                    : real_bpp > 8 && real_bpp <= 16 ? static_cast<int>(real_bpp)
                                                     : 16;

  // Checked before the table is allocated, so that a corrupt ImageCount is a message.
  const bool table_fits = off_image_offsets + 8 * image_count <= file_size;
  std::vector<unsigned char> table(table_fits ? static_cast<std::size_t>(8 * image_count) : 0);
  if (!table_fits || !read_at(in, off_image_offsets, table.data(), table.size())) {
    throw fail("the image offsets at OffImageOffsets " + std::to_string(off_image_offsets) +
               " are cut short (" + std::to_string(image_count) + " images): truncated");
  }
  offsets_.resize(static_cast<std::size_t>(image_count));
  info_.frame_numbers.resize(offsets_.size());
  for (std::size_t k = 0; k < offsets_.size(); ++k) {
    offsets_[k] = little(table.data() + 8 * k, 8);
    info_.frame_numbers[k] = static_cast<std::int64_t>(first_image) + static_cast<std::int64_t>(k);
    // Annotation size and image size (8 bytes) before the pixels at least.
    if (offsets_[k] > file_size || file_size - offsets_[k] < 8 + frame_bytes()) {
      throw fail("image " + std::to_string(k) + " at offset " + std::to_string(offsets_[k]) +
                 " ends past the end of the file (" + std::to_string(file_size) +
                 " bytes): truncated");
    }
  }

  // Tagged blocks between the SETUP and the offsets table: the time stamps if recorded.
  std::uint64_t at = off_setup + setup_length;
  for (int blocks = 0; at + 8 <= off_image_offsets && blocks < 1000; ++blocks) {
    unsigned char tag[8];
    if (!read_at(in, at, tag, sizeof tag))
      break;
    const auto block_size = little(tag, 4), type = little(tag + 4, 2);
    if (block_size < 8)
      break;
    if (type == kTimeOnlyBlock && block_size >= 8 + 8 * image_count) {
      std::vector<unsigned char> stamps(8 * offsets_.size());
      if (read_at(in, at + 8, stamps.data(), stamps.size())) {
        info_.times.resize(offsets_.size());
        for (std::size_t k = 0; k < offsets_.size(); ++k)
          info_.times[k] = time64_difference(stamps.data() + 8 * k, trigger_time);
        info_.times_recorded = true;
      }
    }
    at += block_size;
  }
}

void CameraFile::open_data() {
  data_.open(data_file_, std::ios::binary);
  if (!data_)
    throw InputError("camera file '" + data_file_ + "': cannot open");
}

std::uint64_t CameraFile::frame_bytes() const {
  const auto pixels =
      static_cast<std::uint64_t>(size_.width) * static_cast<std::uint64_t>(size_.height);
  switch (packing_) {
    case Packing::u8:
      return pixels;
    case Packing::u12_big:
      return pixels / 2 * 3;
    case Packing::p10_big:
      return (pixels * 10 + 7) / 8;  // one bit stream through the frame, its last byte padded
    case Packing::u16_little:
      return pixels * 2;
  }
  return pixels;
}

cv::Mat CameraFile::read(int k) {
  CV_Assert(k >= 0 && k < frames());
  const std::string frame = "'" + data_file_ + "' frame " + std::to_string(k);
  std::uint64_t at = static_cast<std::uint64_t>(k) * frame_bytes();
  if (!offsets_.empty()) {
    // Each cine image follows its annotation block, whose first uint32 is the block's size
    // and whose last uint32 is the image's size in bytes.
    const std::uint64_t block = offsets_[static_cast<std::size_t>(k)];
    unsigned char word[4];
    if (!read_at(data_, block, word, 4))
      throw InputError("Phantom cine " + frame + ": its annotation lies past the end: truncated");
    const std::uint64_t annotation = little(word, 4);
    if (annotation < 8 || annotation > (1u << 20))
      throw InputError("Phantom cine " + frame + ": annotation size " + std::to_string(annotation) +
                       " (corrupt)");
    if (!read_at(data_, block + annotation - 4, word, 4))
      throw InputError("Phantom cine " + frame + ": truncated");
    if (little(word, 4) < frame_bytes()) {
      throw InputError("Phantom cine " + frame + ": image size " + std::to_string(little(word, 4)) +
                       " bytes, the frame needs " + std::to_string(frame_bytes()) + " (corrupt)");
    }
    at = block + annotation;
  }
  // Sized at the first read, after the series has checked the frame against
  // run.max_image_mb.
  buffer_.resize(static_cast<std::size_t>(frame_bytes()));
  data_.clear();
  data_.seekg(static_cast<std::streamoff>(at));
  data_.read(reinterpret_cast<char*>(buffer_.data()), static_cast<std::streamsize>(buffer_.size()));
  const auto got = static_cast<std::uint64_t>(data_.gcount());
  if (got != buffer_.size()) {
    throw InputError("camera file " + frame + ": truncated (" + std::to_string(got) + " of " +
                     std::to_string(buffer_.size()) + " bytes)");
  }

  cv::Mat out(size_, packing_ == Packing::u8 ? CV_8U : CV_16U);
  const unsigned char* p = buffer_.data();
  const std::size_t pixels = static_cast<std::size_t>(size_.width) * size_.height;
  if (packing_ == Packing::u8) {
    std::memcpy(out.data, p, pixels);
  } else if (packing_ == Packing::u16_little) {
    auto* q = out.ptr<std::uint16_t>();
    for (std::size_t i = 0; i < pixels; ++i, p += 2)
      q[i] = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  } else if (packing_ == Packing::p10_big) {
    // Four pixels in five bytes, most significant bits first, one stream through the whole
    // frame (a row of a width that is not a multiple of 4 ends inside a byte):
    // AAAAAAAA AABBBBBB BBBBCCCC CCCCCCDD DDDDDDDD. Every code spans two bytes, the last one's
    // included, so the two bytes read are always inside the frame.
    auto* q = out.ptr<std::uint16_t>();
    for (std::size_t i = 0; i < pixels; ++i) {
      const std::size_t bit = 10 * i;
      const unsigned pair = (static_cast<unsigned>(p[bit / 8]) << 8) | p[bit / 8 + 1];
      q[i] = kPhantomLinearLut[(pair >> (6 - bit % 8)) & 0x3ffu];
    }
  } else {
    // Two pixels in three bytes, most significant bits first: AAAAAAAA AAAABBBB BBBBBBBB.
    auto* q = out.ptr<std::uint16_t>();
    for (std::size_t i = 0; i < pixels; i += 2, p += 3) {
      q[i] = static_cast<std::uint16_t>((p[0] << 4) | (p[1] >> 4));
      q[i + 1] = static_cast<std::uint16_t>(((p[1] & 0x0f) << 8) | p[2]);
    }
  }
  if (bottom_up_)
    cv::flip(out, out, 0);
  return out;
}

}  // namespace grainflow::dic
