// `grainflow correlate` as a user runs it: a small synthetic series rendered here, the
// result file, the CSV and the XDMF sidecar, and every kind of bad input ending in one
// clear message naming the file or key and a non-zero exit code.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "../tools/run_program.h"
#include "../tools/xdmf_check.h"
#include "camera_file_writer.h"
#include "grainflow/common/h5.h"
#include "grainflow/dic/result_reader.h"
#include "grainflow/dic/synth.h"

namespace fs = std::filesystem;
using grainflow::test::run_grainflow;
using namespace grainflow;

namespace {

constexpr double kUx = 0.3, kUy = -0.2;  // per frame [px]

// One folder per process: other build trees may run the same test at the same time.
fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("grainflow_correlate_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Frame n of the tests' translation (kUx, kUy px per frame), 192x160 px, rendered at
// `bit_depth` (8 or 16) bits.
cv::Mat translation_frame(int n, int bit_depth = 8) {
  dic::SpeckleParams speckle;
  speckle.width = 192;
  speckle.height = 160;
  speckle.seed = 5;
  const dic::SpecklePattern pattern(speckle);
  dic::MotionParams motion;
  motion.ux = kUx;
  motion.uy = kUy;
  dic::CameraParams camera;
  camera.width = 192;
  camera.height = 160;
  camera.bit_depth = bit_depth;
  return dic::render_frame(pattern, dic::Motion(motion), n, camera);
}

// Frames f_000.png ... of the translation.
void write_series(const fs::path& dir, int frames) {
  for (int n = 0; n < frames; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "f_%03d.png", n);
    cv::imwrite((dir / name).string(), translation_frame(n));
  }
}

// Mean of a stage's valid facets of `name`, and how many there were.
std::pair<double, std::size_t> valid_mean(const h5::File& file, const std::string& name,
                                          std::size_t stage) {
  const auto status = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/status", stage);
  const auto values = h5::read_stack_entry<double>(file.id(), name, stage);
  double sum = 0;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < status.size(); ++i) {
    if (status.data[i] == 0) {
      sum += values.data[i];
      ++valid;
    }
  }
  return {valid ? sum / static_cast<double>(valid) : std::nan(""), valid};
}

// Quoted for the shell (built by appending: GCC 12 misreports "'" + s + "'" as overlapping).
std::string q(const fs::path& p) {
  std::string out = "'";
  out += p.string();
  out += '\'';
  return out;
}

}  // namespace

TEST_CASE("correlate writes velocity fields, CSV and XDMF from options alone", "[cli][dic]") {
  const fs::path dir = scratch("ok");
  write_series(dir, 4);
  const fs::path out = dir / "out" / "run.h5";
  const auto r = run_grainflow("correlate --images " + q(dir / "f_%03d.png") +
                               " --facet 32 --step 16 --fps 200 --scale 0.5 --csv -o " + q(out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("3 pairs"));

  h5::File file = h5::open_grainflow_file(out, "dic");
  CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
  CHECK(h5::read_real_attribute(file.id(), "scale") == Approx(0.5e-3));
  const auto time = h5::read_dataset<double>(file.id(), "/stages/time");
  REQUIRE(time.size() == 3);
  CHECK(time.data[1] == Approx(1.5 / 200.0));  // midpoint of frames 1 and 2
  const auto status = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/status", 2);
  const auto u = h5::read_stack_entry<float>(file.id(), "/fields/u", 2);
  const auto vx = h5::read_stack_entry<float>(file.id(), "/fields/vx", 2);
  const auto vy = h5::read_stack_entry<float>(file.id(), "/fields/vy", 2);
  const auto sigma_u = h5::read_stack_entry<float>(file.id(), "/fields/sigma_u", 2);
  const auto sigma_vx = h5::read_stack_entry<float>(file.id(), "/fields/sigma_vx", 2);
  const auto noise = h5::read_dataset<double>(file.id(), "/stages/noise_level");
  REQUIRE(noise.size() == 3);
  // 8-bit rounding alone: 1/sqrt(12) = 0.29 grey levels of noise.
  CHECK(noise.data[2] > 0.15);
  CHECK(noise.data[2] < 0.6);
  CHECK(h5::read_meta(file.id(), "/fields/sigma_vx").units == "m/s");
  REQUIRE(status.dims == std::vector<hsize_t>{9, 11});
  std::size_t valid = 0;
  for (std::size_t i = 0; i < status.size(); ++i) {
    if (status.data[i] != 0) {
      CHECK(std::isnan(sigma_u.data[i]));
      continue;
    }
    ++valid;
    CHECK(sigma_u.data[i] > 0);
    CHECK(sigma_u.data[i] < 0.005);
    CHECK(sigma_vx.data[i] == Approx(sigma_u.data[i] * 0.5e-3 * 200).epsilon(1e-5));
    // Per facet (the random error over facets is below 0.001 px).
    CHECK(u.data[i] == Approx(kUx).margin(0.01));
    CHECK(vx.data[i] == Approx(kUx * 0.5e-3 * 200).margin(0.01 * 0.5e-3 * 200));
    CHECK(vy.data[i] == Approx(kUy * 0.5e-3 * 200).margin(0.01 * 0.5e-3 * 200));
  }
  CHECK(valid >= 70);  // of 99: the facets the motion carries out of the image are flagged

  std::ifstream csv(dir / "out" / "run_pair_0001.csv");
  std::string header;
  std::getline(csv, header);
  CHECK(header == "x [px], y [px], u [px], v [px], vx [m/s], vy [m/s], zncc [-], status [-], "
                  "sigma_u [px], sigma_v [px], sigma_vx [m/s], sigma_vy [m/s]");
  std::size_t lines = 0;
  for (std::string line; std::getline(csv, line);)
    ++lines;
  CHECK(lines == 99);
  std::ifstream xmf(dir / "out" / "run.xmf");
  const std::string xml((std::istreambuf_iterator<char>(xmf)), std::istreambuf_iterator<char>());
  CHECK_THAT(xml, Catch::Contains("TopologyType=\"3DSMesh\" Dimensions=\"1 9 11\""));
  CHECK_THAT(xml, Catch::Contains("run.h5:/xdmf/000000/velocity"));
  CHECK_THAT(xml, Catch::Contains("GeometryType=\"XY\""));
  CHECK_THAT(xml, Catch::Contains("run.h5:/xdmf/000002/sigma_u"));
  // 3 pairs, each with geometry, 2 vectors and 10 scalars.
  CHECK(test::check_xdmf_file(dir / "out" / "run.xmf") == 3 * 13);
}

TEST_CASE("correlate records the shape function of every facet", "[cli][dic]") {
  const fs::path dir = scratch("shape");
  write_series(dir, 2);
  for (const auto& [shape, order] : {std::pair{"first", 1}, {"second", 2}}) {
    const fs::path out = dir / (std::string(shape) + ".h5");
    const auto r =
        run_grainflow("correlate -q --images " + q(dir / "f_%03d.png") +
                      " --facet 32 --step 16 --shape-function " + shape + " -o " + q(out));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    h5::File file = h5::open_grainflow_file(out, "dic");
    const auto status = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/status", 0);
    const auto shape_order =
        h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/shape_order", 0);
    const auto u = h5::read_stack_entry<float>(file.id(), "/fields/u", 0);
    std::size_t valid = 0;
    for (std::size_t i = 0; i < status.size(); ++i) {
      if (status.data[i] != 0)
        continue;
      ++valid;
      CHECK(shape_order.data[i] == order);
      CHECK(u.data[i] == Approx(kUx).margin(0.01));
    }
    CHECK(valid >= 70);
  }
}

// A high-speed camera's own files as the input: a 12-bit packed .mraw with its .cihx, no
// --fps. The frame rate comes from the header (velocities in m/s without being told it), the
// times count from the trigger, and the packed grey levels carry the speckle as well as a
// PNG series does (the same bias bound as above).
TEST_CASE("correlate reads a Photron 12-bit .mraw with the frame rate of its header",
          "[cli][dic][camera]") {
  const fs::path dir = scratch("mraw");
  test::PhotronRecording recording;
  recording.xml = true;
  recording.fps = 5000;
  recording.start_frame = -2;
  for (int n = 0; n < 3; ++n) {
    cv::Mat twelve;  // the 16-bit rendering to 12 bits, as the camera would quantise it
    translation_frame(n, 16).convertTo(twelve, CV_16U, 4095.0 / 65535.0);
    recording.frames.push_back(twelve);
  }
  const fs::path header = test::write_photron(dir / "rec", recording);
  const fs::path out = dir / "run.h5";
  const auto r = run_grainflow("correlate --images " + q(header) +
                               " --facet 32 --step 16 --scale 0.5 -o " + q(out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("5000 fps from '" + header.string() + "'"));
  CHECK_THAT(r.output, !Catch::Contains("no frame rate"));

  h5::File file = h5::open_grainflow_file(out, "dic");
  CHECK(h5::read_real_attribute(file.id(), "fps") == 5000);
  const auto time = h5::read_dataset<double>(file.id(), "/stages/time");
  REQUIRE(time.size() == 2);
  CHECK(time.data[0] == Approx(-1.5 / 5000));  // midpoint of frames -2 and -1 of the trigger
  const auto [u, valid] = valid_mean(file, "/fields/u", 1);
  const auto [v, valid_v] = valid_mean(file, "/fields/v", 1);
  const auto [vx, valid_vx] = valid_mean(file, "/fields/vx", 1);
  REQUIRE(valid >= 70);  // of 99, as for the PNG series
  // The bias of the mean [px], as bounded above for each facet.
  CHECK(std::abs(u - kUx) < 0.01);
  CHECK(std::abs(v - kUy) < 0.01);
  const double px_to_velocity = 0.5e-3 * 5000;  // scale [m/px] x fps from the header
  CHECK(std::abs(vx - kUx * px_to_velocity) < 0.01 * px_to_velocity);
}

namespace {

// A 16-bit cine of the translation rendered at the given frame numbers of the motion (kUx,
// kUy px per 1/2000 s), with a time block stamping each frame at number / 2000 s when
// `stamped`; `bits` 10: packed 10-bit, the rendering quantised to 10-bit codes.
fs::path write_translation_cine(const fs::path& path, const std::vector<int>& numbers, bool stamped,
                                int bits = 16) {
  test::CineRecording recording;
  recording.bits = bits;
  recording.real_bpp = bits;
  recording.fps = 2000;
  recording.first_image = 0;
  for (int n : numbers) {
    cv::Mat frame = translation_frame(n, 16);
    if (bits == 10)
      frame.convertTo(frame, CV_16U, 1023.0 / 65535.0);
    recording.frames.push_back(frame);
    if (stamped)
      recording.times.push_back(n / 2000.0);
  }
  test::write_cine(path, recording);
  return path;
}

}  // namespace

// A Phantom cine whose clock skipped a frame: frames 0, 1, 2, 4, 5 of a constant-velocity
// translation, each stamped with its true time. The pair (2, 4) moves twice as far in twice
// the time; with the stamps as the clock its velocity is the same as the others', where the
// frame rate alone would double it. The same run tracked (Lagrangian) takes the same clock.
TEST_CASE("correlate takes a cine's time stamps as the clock of its velocities",
          "[cli][dic][camera]") {
  const fs::path dir = scratch("cine_clock");
  const fs::path cine = write_translation_cine(dir / "skip.cine", {0, 1, 2, 4, 5}, true);
  const double velocity = kUx * 0.5e-3 * 2000;  // [m/s]: kUx px per 1/2000 s at 0.5 mm/px
  {
    const fs::path out = dir / "skip.h5";
    const auto r = run_grainflow("correlate --images " + q(cine) +
                                 " --facet 32 --step 16 --scale 0.5 -o " + q(out));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("from the time stamps of '" + cine.string() + "'"));
    CHECK_THAT(r.output, Catch::Contains("0.0005 to 0.001 s apart"));
    h5::File file = h5::open_grainflow_file(out, "dic");
    CHECK(h5::read_string_attribute(file.id(), "clock") == "time stamps");
    CHECK(dic::DicResultReader(out).clock() == "time stamps");
    const auto dt = h5::read_dataset<double>(file.id(), "/stages/dt");
    const auto time = h5::read_dataset<double>(file.id(), "/stages/time");
    REQUIRE(dt.size() == 4);
    // TIME64 counts 2^-32 s: the stamps' differences are exact to 1e-9 s.
    CHECK(dt.data[1] == Approx(0.5e-3).margin(1e-9));
    CHECK(dt.data[2] == Approx(1e-3).margin(1e-9));
    CHECK(dt.data[3] == Approx(0.5e-3).margin(1e-9));
    CHECK(time.data[2] == Approx(3.0 / 2000).margin(1e-9));  // midpoint of 2/2000 and 4/2000 s
    CHECK(time.data[3] == Approx(4.5 / 2000).margin(1e-9));
    for (std::size_t stage : {1u, 2u, 3u}) {
      INFO("pair " << stage);
      const auto [u, valid_u] = valid_mean(file, "/fields/u", stage);
      const auto [vx, valid] = valid_mean(file, "/fields/vx", stage);
      REQUIRE(valid >= 70);  // of 99
      // Displacement of the pair: 2 kUx over the skipped frame, else kUx, within the
      // 0.01 px bias bound of the PNG series above.
      const double frames = stage == 2 ? 2 : 1;
      CHECK(std::abs(u - frames * kUx) < 0.01);
      // Velocity = displacement / true dt: the same for every pair, within 0.01 px of
      // displacement over its dt (0.005 m/s of 0.3 m/s for the long pair, 0.01 for the others).
      CHECK(std::abs(vx - velocity) < 0.01 / frames * 0.5e-3 * 2000);
    }
  }
  {
    const fs::path out = dir / "skip_track.h5";
    const auto r = run_grainflow("correlate --mode lagrangian --images " + q(cine) +
                                 " --facet 32 --step 16 --scale 0.5 -o " + q(out));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    h5::File file = h5::open_grainflow_file(out, "dic");
    CHECK(h5::read_string_attribute(file.id(), "clock") == "time stamps");
    const auto dt = h5::read_dataset<double>(file.id(), "/stages/dt");
    const auto time = h5::read_dataset<double>(file.id(), "/stages/time");
    REQUIRE(dt.size() == 5);
    CHECK(dt.data[3] == Approx(1e-3).margin(1e-9));  // stage 3 is frame 4, after frame 2
    CHECK(time.data[3] == Approx(4.0 / 2000).margin(1e-9));
    CHECK(time.data[4] == Approx(5.0 / 2000).margin(1e-9));
    const auto [vx, valid] = valid_mean(file, "/fields/vx", 3);
    REQUIRE(valid >= 50);
    CHECK(std::abs(vx - velocity) < 0.01 / 2 * 0.5e-3 * 2000);  // 0.01 px over 2 frames
  }
  {
    // A frame rate given by the user is the clock it asks for: the pair over the gap then
    // takes its displacement as made in one frame, and the stamps that disagree are named.
    const fs::path out = dir / "skip_fps.h5";
    const auto r = run_grainflow("correlate --images " + q(cine) +
                                 " --facet 32 --step 16 --scale 0.5 --fps 2000 -o " + q(out));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("from the frame rate, 2000 fps"));
    CHECK_THAT(r.output, Catch::Contains("apart at frame 3"));
    h5::File file = h5::open_grainflow_file(out, "dic");
    CHECK(h5::read_string_attribute(file.id(), "clock") == "frame rate");
    CHECK(dic::DicResultReader(out).clock() == "frame rate");
    const auto dt = h5::read_dataset<double>(file.id(), "/stages/dt");
    CHECK(dt.data[2] == 1.0 / 2000);
    const auto [vx, valid] = valid_mean(file, "/fields/vx", 2);
    CHECK(std::abs(vx - 2 * velocity) < 0.01 * 0.5e-3 * 2000);
  }
}

// An even clock gives what the frame rate gave before: the same frames with and without a
// time block stamped 1/fps apart have the same dt, times and velocities, to the 2^-32 s
// resolution of a stamp (5e-7 of 1/2000 s).
TEST_CASE("a cine's even time stamps give the velocities of its frame rate", "[cli][dic][camera]") {
  const fs::path dir = scratch("cine_even");
  const std::vector<int> numbers = {0, 1, 2, 3};
  const fs::path stamped = write_translation_cine(dir / "stamped.cine", numbers, true);
  const fs::path plain = write_translation_cine(dir / "plain.cine", numbers, false);
  for (const fs::path& cine : {stamped, plain}) {
    const auto r =
        run_grainflow("correlate --images " + q(cine) + " --facet 32 --step 16 --scale 0.5 -o " +
                      q(fs::path(cine).replace_extension(".h5")));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  h5::File a = h5::open_grainflow_file(dir / "stamped.h5", "dic");
  h5::File b = h5::open_grainflow_file(dir / "plain.h5", "dic");
  CHECK(h5::read_string_attribute(a.id(), "clock") == "time stamps");
  CHECK(h5::read_string_attribute(b.id(), "clock") == "frame rate");
  const auto dt_a = h5::read_dataset<double>(a.id(), "/stages/dt");
  const auto dt_b = h5::read_dataset<double>(b.id(), "/stages/dt");
  const auto time_a = h5::read_dataset<double>(a.id(), "/stages/time");
  const auto time_b = h5::read_dataset<double>(b.id(), "/stages/time");
  REQUIRE(dt_a.size() == 3);
  REQUIRE(dt_b.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(dt_b.data[k] == 0.5e-3);
    CHECK(dt_a.data[k] == Approx(dt_b.data[k]).epsilon(1e-6));
    CHECK(time_a.data[k] == Approx(time_b.data[k]).margin(1e-9));
    const auto vx_a = h5::read_stack_entry<double>(a.id(), "/fields/vx", k);
    const auto vx_b = h5::read_stack_entry<double>(b.id(), "/fields/vx", k);
    REQUIRE(vx_a.size() == vx_b.size());
    double worst = 0;
    for (std::size_t i = 0; i < vx_a.size(); ++i) {
      if (std::isfinite(vx_b.data[i]) && vx_b.data[i] != 0)
        worst = std::max(worst, std::abs(vx_a.data[i] / vx_b.data[i] - 1));
    }
    CHECK(worst < 2e-6);
  }
}

// A packed 10-bit cine as correlate's input: Phantom's table turns the codes into 12-bit
// levels by a curve that is not linear, the same in both frames of a pair, so the speckle
// still gives the motion within the bias bound of the 16-bit series above.
TEST_CASE("correlate reads a packed 10-bit cine", "[cli][dic][camera]") {
  const fs::path dir = scratch("cine10");
  const fs::path cine = write_translation_cine(dir / "p10.cine", {0, 1, 2}, false, 10);
  const fs::path out = dir / "p10.h5";
  const auto r = run_grainflow("correlate --images " + q(cine) +
                               " --facet 32 --step 16 --scale 0.5 -o " + q(out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  h5::File file = h5::open_grainflow_file(out, "dic");
  for (std::size_t stage : {0u, 1u}) {
    INFO("pair " << stage);
    const auto [u, valid] = valid_mean(file, "/fields/u", stage);
    const auto [v, valid_v] = valid_mean(file, "/fields/v", stage);
    REQUIRE(valid >= 70);  // of 99
    CHECK(std::abs(u - kUx) < 0.01);
    CHECK(std::abs(v - kUy) < 0.01);
  }
}

TEST_CASE("correlate pairing schemes and a region of interest", "[cli][dic]") {
  const fs::path dir = scratch("pairs");
  write_series(dir, 5);
  const fs::path out = dir / "run.h5";
  auto r = run_grainflow("correlate -q --images " + q(dir / "f_*.png") +
                         " --pairs fixed --pairs.reference 1 --roi 20,20,150,120 --facet 40x24 "
                         "--step 12x8 --refine none -o " +
                         q(out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  {
    h5::File file = h5::open_grainflow_file(out, "dic");
    const auto a = h5::read_dataset<std::int64_t>(file.id(), "/stages/frame_a");
    const auto b = h5::read_dataset<std::int64_t>(file.id(), "/stages/frame_b");
    REQUIRE(a.data == std::vector<std::int64_t>{1, 1, 1, 1});
    REQUIRE(b.data == std::vector<std::int64_t>{0, 2, 3, 4});
    const auto x = h5::read_dataset<double>(file.id(), "/grid/x");
    CHECK(x.dims == std::vector<hsize_t>{(120 - 24) / 8 + 1, (150 - 40) / 12 + 1});
    CHECK(x.data[0] == Approx(20 + 19.5));
    // Fixed reference: the displacement grows with the frame distance, the velocity not.
    const auto u = h5::read_stack_entry<float>(file.id(), "/fields/u", 3);
    const auto status = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/status", 3);
    const auto vx = h5::read_stack_entry<float>(file.id(), "/fields/vx", 3);
    // Gaussian fit only: peak locking and a per-facet random error of a few hundredths.
    std::size_t valid = 0;
    double mean_u = 0, mean_vx = 0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      if (status.data[i] != 0)
        continue;
      ++valid;
      mean_u += u.data[i];
      mean_vx += vx.data[i];
      CHECK(u.data[i] == Approx(3 * kUx).margin(0.2));
    }
    REQUIRE(valid > u.size() / 2);
    CHECK(mean_u / static_cast<double>(valid) == Approx(3 * kUx).margin(0.02));
    CHECK(mean_vx / static_cast<double>(valid) ==
          Approx(kUx).margin(0.007));  // no --fps, --scale: px/frame
    // Pair (1, 0) looks back in time: displacement -u, dt < 0, the same velocity.
    CHECK(h5::read_dataset<double>(file.id(), "/stages/dt").data[0] == Approx(-1.0));
    const auto back = h5::read_stack_entry<float>(file.id(), "/fields/vx", 0);
    const auto back_status = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/status", 0);
    double back_vx = 0;
    std::size_t back_valid = 0;
    for (std::size_t i = 0; i < back.size(); ++i) {
      if (back_status.data[i] != 0)
        continue;
      back_vx += back.data[i];
      ++back_valid;
    }
    REQUIRE(back_valid > 0);
    CHECK(back_vx / static_cast<double>(back_valid) == Approx(kUx).margin(0.02));
  }  // closes the file before the next run replaces it

  r = run_grainflow("correlate -q --images " + q(dir / "f_%03d.png") +
                    " --pairs disjoint --refine none -o " + q(out));
  REQUIRE(r.exit_code == 0);
  h5::File again = h5::open_grainflow_file(out, "dic");
  CHECK(h5::read_dataset<std::int64_t>(again.id(), "/stages/frame_a").data ==
        std::vector<std::int64_t>{0, 2});
}

TEST_CASE("bad input: one clear message naming the file or key, non-zero exit", "[cli][dic]") {
  const fs::path dir = scratch("bad");
  write_series(dir, 4);
  const std::string images = " --images " + q(dir / "f_%03d.png");
  const fs::path out = dir / "run.h5";

  SECTION("fps <= 0") {
    auto r = run_grainflow("correlate" + images + " --fps 0 -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--fps 0: must be greater than 0"));
    CHECK_FALSE(fs::exists(out));
    std::ofstream(dir / "run.toml") << "[camera]\nfps = -25.0\n";
    r = run_grainflow("correlate" + images + " -c " + q(dir / "run.toml") + " -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("run.toml:2: camera.fps = -25.0: must be greater than 0"));
  }
  SECTION("bad noise level") {
    auto r = run_grainflow("correlate" + images + " --correlation.noise_level -1 -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("correlation.noise_level"));
    CHECK_THAT(r.output, Catch::Contains("must be at least 0"));
    std::ofstream(dir / "noise.toml") << "[correlation]\nnoise_level = nan\n";
    r = run_grainflow("correlate" + images + " -c " + q(dir / "noise.toml") + " -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("correlation.noise_level"));
    CHECK_THAT(r.output, Catch::Contains("must be a finite number"));
    CHECK_FALSE(fs::exists(out));
  }
  SECTION("unknown shape function") {
    auto r = run_grainflow("correlate" + images + " --shape-function third -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output,
               Catch::Contains("--shape-function third: must be one of: first, second, auto"));
    std::ofstream(dir / "shape.toml") << "[refine]\nshape_function = \"cubic\"\n";
    r = run_grainflow("correlate" + images + " -c " + q(dir / "shape.toml") + " -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("shape.toml:2: refine.shape_function"));
    CHECK_THAT(r.output, Catch::Contains("cubic"));
    CHECK_FALSE(fs::exists(out));
  }
  SECTION("zero step") {
    const auto r = run_grainflow("correlate" + images + " --step 0 -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--step 0: must be at least 1"));
  }
  SECTION("facet larger than the region") {
    auto r = run_grainflow("correlate" + images + " --facet 200x32 -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("facet.width"));
    CHECK_THAT(r.output, Catch::Contains("larger than the region of interest"));
    r = run_grainflow("correlate" + images + " --roi 0,0,100,20 -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("facet.height"));
  }
  SECTION("missing frame") {
    fs::remove(dir / "f_002.png");
    const auto r = run_grainflow("correlate" + images + " --input.end 3 -o " + q(out));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("f_002.png"));
    CHECK_THAT(r.output, Catch::Contains("no such file"));
    const auto none =
        run_grainflow("correlate --images " + q(dir / "g_%03d.png") + " -o " + q(out));
    CHECK(none.exit_code == 3);
    CHECK_THAT(none.output, Catch::Contains("g_000.png"));
  }
  SECTION("corrupt file: finished pairs stay in the result") {
    std::ofstream(dir / "f_002.png") << "not a PNG at all";
    const auto r = run_grainflow("correlate" + images + " -o " + q(out));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("f_002.png"));
    CHECK_THAT(r.output, Catch::Contains("cannot read"));
    h5::File file = h5::open_grainflow_file(out, "dic");
    CHECK(h5::read_dataset<double>(file.id(), "/stages/time").size() == 1);
    CHECK(h5::read_integer_attribute(file.id(), "complete") == 0);
  }
  SECTION("frames of different sizes") {
    cv::imwrite((dir / "f_003.png").string(), cv::Mat(100, 120, CV_8U, cv::Scalar(7)));
    const auto r = run_grainflow("correlate" + images + " -o " + q(out));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("f_003.png' is 120x100 px"));
    CHECK_THAT(r.output, Catch::Contains("192x160"));
  }
  SECTION("empty mask and mask of the wrong size") {
    const fs::path empty = dir / "empty_mask.png", small = dir / "small_mask.png";
    cv::imwrite(empty.string(), cv::Mat::zeros(160, 192, CV_8U));
    cv::imwrite(small.string(), cv::Mat(80, 96, CV_8U, cv::Scalar(255)));
    auto r = run_grainflow("correlate" + images + " --mask " + q(empty) + " -o " + q(out));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("empty_mask.png' is empty"));
    r = run_grainflow("correlate" + images + " --mask " + q(small) + " -o " + q(out));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("small_mask.png' is 96x80 px"));
    r = run_grainflow("correlate" + images + " --mask " + q(dir / "nowhere.png") + " -o " + q(out));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("nowhere.png"));
  }
  SECTION("bad shorthand and bad choice") {
    auto r = run_grainflow("correlate" + images + " --facet 32y -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--facet"));
    r = run_grainflow("correlate" + images + " --subpixel cubic -o " + q(out));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--subpixel cubic: must be one of"));
  }
}

TEST_CASE("a failed run leaves an earlier result intact", "[cli][dic]") {
  const fs::path dir = scratch("intact");
  write_series(dir, 3);
  const fs::path out = dir / "run.h5";
  REQUIRE(
      run_grainflow("correlate -q --images " + q(dir / "f_%03d.png") + " -o " + q(out)).exit_code ==
      0);
  const auto before = fs::file_size(out);
  const auto r =
      run_grainflow("correlate --images " + q(dir / "f_%03d.png") + " --fps -5 -o " + q(out));
  CHECK(r.exit_code == 2);
  CHECK(fs::file_size(out) == before);
  h5::File file = h5::open_grainflow_file(out, "dic");
  CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
}

TEST_CASE("the Lagrangian mode tracks facets, writes the deforming grid and plots it",
          "[cli][dic][lagrangian]") {
  const fs::path dir = scratch("lagrangian");
  write_series(dir, 12);
  const fs::path out = dir / "track.h5";
  auto r = run_grainflow("correlate --mode lagrangian --images " + q(dir / "f_%03d.png") +
                         " --facet 25 --step 12 --fps 200 --scale 0.5 --tracking.update_every 4 "
                         "--csv -o " +
                         q(out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("12 stages"));
  {
    h5::File file = h5::open_grainflow_file(out, "dic");
    CHECK(h5::read_string_attribute(file.id(), "mode") == "lagrangian");
    CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
    const auto updates = h5::read_dataset<std::int64_t>(file.id(), "/stages/reference_updates");
    REQUIRE(updates.size() == 12);
    CHECK(updates.data[4] > 0);  // every 4 stages: stages 4 and 8
    CHECK(updates.data[3] == 0);
    const auto status = h5::read_stack_entry<std::uint8_t>(file.id(), "/fields/status", 11);
    const auto u = h5::read_stack_entry<double>(file.id(), "/fields/u", 11);
    const auto v = h5::read_stack_entry<double>(file.id(), "/fields/v", 11);
    const auto x = h5::read_stack_entry<double>(file.id(), "/fields/x", 11);
    const auto x0 = h5::read_dataset<double>(file.id(), "/grid/x");
    const auto reference =
        h5::read_stack_entry<std::int32_t>(file.id(), "/fields/reference_stage", 11);
    std::size_t valid = 0;
    for (std::size_t i = 0; i < status.size(); ++i) {
      if (status.data[i] != 0)
        continue;
      ++valid;
      CHECK(u.data[i] == Approx(11 * kUx).margin(0.05));
      CHECK(v.data[i] == Approx(11 * kUy).margin(0.05));
      CHECK(x.data[i] == Approx(x0.data[i] + u.data[i]).margin(1e-6));
      CHECK(reference.data[i] == 8);
    }
    CHECK(valid >= 60);
  }
  std::ifstream xmf(dir / "track.xmf");
  const std::string xml((std::istreambuf_iterator<char>(xmf)), std::istreambuf_iterator<char>());
  CHECK_THAT(xml, Catch::Contains("track.h5:/xdmf/000011/xy"));
  // 12 stages: geometry, 2 vectors, 22 float fields (6 uncertainties), zncc,
  // reference_stage, status.
  CHECK(test::check_xdmf_file(dir / "track.xmf") == 12 * 28);
  CHECK(fs::exists(dir / "track_stage_0011.csv"));

  r = run_grainflow("plot " + q(out) + " --stage 11 --quantity E_xx -o " + q(dir / "e.png"));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(cv::imread((dir / "e.png").string()).cols > 192);

  // Seeding: the material entering from the left gets new facet generations, each its own
  // group, mesh in the XDMF, rows in the CSV, and drawn by plot.
  r = run_grainflow("correlate --mode lagrangian --images " + q(dir / "f_%03d.png") +
                    " --facet 17 --step 4 --fps 200 --scale 0.5 --tracking.seed true "
                    "--tracking.seed_every 3 --tracking.seed_gap 0.5 --tracking.seed_min_facets 2 "
                    "--csv -o " +
                    q(dir / "seeded.h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("facets seeded"));
  {
    h5::File file = h5::open_grainflow_file(dir / "seeded.h5", "dic");
    REQUIRE(h5::exists(file.id(), "/generations/1/fields/u"));
    const auto seeded = h5::read_dataset<std::int64_t>(file.id(), "/stages/seeded");
    // The generations still tracked at the last stage: displacement since the stage they
    // were seeded at. (Others seeded where material leaves the top edge are lost soon.)
    std::size_t valid = 0;
    for (int id = 1; h5::exists(file.id(), "/generations/" + std::to_string(id)); ++id) {
      const std::string group = "/generations/" + std::to_string(id);
      const h5::Handle g(H5Gopen2(file.id(), group.c_str(), H5P_DEFAULT));
      const std::int64_t first = h5::read_integer_attribute(g.get(), "first_stage");
      CHECK(h5::read_integer_attribute(g.get(), "seeded") == first);
      CHECK(seeded.data[static_cast<std::size_t>(first)] > 0);
      const auto status = h5::read_dataset<std::uint8_t>(file.id(), group + "/fields/status");
      const auto u = h5::read_dataset<double>(file.id(), group + "/fields/u");
      const std::size_t entries = status.dims[0], per = status.size() / entries;
      if (first + static_cast<std::int64_t>(entries) != 12)
        continue;
      for (std::size_t i = 0; i < per; ++i) {
        const std::size_t k = (entries - 1) * per + i;
        if (status.data[k] != 0)
          continue;
        ++valid;
        CHECK(u.data[k] == Approx(static_cast<double>(11 - first) * kUx).margin(0.05));
      }
    }
    CHECK(valid > 20);
  }
  std::ifstream seeded_xmf(dir / "seeded.xmf");
  const std::string seeded_xml((std::istreambuf_iterator<char>(seeded_xmf)),
                               std::istreambuf_iterator<char>());
  CHECK_THAT(seeded_xml, Catch::Contains("CollectionType=\"Spatial\""));
  CHECK_THAT(seeded_xml, Catch::Contains("seeded.h5:/generations/1/xdmf/000000/xy"));
  CHECK(test::check_xdmf_file(dir / "seeded.xmf") > 12 * 18);
  std::ifstream csv(dir / "seeded_stage_0011.csv");
  std::string header;
  std::getline(csv, header);
  CHECK_THAT(header, Catch::EndsWith("generation [-], sigma_u [px], sigma_v [px], "
                                     "sigma_vx [m/s], sigma_vy [m/s]"));
  r = run_grainflow("plot " + q(dir / "seeded.h5") + " --stage 11 -o " + q(dir / "s.png"));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  r = run_grainflow("info " + q(dir / "seeded.h5"));
  CHECK_THAT(r.output, Catch::Contains("seeded (/generations/1"));

  // The modes' own rules, each naming its key.
  r = run_grainflow("correlate --mode lagrangian --refine none --images " + q(dir / "f_%03d.png") +
                    " -o " + q(dir / "bad.h5"));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("refine.method"));
  CHECK_FALSE(fs::exists(dir / "bad.h5"));
  r = run_grainflow("plot " + q(dir / "out" / "none.h5") + " -o " + q(dir / "x.png"));
  CHECK(r.exit_code == 3);
}
