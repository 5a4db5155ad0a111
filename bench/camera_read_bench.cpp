// Read speed of a high-speed camera recording through ImageSeries: the same speckle frames
// as a Photron 12-bit packed .mraw (with its .cihx), a Phantom 16-bit .cine and a series of
// 16-bit TIFFs, each read from first to last frame into CV_32F grey levels, as correlate
// reads them, and their 10-bit codes as a packed 10-bit .cine (decoded through Phantom's
// table, so to other grey levels). Prints frames/s and MB/s of file read; never fails on a
// time.
//
// The files are written just before they are read, so they come from the page cache: the
// figures are the decoders' cost, not the disk's.
//   build/bench/camera_read_bench [--frames 200] [--size 1024] [--folder /tmp]

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../tests/dic/camera_file_writer.h"  // the writer the camera file tests use
#include "bench_clock.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/synth.h"

namespace fs = std::filesystem;
using namespace grainflow;
using grainflow::bench::Clock;
using grainflow::bench::cpu_seconds;
using grainflow::bench::seconds_since;

namespace {

struct Figures {
  double frames_per_s = 0, mb_per_s = 0, cpu_per_frame_ms = 0;
};

std::uintmax_t bytes_of(const std::vector<std::string>& files) {
  std::uintmax_t total = 0;
  for (const std::string& f : files)
    total += fs::file_size(f);
  return total;
}

// Opens the series and reads every frame once; `checksum` keeps the reads from being
// optimised away and shows that every source gave the same grey levels.
Figures read_all(const std::string& source, double& checksum) {
  const auto start = Clock::now();
  const double cpu = cpu_seconds();
  dic::ImageSeriesParams params;
  params.source = source;
  dic::ImageSeries series(params);
  checksum = 0;
  for (int i = 0; i < series.size(); ++i)
    checksum += series.read(i).at<float>(i % series.frame_size().height, 7);
  const double wall = seconds_since(start);
  Figures f;
  f.frames_per_s = series.size() / wall;
  f.mb_per_s = static_cast<double>(bytes_of(series.files())) / 1048576.0 / wall;
  f.cpu_per_frame_ms = 1e3 * (cpu_seconds() - cpu) / series.size();
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 200, size = 1024;
  fs::path folder = fs::temp_directory_path();
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames"))
      frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--size"))
      size = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--folder"))
      folder = argv[i + 1];
  }
  const fs::path dir = folder / ("grainflow_camera_read_bench_" + std::to_string(getpid()));
  fs::create_directories(dir);

  // One speckle image shifted by a pixel per frame: rendering 200 megapixel frames would
  // take longer than reading them, and the decoders do not care what the pixels show.
  dic::SpeckleParams speckle;
  speckle.width = size + frames;
  speckle.height = size;
  const dic::SpecklePattern pattern(speckle);
  dic::CameraParams camera;
  camera.width = size + frames;
  camera.height = size;
  camera.bit_depth = 16;
  cv::Mat wide;
  dic::render_frame(pattern, dic::Motion(dic::MotionParams{}), 0, camera)
      .convertTo(wide, CV_16U, 4095.0 / 65535.0);

  test::PhotronRecording photron;
  photron.xml = true;
  photron.fps = 20000;
  test::CineRecording cine, cine10;
  cine.fps = cine10.fps = 20000;
  cine10.bits = 10;
  for (int n = 0; n < frames; ++n) {
    const cv::Mat frame = wide(cv::Rect(n, 0, size, size)).clone();
    photron.frames.push_back(frame);
    cine.frames.push_back(frame);
    // Its 10-bit codes: the table turns them into other grey levels than the 12-bit ones, so
    // this source is timed but left out of the comparison.
    cv::Mat codes;
    frame.convertTo(codes, CV_16U, 0.25);
    cine10.frames.push_back(codes);
    char name[32];
    std::snprintf(name, sizeof name, "f_%04d.tif", n);
    cv::imwrite((dir / name).string(), frame);
  }
  const fs::path cihx = test::write_photron(dir / "rec", photron);
  test::write_cine(dir / "rec.cine", cine);
  test::write_cine(dir / "rec10.cine", cine10);
  photron.frames.clear();
  cine.frames.clear();
  cine10.frames.clear();

  std::printf("%d frames of %dx%d px, 12-bit grey levels, read from the page cache\n", frames,
              size, size);
  std::printf("%-28s %10s %10s %14s\n", "source", "frames/s", "MB/s", "CPU ms/frame");
  double reference = 0;
  bool same = true;
  const std::pair<const char*, std::string> sources[] = {
      {"Photron .mraw 12-bit packed", cihx.string()},
      {"Phantom .cine 16-bit", (dir / "rec.cine").string()},
      {"16-bit TIFF files", (dir / "f_%04d.tif").string()},
      {"Phantom .cine 10-bit packed", (dir / "rec10.cine").string()}};
  for (const auto& [label, source] : sources) {
    double checksum = 0;
    read_all(source, checksum);  // warm-up: every file in the page cache
    const Figures f = read_all(source, checksum);
    if (label == sources[0].first)
      reference = checksum;
    if (label != sources[3].first)
      same = same && checksum == reference;
    std::printf("%-28s %10.1f %10.1f %14.2f\n", label, f.frames_per_s, f.mb_per_s,
                f.cpu_per_frame_ms);
  }
  std::printf("same grey levels from every 12-bit source: %s\n", same ? "yes" : "NO");
  fs::remove_all(dir);
  return 0;
}
