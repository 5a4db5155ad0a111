// The `grainflow` program as a user meets it: help, version, strict configuration with
// one clear message and a documented exit code, and the synth -> info round trip.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "run_program.h"

namespace fs = std::filesystem;
using grainflow::test::run_grainflow;

namespace {
fs::path scratch() {
  const fs::path dir =
      fs::temp_directory_path() / ("grainflow_cli_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}
void write_file(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}
}  // namespace

TEST_CASE("help and version", "[cli]") {
  const auto version = run_grainflow("--version");
  CHECK(version.exit_code == 0);
  CHECK_THAT(version.output, Catch::Contains("grainflow 0."));
  const auto help = run_grainflow("--help");
  CHECK(help.exit_code == 0);
  CHECK_THAT(help.output, Catch::Contains("synth"));
  CHECK_THAT(help.output, Catch::Contains("Exit codes"));
  const auto synth_help = run_grainflow("synth --help");
  CHECK(synth_help.exit_code == 0);
  CHECK_THAT(synth_help.output, Catch::Contains("--speckle.density"));
  CHECK_THAT(synth_help.output, Catch::Contains("(default 0.5)"));
  CHECK(run_grainflow("").exit_code == 2);  // a subcommand is required
}

TEST_CASE("bad configuration: one message naming file, line and key; exit code 2", "[cli]") {
  const fs::path dir = scratch();
  write_file(dir / "typo.toml", "[speckle]\ndensty = 0.4\n");
  auto r = run_grainflow("synth -c '" + (dir / "typo.toml").string() + "'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("typo.toml:2: unknown key 'speckle.densty' (did you mean "
                                       "'speckle.density'?)"));
  write_file(dir / "type.toml", "[image]\nwidth = \"wide\"\n");
  r = run_grainflow("synth -c '" + (dir / "type.toml").string() + "'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output,
             Catch::Contains("type.toml:2: image.width: expected an integer, got a string"));
  write_file(dir / "range.toml", "[camera]\nfps = -100.0\n");
  r = run_grainflow("synth -c '" + (dir / "range.toml").string() + "'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output,
             Catch::Contains("range.toml:2: camera.fps = -100.0: must be greater than 0"));
  r = run_grainflow("synth --camera.noise nan");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--camera.noise nan: must be a finite number"));
  r = run_grainflow("synth --image.bit_depth 12");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("image.bit_depth = 12: must be 8 or 16"));
  r = run_grainflow("synth --speckle.radius_min 5 --speckle.radius_max 3");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("speckle.radius_max"));
  r = run_grainflow("synth --motion affine --motion.dudx -0.6 -n 3");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("folds"));
  r = run_grainflow("synth -o 'out/frame_%d_%d.png'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("exactly one frame number"));
  r = run_grainflow("info");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("missing required key 'file'"));
}

TEST_CASE("--print-config writes every key and reads back as the same configuration", "[cli]") {
  const fs::path dir = scratch();
  const auto printed = run_grainflow("synth --ux 0.25 --print-config");
  REQUIRE(printed.exit_code == 0);
  CHECK_THAT(printed.output, Catch::Contains("ux = 0.25"));
  CHECK_THAT(printed.output, Catch::Contains("density = 0.5"));
  write_file(dir / "resolved.toml", printed.output);
  const auto again =
      run_grainflow("synth -c '" + (dir / "resolved.toml").string() + "' --print-config");
  REQUIRE(again.exit_code == 0);
  CHECK(again.output == printed.output);
}

TEST_CASE("synth writes images and a truth file that info describes", "[cli][integration]") {
  const fs::path dir = scratch() / "series";
  fs::remove_all(dir);
  const auto r = run_grainflow("synth -q --image.width 96 --image.height 64 -n 3 --ux 0.5 -o '" +
                               (dir / "f_%02d.tif").string() + "' --truth '" +
                               (dir / "truth.h5").string() + "' --image.bit_depth 16");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("wrote 3 images"));
  CHECK(fs::exists(dir / "f_02.tif"));
  CHECK(fs::exists(dir / "truth.xmf"));
  for (const auto& entry : fs::directory_iterator(dir)) {
    CHECK(entry.path().string().find(".part") == std::string::npos);  // no temporaries left
  }
  const auto info = run_grainflow("info '" + (dir / "truth.h5").string() + "' --show_config true");
  REQUIRE(info.exit_code == 0);
  CHECK_THAT(info.output, Catch::Contains("synth_truth (format 2)"));
  CHECK_THAT(info.output, Catch::Contains("/truth/u"));
  CHECK_THAT(info.output, Catch::Contains("float32 [3 x 64 x 96]"));
  CHECK_THAT(info.output, Catch::Contains("ux = 0.5"));
  // Without --truth the truth file goes beside the images, not into ./synth.
  const fs::path beside = scratch() / "beside";
  fs::remove_all(beside);
  const auto b = run_grainflow("synth -q --image.width 32 --image.height 32 -n 2 -o '" +
                               (beside / "f_%02d.png").string() + "'");
  REQUIRE(b.exit_code == 0);
  CHECK(fs::exists(beside / "truth.h5"));
  CHECK_THAT(b.output, Catch::Contains("wrote " + (beside / "truth.h5").string()));
  write_file(dir / "plain.h5", "not hdf5");
  const auto bad = run_grainflow("info '" + (dir / "plain.h5").string() + "'");
  CHECK(bad.exit_code == 3);
  CHECK_THAT(bad.output, Catch::Contains("plain.h5: not an HDF5 file"));
}
