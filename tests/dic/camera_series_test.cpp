// High-speed camera files read as image series (image_series.h, Kind::camera): recordings
// written here with known pixels (camera_file_writer.h) are read back through the public
// series API, pixel for pixel, with the header's frame rate, frame numbers and times; every
// kind of bad file is an InputError naming the file and the field.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>

#include "camera_file_writer.h"
#include "grainflow/common/error.h"
#include "grainflow/dic/image_series.h"

namespace fs = std::filesystem;
using namespace grainflow::dic;
using grainflow::test::CineRecording;
using grainflow::test::PhotronRecording;

namespace {

// One folder per process: other build trees may run the same test at the same time.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("grainflow_camera_series_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Frame n of `width` x `height` px whose pixels differ from each other and from frame to
// frame, spread over the whole range of `bits` (the top bits matter as much as the low ones).
cv::Mat frame(int n, int width, int height, int bits) {
  cv::Mat m(height, width, bits == 8 ? CV_8U : CV_16U);
  const int range = 1 << bits;
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      const int v = ((r * width + c) * 2654435 + n * 977 + 13) % range;
      if (bits == 8)
        m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(v);
      else
        m.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(v);
    }
  }
  return m;
}

std::vector<cv::Mat> frames(int count, int width, int height, int bits) {
  std::vector<cv::Mat> out;
  for (int n = 0; n < count; ++n)
    out.push_back(frame(n, width, height, bits));
  return out;
}

// The largest difference between a series frame (CV_32F) and the frame written.
double largest_difference(const cv::Mat& read, const cv::Mat& written) {
  cv::Mat expected;
  written.convertTo(expected, CV_32F);
  return cv::norm(read, expected, cv::NORM_INF);
}

ImageSeries open(const fs::path& path, int start = 0, int end = -1, int stride = 1) {
  ImageSeriesParams p;
  p.source = path.string();
  p.start = start;
  p.end = end;
  p.stride = stride;
  return ImageSeries(p);
}

}  // namespace

TEST_CASE("Photron .cih with 12-bit packed .mraw: exact pixels, rate, frame numbers", "[camera]") {
  const fs::path dir = scratch("cih12");
  PhotronRecording r;
  // 7 x 4 px: rows of an odd width put a pixel pair across two rows.
  r.frames = frames(5, 7, 4, 12);
  r.fps = 5000;
  r.start_frame = -2;
  const fs::path header = grainflow::test::write_photron(dir / "rec", r);
  ImageSeries series = open(header);
  REQUIRE(series.kind() == ImageSeries::Kind::camera);
  REQUIRE(series.size() == 5);
  CHECK(series.frame_size() == cv::Size(7, 4));
  CHECK(series.bit_depth() == 12);
  for (int n = 0; n < 5; ++n)
    CHECK(largest_difference(series.read(n), r.frames[static_cast<std::size_t>(n)]) == 0);
  CHECK(series.read(0).at<float>(3, 6) == r.frames[0].at<std::uint16_t>(3, 6));
  REQUIRE(series.camera());
  const CameraInfo& camera = *series.camera();
  CHECK(camera.format == "Photron MRAW");
  CHECK(camera.fps == 5000);
  CHECK(camera.frame_numbers == std::vector<std::int64_t>{-2, -1, 0, 1, 2});
  CHECK(camera.times[0] == Approx(-2.0 / 5000));
  CHECK(camera.times[4] == Approx(2.0 / 5000));
  CHECK_FALSE(camera.times_recorded);
  CHECK(series.files() == std::vector<std::string>{header.string(), (dir / "rec.mraw").string()});
  CHECK_THAT(series.name(3), Catch::EndsWith("rec.cih frame 3"));
}

TEST_CASE("Photron .cihx with 16-bit .mraw; start and stride; the .mraw finds its header",
          "[camera]") {
  const fs::path dir = scratch("cihx16");
  PhotronRecording r;
  r.frames = frames(6, 16, 10, 16);
  r.bits = 16;
  r.effective_bits = 12;
  r.xml = true;
  r.fps = 12500;
  r.start_frame = 40;
  const fs::path header = grainflow::test::write_photron(dir / "rec", r);
  CHECK(header.extension() == ".cihx");
  for (const fs::path& given : {header, dir / "rec.mraw"}) {
    ImageSeries series = open(given, 1, 5, 2);  // frames 1, 3, 5
    REQUIRE(series.size() == 3);
    CHECK(series.bit_depth() == 12);  // EffectiveBit Depth on the lower side
    CHECK(largest_difference(series.read(2), r.frames[5]) == 0);
    CHECK(largest_difference(series.read(0), r.frames[1]) == 0);
    CHECK(series.read(1).at<float>(9, 15) == r.frames[3].at<std::uint16_t>(9, 15));
    CHECK(series.camera()->fps == 12500);
    CHECK(series.camera()->frame_numbers == std::vector<std::int64_t>{41, 43, 45});
    CHECK(series.camera()->times[1] == Approx(43.0 / 12500));
  }
}

TEST_CASE("Photron .cih with CR LF lines and 8-bit .mraw", "[camera]") {
  const fs::path dir = scratch("cih8");
  PhotronRecording r;
  r.frames = frames(3, 9, 5, 8);
  r.bits = 8;
  r.crlf = true;
  r.fps = 250.5;
  ImageSeries series = open(grainflow::test::write_photron(dir / "rec", r));
  REQUIRE(series.size() == 3);
  CHECK(series.bit_depth() == 8);
  CHECK(series.camera()->fps == 250.5);
  for (int n = 0; n < 3; ++n)
    CHECK(largest_difference(series.read(n), r.frames[static_cast<std::size_t>(n)]) == 0);
}

TEST_CASE("Phantom .cine, 16-bit bottom-up with a time block", "[camera]") {
  const fs::path dir = scratch("cine16");
  CineRecording r;
  r.frames = frames(4, 12, 6, 12);
  r.fps = 2000;
  r.first_image = -10;
  // Time stamps 1 us off the nominal 1/fps grid: read from the block, not from the rate.
  for (int k = 0; k < 4; ++k)
    r.times.push_back((-10 + k) / 2000.0 + 1e-6 * k);
  grainflow::test::write_cine(dir / "rec.cine", r);
  ImageSeries series = open(dir / "rec.cine");
  REQUIRE(series.size() == 4);
  CHECK(series.frame_size() == cv::Size(12, 6));
  CHECK(series.bit_depth() == 12);  // RealBPP of a 16-bit cine
  for (int n = 0; n < 4; ++n)
    CHECK(largest_difference(series.read(n), r.frames[static_cast<std::size_t>(n)]) == 0);
  // The top row of the image comes first, though the file holds the bottom row first.
  CHECK(series.read(1).at<float>(0, 0) == r.frames[1].at<std::uint16_t>(0, 0));
  const CameraInfo& camera = *series.camera();
  CHECK(camera.format == "Phantom cine");
  CHECK(camera.fps == 2000);
  CHECK(camera.frame_numbers == std::vector<std::int64_t>{-10, -9, -8, -7});
  REQUIRE(camera.times_recorded);
  for (int k = 0; k < 4; ++k)
    CHECK(camera.times[static_cast<std::size_t>(k)] ==
          Approx(r.times[static_cast<std::size_t>(k)]).margin(1e-9));
  CHECK(series.files() == std::vector<std::string>{(dir / "rec.cine").string()});
}

// Packed 10-bit: codes of Phantom's companding curve, 4 pixels in 5 bytes through the whole
// frame. A width of 7 makes rows end inside a byte, so that a reader that restarts each row
// at a byte boundary, or that drops the padding bits wrongly, is seen. The expected grey
// levels are entries of Vision Research's table as pycine (linLUT.py) and NASA's uPSP reader
// (CineReader.cpp) publish it.
TEST_CASE("Phantom .cine, packed 10-bit of an odd width, through Phantom's table", "[camera]") {
  const fs::path dir = scratch("cine10");
  const std::vector<std::pair<int, float>> table = {
      {0, 2},     {1, 5},     {14, 17},    {64, 64},     {100, 98},    {255, 288},   {256, 290},
      {511, 994}, {512, 998}, {767, 2261}, {1000, 3947}, {1014, 4064}, {1015, 4095}, {1023, 4095},
      {13, 17},   {200, 204}, {150, 145},  {160, 156},   {63, 63},     {2, 6},       {1022, 4095}};
  CineRecording r;
  r.bits = 10;
  r.bottom_up = true;  // biHeight > 0 as a camera writes it; the packed rows are top first
  for (int k = 0; k < 2; ++k) {
    cv::Mat codes(3, 7, CV_16U);
    for (int i = 0; i < 21; ++i)  // the second frame shifted by 5 entries of the table
      codes.at<std::uint16_t>(i / 7, i % 7) =
          static_cast<std::uint16_t>(table[static_cast<std::size_t>((i + 5 * k) % 21)].first);
    r.frames.push_back(codes);
  }
  grainflow::test::write_cine(dir / "p10.cine", r);
  // 21 pixels of 10 bits: 26.25 bytes, so 27 per image.
  CHECK(fs::file_size(dir / "p10.cine") == 44 + 40 + 13484 + 2 * 8 + 2 * (24 + 27));
  ImageSeries series = open(dir / "p10.cine");
  REQUIRE(series.size() == 2);
  CHECK(series.frame_size() == cv::Size(7, 3));
  CHECK(series.bit_depth() == 12);
  for (int k = 0; k < 2; ++k) {
    const cv::Mat grey = series.read(k);
    for (int i = 0; i < 21; ++i) {
      const auto& [code, level] = table[static_cast<std::size_t>((i + 5 * k) % 21)];
      INFO("frame " << k << ", pixel " << i << ", code " << code);
      CHECK(grey.at<float>(i / 7, i % 7) == level);
    }
  }
  // The image size rounds up: a frame 3 bytes short is cut, not read with stale bytes.
  r.cut_bytes = 3;
  grainflow::test::write_cine(dir / "cut.cine", r);
  ImageSeries cut = open(dir / "cut.cine");
  CHECK_THROWS_WITH(cut.read(1), Catch::Contains("'" + (dir / "cut.cine").string() +
                                                 "' frame 1: truncated (24 of 27 bytes)"));
}

TEST_CASE("Phantom .cine, 8-bit top-down, and packed 12-bit, without time stamps", "[camera]") {
  const fs::path dir = scratch("cine8");
  CineRecording r8;
  r8.frames = frames(3, 10, 4, 8);
  r8.bits = 8;
  r8.bottom_up = false;
  r8.first_image = 0;
  r8.fps = 1234.5;  // dFrameRate, more precise than the whole-number FrameRate
  grainflow::test::write_cine(dir / "eight.cine", r8);
  ImageSeries eight = open(dir / "eight.cine");
  REQUIRE(eight.size() == 3);
  CHECK(eight.bit_depth() == 8);
  CHECK(eight.camera()->fps == 1234.5);
  CHECK_FALSE(eight.camera()->times_recorded);
  CHECK(eight.camera()->times[2] == Approx(2 / 1234.5));
  for (int n = 0; n < 3; ++n)
    CHECK(largest_difference(eight.read(n), r8.frames[static_cast<std::size_t>(n)]) == 0);

  CineRecording r12;
  r12.frames = frames(3, 7, 6, 12);
  r12.bits = 12;
  grainflow::test::write_cine(dir / "packed.cine", r12);
  ImageSeries packed = open(dir / "packed.cine", 1);
  REQUIRE(packed.size() == 2);
  CHECK(packed.bit_depth() == 12);
  CHECK(largest_difference(packed.read(0), r12.frames[1]) == 0);
  CHECK(largest_difference(packed.read(1), r12.frames[2]) == 0);
  CHECK(packed.camera()->frame_numbers == std::vector<std::int64_t>{-9, -8});
}

TEST_CASE("bad camera files are InputErrors naming the file and the field", "[camera]") {
  const fs::path dir = scratch("bad");
  auto error_of = [](const fs::path& path) -> std::string {
    try {
      ImageSeries series = open(path);
      for (int i = 0; i < series.size(); ++i)
        series.read(i);
    } catch (const grainflow::InputError& e) {
      return e.what();
    }
    return "no InputError";
  };
  PhotronRecording good;
  good.frames = frames(3, 8, 4, 12);

  SECTION("a .mraw shorter than Total Frame frames") {
    PhotronRecording r = good;
    r.cut_bytes = 1;
    const std::string e = error_of(grainflow::test::write_photron(dir / "cut", r));
    CHECK_THAT(e, Catch::Contains((dir / "cut.mraw").string()) && Catch::Contains("truncated") &&
                      Catch::Contains("'Total Frame'") && Catch::Contains("143 bytes"));
  }
  SECTION("a .cih without its frame rate") {
    PhotronRecording r = good;
    r.omit = "Record Rate(fps)";
    const std::string e = error_of(grainflow::test::write_photron(dir / "norate", r));
    CHECK_THAT(e, Catch::Contains((dir / "norate.cih").string()) &&
                      Catch::Contains("no field 'Record Rate(fps)'"));
  }
  SECTION("a .cihx without <totalFrame>") {
    PhotronRecording r = good;
    r.xml = true;
    r.omit = "totalFrame";
    const std::string e = error_of(grainflow::test::write_photron(dir / "nototal", r));
    CHECK_THAT(e, Catch::Contains((dir / "nototal.cihx").string()) &&
                      Catch::Contains("no field <frameInfo/totalFrame>"));
  }
  SECTION("a 10-bit Color Bit") {
    PhotronRecording r = good;
    r.bits = 10;
    r.frames = frames(3, 8, 4, 16);
    const std::string e = error_of(grainflow::test::write_photron(dir / "ten", r));
    CHECK_THAT(e, Catch::Contains("'Color Bit' is 10: unsupported bit depth"));
  }
  SECTION("a recording saved as TIFF") {
    PhotronRecording r = good;
    r.file_format = "TIFF";
    const std::string e = error_of(grainflow::test::write_photron(dir / "tiff", r));
    CHECK_THAT(e, Catch::Contains("'File Format' is 'TIFF'"));
  }
  SECTION("a frame rate of zero") {
    PhotronRecording r = good;
    r.xml = true;
    r.fps = 0;  // written as "0"
    const std::string e = error_of(grainflow::test::write_photron(dir / "zero", r));
    CHECK_THAT(e, Catch::Contains("<recordInfo/recordRate> is 0, not between"));
  }
  SECTION("a .mraw without a header, a header without its .mraw") {
    grainflow::test::write_photron(dir / "alone", good);
    fs::remove(dir / "alone.cih");
    CHECK_THAT(error_of(dir / "alone.mraw"),
               Catch::Contains("no header") && Catch::Contains((dir / "alone.cih").string()));
    grainflow::test::write_photron(dir / "header", good);
    fs::remove(dir / "header.mraw");
    CHECK_THAT(error_of(dir / "header.cih"),
               Catch::Contains("no data file '" + (dir / "header.mraw").string() + "'"));
  }
  CineRecording cine;
  cine.frames = frames(3, 8, 4, 16);
  SECTION("a cine cut inside its last image") {
    CineRecording r = cine;
    r.cut_bytes = 100;  // the offsets table points past the end: said on opening
    grainflow::test::write_cine(dir / "cut.cine", r);
    CHECK_THAT(error_of(dir / "cut.cine"), Catch::Contains((dir / "cut.cine").string()) &&
                                               Catch::Contains("image 2 at offset") &&
                                               Catch::Contains("truncated"));
    r.cut_bytes = 10;  // the annotation is there, the pixels are not: said on reading
    grainflow::test::write_cine(dir / "short.cine", r);
    CHECK_THAT(error_of(dir / "short.cine"), Catch::Contains("'" + (dir / "short.cine").string() +
                                                             "' frame 2: truncated (54 of "
                                                             "64 bytes)"));
  }
  SECTION("a JPEG-compressed cine") {
    CineRecording r = cine;
    r.compression = 1;
    grainflow::test::write_cine(dir / "jpeg.cine", r);
    CHECK_THAT(error_of(dir / "jpeg.cine"), Catch::Contains("Compression 1 (JPEG) is not read"));
  }
  SECTION("a cine of another biCompression") {
    CineRecording r = cine;
    r.bi_compression = 512;
    grainflow::test::write_cine(dir / "p512.cine", r);
    CHECK_THAT(error_of(dir / "p512.cine"), Catch::Contains((dir / "p512.cine").string()) &&
                                                Catch::Contains("biCompression 512 is not read"));
  }
  SECTION("a colour cine") {
    CineRecording r = cine;
    r.bits = 24;
    r.frames = frames(3, 8, 4, 8);
    grainflow::test::write_cine(dir / "colour.cine", r);
    CHECK_THAT(error_of(dir / "colour.cine"),
               Catch::Contains("biBitCount 24: unsupported bit depth"));
  }
  SECTION("random bytes named .cine") {
    std::ofstream(dir / "junk.cine") << "not a cine at all";
    CHECK_THAT(error_of(dir / "junk.cine"), Catch::Contains("no CINEFILEHEADER"));
  }
}
