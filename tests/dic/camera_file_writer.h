#pragma once
// Small Photron (.cih or .cihx header and .mraw) and Phantom (.cine) recordings with known
// pixels, written for tests and benchmarks from the formats' descriptions (docs/formats.md),
// apart from the library's reader (dic/src/camera_file.cpp): a misreading of a format then
// shows as a disagreement between the two instead of being repeated in both.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace grainflow::test {

struct PhotronRecording {
  std::vector<cv::Mat> frames;  // CV_8U for 8 bits, CV_16U otherwise (12 bits: values < 4096)
  int bits = 12;                // Color Bit: 8, 12 (packed) or 16
  int effective_bits = 0;       // EffectiveBit Depth (0: the Color Bit)
  double fps = 5000;
  long start_frame = 0;
  bool xml = false;   // a .cihx (XML after a binary preamble) instead of a .cih
  bool crlf = false;  // .cih lines ending in CR LF, as Windows writes them
  std::string file_format = "MRaw";
  std::string colour_type = "Mono";
  std::string omit;           // a field left out: its .cih key, or its .cihx element name
  std::size_t cut_bytes = 0;  // bytes cut off the end of the .mraw
};

struct CineRecording {
  std::vector<cv::Mat> frames;     // CV_8U for 8 bits, CV_16U otherwise
  // biBitCount 8 or 16; 12: packed 12-bit (biCompression 1024); 10: packed 10-bit
  // (biCompression 256), the frames holding the 10-bit codes (< 1024)
  int bits = 16;
  int real_bpp = 12;               // SETUP.RealBPP
  double fps = 2000;               // SETUP.FrameRate (rounded) and dFrameRate
  std::int32_t first_image = -10;  // FirstImageNo: frames before the trigger are negative
  bool bottom_up = true;           // biHeight > 0: the bottom row first
  std::vector<double> times;       // not empty: a time-only block, seconds after TriggerTime
  std::uint16_t compression = 0;
  std::uint32_t bi_compression = 0;  // set for 10 and 12 bits by the writer; others: refusals
  std::size_t cut_bytes = 0;         // bytes cut off the end of the file
};

namespace camera_writer_detail {

inline void put(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i)
    out.push_back(static_cast<char>((value >> (8 * i)) & 0xff));  // little-endian
}

inline void put_at(std::string& out, std::size_t at, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i)
    out[at + static_cast<std::size_t>(i)] = static_cast<char>((value >> (8 * i)) & 0xff);
}

// Pixels row by row: 8-bit bytes, 16-bit little-endian, 12-bit two pixels in three bytes, or
// 10-bit four pixels in five, most significant bits first; `bottom_up` writes the last row
// first.
inline std::string pixel_bytes(const cv::Mat& frame, int bits, bool bottom_up) {
  std::vector<std::uint16_t> values;
  for (int i = 0; i < frame.rows; ++i) {
    const int r = bottom_up ? frame.rows - 1 - i : i;
    for (int c = 0; c < frame.cols; ++c)
      values.push_back(frame.depth() == CV_8U ? frame.at<std::uint8_t>(r, c)
                                              : frame.at<std::uint16_t>(r, c));
  }
  std::string out;
  if (bits == 8) {
    for (std::uint16_t v : values)
      out.push_back(static_cast<char>(v));
  } else if (bits == 16) {
    for (std::uint16_t v : values)
      put(out, v, 2);
  } else if (bits == 10) {
    // One bit stream through the frame, most significant bit first, the last byte padded
    // with zeros.
    std::uint32_t acc = 0;
    int held = 0;
    for (std::uint16_t v : values) {
      acc = (acc << 10) | (v & 0x3ffu);
      held += 10;
      while (held >= 8) {
        held -= 8;
        out.push_back(static_cast<char>((acc >> held) & 0xff));
      }
    }
    if (held > 0)
      out.push_back(static_cast<char>((acc << (8 - held)) & 0xff));
  } else {
    for (std::size_t i = 0; i + 1 < values.size(); i += 2) {
      out.push_back(static_cast<char>(values[i] >> 4));
      out.push_back(static_cast<char>(((values[i] & 0xf) << 4) | (values[i + 1] >> 8)));
      out.push_back(static_cast<char>(values[i + 1] & 0xff));
    }
  }
  return out;
}

inline void write_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace camera_writer_detail

// Writes stem.cih (or stem.cihx) and stem.mraw; returns the header's path.
inline std::filesystem::path write_photron(const std::filesystem::path& stem,
                                           const PhotronRecording& r) {
  using namespace camera_writer_detail;
  const int width = r.frames.front().cols, height = r.frames.front().rows;
  const std::string n = std::to_string(r.frames.size());
  char fps[32];
  std::snprintf(fps, sizeof fps, "%.10g", r.fps);
  const std::string bits = std::to_string(r.bits);
  const std::string effective = std::to_string(r.effective_bits > 0 ? r.effective_bits : r.bits);
  std::filesystem::path header = stem;
  std::string text;
  if (!r.xml) {
    header.replace_extension(".cih");
    const std::vector<std::pair<std::string, std::string>> lines = {
        {"Date", "2026/12/17"},
        {"Camera Type", "FASTCAM test"},
        {"Record Rate(fps)", fps},
        {"Shutter Speed(s)", "1/20000"},
        {"Trigger Mode", "Start"},
        {"Original Total Frame", n},
        {"Total Frame", n},
        {"Start Frame", std::to_string(r.start_frame)},
        {"Image Width", std::to_string(width)},
        {"Image Height", std::to_string(height)},
        {"Color Type", r.colour_type},
        {"Color Bit", bits},
        {"File Format", r.file_format},
        {"EffectiveBit Depth", effective},
        {"EffectiveBit Side", "Lower"},
        {"Comment Text", "test : recording"}};
    const std::string end = r.crlf ? "\r\n" : "\n";
    text = "#Camera Information Header" + end;
    for (const auto& [key, value] : lines) {
      if (key != r.omit)
        text += key + " : " + value + end;
    }
  } else {
    header.replace_extension(".cihx");
    // The preamble real .cihx files carry before their XML.
    text = "!!! This file can not be edited. !!!";
    text.resize(0x100, '\0');
    text += std::string("CIHX\x01\0\0\0\x02\0\0\0", 12);
    text.resize(0x13c, '\0');
    auto element = [&r](const std::string& name, const std::string& value) {
      return name == r.omit ? std::string() : "<" + name + ">" + value + "</" + name + ">\n";
    };
    const std::string resolution = "<resolution>\n" + element("width", std::to_string(width)) +
                                   element("height", std::to_string(height)) + "</resolution>\n";
    text += "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<cih>\n";
    text += "<fileInfo>\n" + element("version", "1.0") + "</fileInfo>\n";
    text += "<imageFileInfo>\n" + element("digitsOfFileNumber", "6") +
            element("fileFormat", r.file_format) + resolution + "</imageFileInfo>\n";
    text += "<imageDataInfo>\n" + resolution + "<colorInfo>\n" + element("type", r.colour_type) +
            element("bit", bits) + "</colorInfo>\n<effectiveBit>\n" + element("depth", effective) +
            element("side", "Lower") + "</effectiveBit>\n</imageDataInfo>\n";
    text += "<frameInfo>\n" + element("recordedFrame", n) + element("totalFrame", n) +
            element("startFrame", std::to_string(r.start_frame)) + "</frameInfo>\n";
    text += "<basicInfo>\n<comment/>\n</basicInfo>\n";
    text += "<recordInfo>\n" + element("recordRate", fps) + element("shutterSpeed", "20000") +
            "</recordInfo>\n</cih>\n";
  }
  write_file(header, text);
  std::string data;
  for (const cv::Mat& frame : r.frames)
    data += pixel_bytes(frame, r.bits, false);
  data.resize(data.size() - std::min(r.cut_bytes, data.size()));
  write_file(std::filesystem::path(stem).replace_extension(".mraw"), data);
  return header;
}

// Writes a .cine: CINEFILEHEADER, BITMAPINFOHEADER, a SETUP of 13484 bytes, an optional
// time-only block (tag 1002), the 64-bit image offsets, then per image an annotation block
// (its size first, the image's size last) and the pixels.
inline void write_cine(const std::filesystem::path& path, const CineRecording& r) {
  using namespace camera_writer_detail;
  const int width = r.frames.front().cols, height = r.frames.front().rows;
  const std::size_t count = r.frames.size();
  const std::uint32_t bi_compression = r.bits == 12 ? 1024 : r.bits == 10 ? 256 : r.bi_compression;
  const std::size_t frame_bytes =
      (static_cast<std::size_t>(width) * height * static_cast<std::size_t>(r.bits) + 7) / 8;
  constexpr std::size_t kSetupBytes = 13484;
  const std::size_t off_setup = 44 + 40;
  const std::size_t time_block = r.times.empty() ? 0 : 8 + 8 * count;
  const std::size_t off_offsets = off_setup + kSetupBytes + time_block;
  const std::uint32_t trigger_seconds = 1797000000, trigger_fraction = 0x40000000;  // .25 s

  std::string out;
  out += "CI";
  put(out, 44, 2);                                         // Headersize
  put(out, r.compression, 2);                              // Compression
  put(out, 1, 2);                                          // Version: 64-bit image offsets
  put(out, static_cast<std::uint32_t>(r.first_image), 4);  // FirstMovieImage
  put(out, count, 4);                                      // TotalImageCount
  put(out, static_cast<std::uint32_t>(r.first_image), 4);  // FirstImageNo
  put(out, count, 4);                                      // ImageCount
  put(out, 44, 4);                                         // OffImageHeader
  put(out, off_setup, 4);                                  // OffSetup
  put(out, off_offsets, 4);                                // OffImageOffsets
  put(out, trigger_fraction, 4);                           // TriggerTime: fractions, then seconds
  put(out, trigger_seconds, 4);

  put(out, 40, 4);  // biSize
  put(out, static_cast<std::uint32_t>(width), 4);
  put(out, static_cast<std::uint32_t>(r.bottom_up ? height : -height), 4);
  put(out, 1, 2);                                                  // biPlanes
  put(out, r.bits == 12 || r.bits == 10 ? 16 : static_cast<unsigned>(r.bits), 2);  // biBitCount
  put(out, bi_compression, 4);
  put(out, frame_bytes, 4);  // biSizeImage
  out.resize(off_setup, '\0');

  std::string setup(kSetupBytes, '\0');
  put_at(setup, 0, static_cast<std::uint64_t>(std::min(r.fps, 65535.0)), 2);  // FrameRate16
  setup[140] = 'S';                                                           // Mark
  setup[141] = 'T';
  put_at(setup, 142, kSetupBytes, 2);                              // Length
  put_at(setup, 768, static_cast<std::uint64_t>(r.fps + 0.5), 4);  // FrameRate
  put_at(setup, 896, static_cast<std::uint64_t>(r.real_bpp), 4);   // RealBPP
  std::uint64_t precise = 0;
  std::memcpy(&precise, &r.fps, 8);
  put_at(setup, 13472, precise, 8);  // dFrameRate
  out += setup;

  if (!r.times.empty()) {
    put(out, time_block, 4);
    put(out, 1002, 2);
    put(out, 0, 2);
    for (double t : r.times) {
      // In 2^-32 s, exactly: a double of seconds since 1970 would round at 2e-7 s.
      const std::int64_t ticks = (static_cast<std::int64_t>(trigger_seconds) << 32) +
                                 trigger_fraction + std::llround(t * 4294967296.0);
      put(out, static_cast<std::uint64_t>(ticks) & 0xffffffffu, 4);
      put(out, static_cast<std::uint64_t>(ticks) >> 32, 4);
    }
  }

  constexpr std::size_t kAnnotationBytes = 8 + 16;  // its size, 16 bytes of annotation, image size
  std::size_t at = off_offsets + 8 * count;
  for (std::size_t k = 0; k < count; ++k) {
    put(out, at, 8);
    at += kAnnotationBytes + frame_bytes;
  }
  for (const cv::Mat& frame : r.frames) {
    put(out, kAnnotationBytes, 4);
    out.append(16, 'a');
    put(out, frame_bytes, 4);
    // Packed 10-bit rows top first whatever biHeight says, as the public readers of such
    // cines take them (docs/formats.md).
    out += pixel_bytes(frame, r.bits, r.bottom_up && r.bits != 10);
  }
  out.resize(out.size() - std::min(r.cut_bytes, out.size()));
  write_file(path, out);
}

}  // namespace grainflow::test
