// `grainflow correlate` without a frame rate or a scale: one warning naming the keys that
// would set them, and results in px and frames whose units attributes say so (fields,
// grid, stages, viewer copies, CSV header); with one of the two the honest mixed unit;
// with both the run in m and s as before, its velocities the unscaled run's times
// scale * fps. `compare` refuses an unscaled result, naming the key.

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;
using namespace grainflow;
using test::run_grainflow;

namespace {

const fs::path& scratch() {
  static const fs::path dir = test::process_scratch("grainflow_correlate_units_test");
  return dir;
}

// Four frames of a pattern translating by (0.4, -0.2) px per frame, made once.
const fs::path& series() {
  static const fs::path pattern = [] {
    const fs::path p = scratch() / "img" / "f_%02d.png";
    const auto r = run_grainflow(
        "synth -q --motion translation --ux 0.4 --uy -0.2 --frames 4 --image.width 96 "
        "--image.height 96 -o '" +
        p.string() + "' --truth '" + (scratch() / "img" / "truth.h5").string() + "'");
    REQUIRE(r.exit_code == 0);
    return p;
  }();
  return pattern;
}

struct Run {
  test::ProgramResult program;
  fs::path file;
};

Run correlate(const std::string& name, const std::string& camera) {
  Run run;
  run.file = scratch() / (name + ".h5");
  // One wisdom file for every run: FFTW's measured plans differ from run to run at the
  // rounding level, and the scaled run is compared with the bare one value by value.
  run.program = run_grainflow("correlate -q --images '" + series().string() +
                              "' --facet 32 --step 16 --csv --run.fft_wisdom '" +
                              (scratch() / "plans.wisdom").string() + "' " + camera + " -o '" +
                              run.file.string() + "'");
  INFO(run.program.output);
  REQUIRE(run.program.exit_code == 0);
  return run;
}

void check_units(const fs::path& file, const std::string& length, const std::string& time) {
  const std::string velocity = length + "/" + time;
  const std::string rate = "1/" + time;
  h5::File f(file, h5::File::Mode::read);
  CHECK(h5::read_string_attribute(f.id(), "length_unit") == length);
  CHECK(h5::read_string_attribute(f.id(), "time_unit") == time);
  CHECK(h5::read_meta(f.id(), "/fields/vx").units == velocity);
  CHECK(h5::read_meta(f.id(), "/fields/vy").units == velocity);
  CHECK(h5::read_meta(f.id(), "/fields/exx").units == rate);
  CHECK(h5::read_meta(f.id(), "/fields/vorticity").units == rate);
  CHECK(h5::read_meta(f.id(), "/fields/u").units == "px");
  CHECK(h5::read_meta(f.id(), "/fields/sigma_u").units == "px");
  CHECK(h5::read_meta(f.id(), "/fields/sigma_vx").units == velocity);
  CHECK(h5::read_meta(f.id(), "/xdmf/000000/sigma_vy").units == velocity);
  CHECK(h5::read_meta(f.id(), "/grid/x").units == "px");
  CHECK(h5::read_meta(f.id(), "/grid/x_m").units == length);
  CHECK(h5::read_meta(f.id(), "/xdmf/xy").units == length);
  CHECK(h5::read_meta(f.id(), "/xdmf/000000/velocity").units == velocity);
  CHECK(h5::read_meta(f.id(), "/xdmf/000000/displacement").units == length);
  CHECK(h5::read_meta(f.id(), "/xdmf/000000/exx").units == rate);
  CHECK(h5::read_meta(f.id(), "/stages/time").units == time);
  CHECK(h5::read_meta(f.id(), "/stages/dt").units == time);
}

const char* const kBoth =
    "no frame rate (camera.fps, --fps) and no scale (camera.scale, --scale) given";

}  // namespace

TEST_CASE("a run without frame rate and scale says so and writes px/frame", "[units]") {
  const Run run = correlate("bare", "");
  CHECK(test::occurrences(run.program.output, "warning") == 1);
  CHECK(test::occurrences(run.program.output, kBoth) == 1);
  CHECK(run.program.output.find("velocities in px/frame") != std::string::npos);
  check_units(run.file, "px", "frame");

  // Times count frames: the first sliding pair's midpoint is half a frame, its dt one.
  {
    h5::File f(run.file, h5::File::Mode::read);
    const auto time = h5::read_dataset<double>(f.id(), "/stages/time");
    const auto dt = h5::read_dataset<double>(f.id(), "/stages/dt");
    REQUIRE(time.data.size() == 3);
    CHECK(time.data[0] == Approx(0.5));
    CHECK(dt.data[0] == Approx(1.0));
    // Velocities in px/frame are the displacement itself.
    const auto vx = h5::read_dataset<float>(f.id(), "/fields/vx");
    const auto u = h5::read_dataset<float>(f.id(), "/fields/u");
    REQUIRE(vx.data.size() == u.data.size());
    for (std::size_t i = 0; i < vx.data.size(); ++i)
      CHECK(vx.data[i] == Approx(u.data[i]).margin(1e-6));
  }
  const std::string csv = test::file_text(scratch() / "bare_pair_0000.csv");
  CHECK(csv.rfind("x [px], y [px], u [px], v [px], vx [px/frame], vy [px/frame]", 0) == 0);
  CHECK(test::file_text(scratch() / "bare.xmf").find("m/s") == std::string::npos);

  // The plot's colour bar takes the dataset's units.
  const auto plot = run_grainflow("plot '" + run.file.string() + "' --quantity vx -o '" +
                                  (scratch() / "bare.png").string() + "'");
  INFO(plot.output);
  CHECK(plot.exit_code == 0);
  CHECK(plot.output.find("px/frame") != std::string::npos);
  CHECK(plot.output.find("m/s") == std::string::npos);

  // compare needs m/s and names what is missing (before it opens the simulation).
  const auto compare = run_grainflow("compare --dic '" + run.file.string() + "' --sph '" +
                                     (scratch() / "no_such_sim.h5").string() + "' -o '" +
                                     (scratch() / "cmp.h5").string() + "'");
  CHECK(compare.exit_code != 0);
  CHECK(compare.output.find("correlated without a frame rate or a scale") != std::string::npos);
  CHECK(compare.output.find("camera.fps and camera.scale (--fps, --scale)") != std::string::npos);
  CHECK_FALSE(fs::exists(scratch() / "cmp.h5"));
}

TEST_CASE("a run with only one of frame rate and scale names the other", "[units]") {
  SECTION("scale given") {
    const Run run = correlate("scale_only", "--scale 0.5");
    CHECK(test::occurrences(run.program.output, "warning") == 1);
    CHECK(run.program.output.find("no frame rate (camera.fps, --fps) given") != std::string::npos);
    CHECK(run.program.output.find("camera.scale") == std::string::npos);
    check_units(run.file, "m", "frame");
    const auto compare = run_grainflow("compare --dic '" + run.file.string() + "' --sph '" +
                                       (scratch() / "no_such_sim.h5").string() + "' -o '" +
                                       (scratch() / "cmp1.h5").string() + "'");
    CHECK(compare.exit_code != 0);
    CHECK(compare.output.find("rerun correlate with camera.fps (--fps)") != std::string::npos);
  }
  SECTION("frame rate given") {
    const Run run = correlate("fps_only", "--fps 2000");
    CHECK(test::occurrences(run.program.output, "warning") == 1);
    CHECK(run.program.output.find("no scale (camera.scale, --scale) given") != std::string::npos);
    CHECK(run.program.output.find("camera.fps") == std::string::npos);
    check_units(run.file, "px", "s");
  }
  SECTION("a start time in seconds needs the frame rate") {
    const auto r = run_grainflow("correlate -q --images '" + series().string() +
                                 "' --facet 32 --step 16 --camera.start_time 0.5 -o '" +
                                 (scratch() / "start.h5").string() + "'");
    CHECK(r.exit_code != 0);
    CHECK(r.output.find("camera.start_time") != std::string::npos);
    CHECK(r.output.find("needs camera.fps") != std::string::npos);
  }
}

TEST_CASE("a scaled run is in m and s, its velocities scale * fps times px/frame", "[units]") {
  const Run bare = correlate("bare_ref", "");
  const Run scaled = correlate("scaled", "--fps 4000 --scale 0.1 --camera.origin 8,8");
  CHECK(scaled.program.output.find("warning") == std::string::npos);
  check_units(scaled.file, "m", "s");
  h5::File a(bare.file, h5::File::Mode::read), b(scaled.file, h5::File::Mode::read);
  CHECK(h5::read_real_attribute(b.id(), "fps") == 4000);
  CHECK(h5::read_real_attribute(b.id(), "scale") == Approx(1e-4));
  const auto vx0 = h5::read_dataset<float>(a.id(), "/fields/vx");
  const auto vx1 = h5::read_dataset<float>(b.id(), "/fields/vx");
  const auto vy0 = h5::read_dataset<float>(a.id(), "/fields/vy");
  const auto vy1 = h5::read_dataset<float>(b.id(), "/fields/vy");
  REQUIRE(vx0.data.size() == vx1.data.size());
  const double factor = 1e-4 * 4000;  // m/px * frames/s
  for (std::size_t i = 0; i < vx0.data.size(); ++i) {
    CHECK(vx1.data[i] == Approx(vx0.data[i] * factor).margin(1e-6));
    CHECK(vy1.data[i] == Approx(vy0.data[i] * factor).margin(1e-6));
  }
  // The motion, 0.4 px per frame to the right, is 0.16 m/s at the valid facets.
  const auto status = h5::read_dataset<std::uint8_t>(b.id(), "/fields/status");
  double sum = 0;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < vx1.data.size(); ++i) {
    if (status.data[i] == 0) {
      sum += vx1.data[i];
      ++valid;
    }
  }
  REQUIRE(valid > vx1.data.size() / 2);
  CHECK(sum / static_cast<double>(valid) == Approx(0.16).epsilon(0.02));
  const auto x = h5::read_dataset<double>(b.id(), "/grid/x");
  const auto x_m = h5::read_dataset<double>(b.id(), "/grid/x_m");
  CHECK(x_m.data[0] == Approx((x.data[0] - 8) * 1e-4));
  const auto time = h5::read_dataset<double>(b.id(), "/stages/time");
  CHECK(time.data[0] == Approx(0.5 / 4000));
  const std::string csv = test::file_text(scratch() / "scaled_pair_0000.csv");
  CHECK(csv.rfind("x [px], y [px], u [px], v [px], vx [m/s], vy [m/s]", 0) == 0);
}
