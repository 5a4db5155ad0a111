#include "grainflow/dic/image_series.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "grainflow/common/error.h"

namespace fs = std::filesystem;
using namespace grainflow::dic;

namespace {

// One folder per process: other build trees may run the same test at the same time.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("grainflow_image_series_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A 16-bit frame whose pixels carry their frame number in the low bits.
cv::Mat frame16(int n) {
  cv::Mat m(24, 32, CV_16U);
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c)
      m.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(40000 + 256 * r + c + n);
  }
  return m;
}

}  // namespace

TEST_CASE("printf pattern with start, end and stride keeps 16-bit precision", "[image_series]") {
  const fs::path dir = scratch("pattern");
  for (int n = 0; n < 7; ++n) {
    cv::imwrite((dir / ("s_" + std::to_string(n) + ".png")).string(), frame16(n));
  }
  ImageSeriesParams p;
  p.source = (dir / "s_%d.png").string();
  p.start = 1;
  p.stride = 2;
  ImageSeries series(p);
  REQUIRE(series.size() == 3);  // 1, 3, 5 (end: while files exist)
  CHECK(series.frame_size() == cv::Size(32, 24));
  CHECK(series.bit_depth() == 16);
  const cv::Mat f = series.read(2);
  REQUIRE(f.type() == CV_32F);
  CHECK(f.at<float>(23, 31) == 40000.0f + 256 * 23 + 31 + 5);  // exact, not scaled to 8 bit
  p.end = 3;
  CHECK(ImageSeries(p).size() == 2);
  p.end = 9;  // 7 and 9 are missing
  CHECK_THROWS_WITH(ImageSeries(p), Catch::Contains("s_7.png") && Catch::Contains("no such file"));
  p.stride = 0;
  CHECK_THROWS_AS(ImageSeries(p), grainflow::ConfigError);
}

TEST_CASE("glob is natural-sorted; colour is converted to grey", "[image_series]") {
  const fs::path dir = scratch("glob");
  for (int n : {10, 2, 1}) {
    cv::Mat colour(8, 8, CV_8UC3, cv::Scalar(0, 0, 10 * n));  // red only (BGR)
    cv::imwrite((dir / ("c_" + std::to_string(n) + ".png")).string(), colour);
  }
  std::ofstream(dir / "other.txt") << "not matched";
  ImageSeriesParams p;
  p.source = (dir / "c_*.png").string();
  ImageSeries series(p);
  REQUIRE(series.size() == 3);
  CHECK_THAT(series.name(0), Catch::EndsWith("c_1.png"));
  CHECK_THAT(series.name(2), Catch::EndsWith("c_10.png"));
  // BT.601 grey of pure red: 0.299 * R.
  CHECK(series.read(2).at<float>(4, 4) == Approx(0.299 * 100).margin(0.6));
  p.source = (dir / "none_*.png").string();
  CHECK_THROWS_AS(ImageSeries(p), grainflow::InputError);
}

TEST_CASE("multi-page TIFF pages are frames", "[image_series]") {
  const fs::path dir = scratch("tiff");
  const fs::path file = dir / "stack.tif";
  std::vector<cv::Mat> pages{frame16(0), frame16(1), frame16(2)};
  REQUIRE(cv::imwritemulti(file.string(), pages));
  ImageSeriesParams p;
  p.source = file.string();
  ImageSeries series(p);
  REQUIRE(series.kind() == ImageSeries::Kind::multipage);
  REQUIRE(series.size() == 3);
  CHECK(series.read(1).at<float>(0, 0) == 40001.0f);
  CHECK(series.read(0).at<float>(0, 0) == 40000.0f);
  CHECK_THAT(series.name(2), Catch::EndsWith("stack.tif page 2"));
}

TEST_CASE("a video is read frame by frame", "[image_series]") {
  const fs::path dir = scratch("video");
  const fs::path file = dir / "clip.avi";
  {
    cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 25,
                           cv::Size(32, 24), false);
    REQUIRE(writer.isOpened());
    for (int n = 0; n < 5; ++n)
      writer.write(cv::Mat(24, 32, CV_8U, cv::Scalar(20 * n + 10)));
  }
  ImageSeriesParams p;
  p.source = file.string();
  p.start = 1;
  p.stride = 2;
  ImageSeries series(p);
  REQUIRE(series.kind() == ImageSeries::Kind::video);
  REQUIRE(series.size() == 2);  // frames 1 and 3
  CHECK(series.read(0).at<float>(5, 5) == Approx(30).margin(1));
  CHECK(series.read(1).at<float>(5, 5) == Approx(70).margin(1));
  CHECK(series.read(0).at<float>(5, 5) == Approx(30).margin(1));  // seeking back
}

TEST_CASE("corrupt frames and frames of another size are InputErrors naming the file",
          "[image_series]") {
  const fs::path dir = scratch("bad");
  cv::imwrite((dir / "b_0.png").string(), frame16(0));
  cv::imwrite((dir / "b_1.png").string(), cv::Mat(10, 10, CV_8U, cv::Scalar(1)));
  std::ofstream(dir / "b_2.png") << "garbage";
  ImageSeriesParams p;
  p.source = (dir / "b_%d.png").string();
  ImageSeries series(p);
  REQUIRE(series.size() == 3);
  CHECK_THROWS_WITH(series.read(1), Catch::Contains("b_1.png' is 10x10 px"));
  CHECK_THROWS_WITH(series.read(2), Catch::Contains("b_2.png") && Catch::Contains("cannot read"));
  std::ofstream(dir / "junk.tif") << "garbage";
  p.source = (dir / "junk.tif").string();
  CHECK_THROWS_AS(ImageSeries(p), grainflow::InputError);
}

TEST_CASE("frames in memory are a series that names no file", "[image_series]") {
  std::vector<cv::Mat> frames;
  for (int n = 0; n < 3; ++n)
    frames.push_back(frame16(n));
  ImageSeries series = ImageSeries::from_frames(frames, "stack");
  CHECK(series.kind() == ImageSeries::Kind::memory);
  CHECK(series.size() == 3);
  CHECK(series.frame_size() == cv::Size(32, 24));
  CHECK(series.bit_depth() == 16);
  CHECK(series.files().empty());
  CHECK(series.name(2) == "stack frame 2");
  const cv::Mat second = series.read(1);
  REQUIRE(second.type() == CV_32F);
  CHECK(second.at<float>(5, 7) == static_cast<float>(frames[1].at<std::uint16_t>(5, 7)));
  // The series reads a copy: changing what it returned leaves the frame as it was.
  cv::Mat changed = series.read(1);
  changed.setTo(0);
  CHECK(series.read(1).at<float>(5, 7) == second.at<float>(5, 7));

  CHECK_THROWS_AS(ImageSeries::from_frames({}, "stack"), grainflow::InputError);
  std::vector<cv::Mat> mixed{frame16(0), cv::Mat(24, 30, CV_16U, cv::Scalar(1))};
  CHECK_THROWS_WITH(ImageSeries::from_frames(mixed, "stack"),
                    Catch::Contains("stack frame 1") && Catch::Contains("30x24"));
  std::vector<cv::Mat> depths{frame16(0), cv::Mat(24, 32, CV_8U, cv::Scalar(1))};
  CHECK_THROWS_WITH(ImageSeries::from_frames(depths, "stack"),
                    Catch::Contains("8-bit") && Catch::Contains("16-bit"));
}
