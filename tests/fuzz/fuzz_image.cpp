// Fuzz target: the image-series loader on arbitrary file contents.
//
// The input is written to disk and opened as `grainflow correlate` would: as one (possibly
// multi-page) TIFF; as a two-frame printf pattern whose frames are both the input; as a
// two-frame glob whose second frame is a small valid PNG (so that a first frame of another
// size must be refused); as a Phantom .cine; and as a Photron .cih and .cihx header beside
// a 64 KiB .mraw of fixed bytes (so that what the header declares meets a real data file).
// Every frame of each series is read and must come back as CV_32F grey of the series'
// size. OpenCV picks the decoder from the file's signature, not its name, so every codec
// OpenCV was built with is reached.

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.h"
#include "grainflow/dic/image_series.h"

namespace {

using grainflow::fuzz::check;

void read_all(const grainflow::dic::ImageSeriesParams& params) {
  grainflow::dic::ImageSeries series(params);
  check(series.size() > 0, "a series that opens has frames");
  // Pages are decoded one by one from the start of the file; a few are enough.
  const int n = std::min(series.size(), 4);
  for (int i = 0; i < n; ++i) {
    const cv::Mat frame = series.read(i);
    check(frame.type() == CV_32FC1, "frames are CV_32F grey");
    check(frame.size() == series.frame_size(), "frames have the series' size");
  }
}

const std::vector<std::uint8_t>& small_png() {
  static const std::vector<std::uint8_t> bytes = [] {
    std::vector<std::uint8_t> out;
    cv::Mat image(8, 8, CV_8UC1);
    cv::randu(image, 0, 255);
    cv::imencode(".png", image, out);
    return out;
  }();
  return bytes;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // OpenCV's own cap is 2^30 pixels, 4 GiB as float: beyond the fuzzer's memory limit.
  // A decoder that believes a corrupt header still gets an image of 16 Mpx to fill.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "16777216", 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using grainflow::fuzz::expect_user_errors;
  using grainflow::fuzz::write_input;
  const auto folder = grainflow::fuzz::scratch_folder();

  expect_user_errors([&] {
    grainflow::dic::ImageSeriesParams params;
    params.source = write_input("stack.tif", data, size).string();
    read_all(params);
  });
  expect_user_errors([&] {
    write_input("frame_000.png", data, size);
    write_input("frame_001.png", data, size);
    grainflow::dic::ImageSeriesParams params;
    params.source = (folder / "frame_%03d.png").string();
    params.end = 1;
    read_all(params);
  });
  expect_user_errors([&] {
    write_input("glob_1.tif", data, size);
    write_input("glob_2.tif", small_png().data(), small_png().size());
    grainflow::dic::ImageSeriesParams params;
    params.source = (folder / "glob_*.tif").string();
    read_all(params);
  });
  expect_user_errors([&] {
    grainflow::dic::ImageSeriesParams params;
    params.source = write_input("rec.cine", data, size).string();
    read_all(params);
  });
  const std::vector<std::uint8_t> mraw(65536, 0x5a);
  write_input("rec.mraw", mraw.data(), mraw.size());
  for (const char* header : {"rec.cih", "rec.cihx"}) {
    expect_user_errors([&] {
      grainflow::dic::ImageSeriesParams params;
      params.source = write_input(header, data, size).string();
      read_all(params);
    });
    std::filesystem::remove(folder / header);  // the .mraw would find it next time
  }
  return 0;
}
