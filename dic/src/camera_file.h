#pragma once
// High-speed camera recordings read one frame at a time straight from the camera's files:
//   - Photron FASTCAM: a .cih (text, "Key : Value" lines) or .cihx (XML after a binary
//     preamble) header beside a .mraw of the same name, which holds the frames back to back:
//     8-bit, 16-bit little-endian, or 12-bit packed big-endian, 2 pixels in 3 bytes;
//   - Phantom: a .cine (CINEFILEHEADER, BITMAPINFOHEADER, SETUP, tagged blocks, a table of
//     64-bit image offsets, each image behind an annotation block), grey, uncompressed 8 or
//     16 bits, 12-bit packed (biCompression 1024), or 10-bit packed (biCompression 256: 4
//     pixels in 5 bytes, most significant bits first, decoded to 12-bit linear grey levels
//     through Phantom's table, phantom_lut.h).
// The header is parsed and checked against the file's size when the file is opened, so that
// a missing field, a variant that is not read or a truncated file is an InputError naming
// the file and the field before any frame is correlated.
//
// Formats as described by the pyMRAW project (ladisk/pyMRAW: J. Javh, J. Slavic, M. Boltezar,
// Mech. Syst. Signal Process. 88, 89-99, 2017) for Photron, and by Vision Research's "Cine File
// Format" document as transcribed in pycine (ottomatic-io/pycine, pycine/cine.py) for Phantom.
//
// Threading: not thread-safe (one open file and its read position); read from one thread.

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/image_series.h"

namespace grainflow::dic {

// By extension (any case): .cih, .cihx, .mraw or .cine.
bool is_camera_file(const std::string& path);

class CameraFile {
 public:
  // `path`: the .cih, .cihx or .mraw of a Photron recording, or a .cine.
  explicit CameraFile(const std::string& path);

  // Of the whole file: frame_numbers and times per frame of the file.
  const CameraInfo& info() const { return info_; }
  int frames() const { return static_cast<int>(info_.frame_numbers.size()); }
  cv::Size size() const { return size_; }
  // The header and the data file (Photron), or the one .cine.
  const std::vector<std::string>& files() const { return files_; }

  // Frame `k` of the file (0-based) as CV_8U or CV_16U grey levels, top row first.
  // InputError naming the file and frame when its bytes are not all there.
  cv::Mat read(int k);

 private:
  enum class Packing { u8, u16_little, u12_big, p10_big };
  void open_photron(const std::string& path);
  void open_cine(const std::string& path);
  void open_data();
  std::uint64_t frame_bytes() const;

  CameraInfo info_;
  cv::Size size_;
  Packing packing_ = Packing::u8;
  bool bottom_up_ = false;              // rows stored bottom row first (a cine's biHeight > 0)
  std::string data_file_;               // the file that holds the pixels
  std::vector<std::string> files_;      // header (if separate) and data file
  std::vector<std::uint64_t> offsets_;  // cine: per frame, its annotation block
  std::ifstream data_;
  std::vector<unsigned char> buffer_;  // one frame's bytes
};

}  // namespace grainflow::dic
