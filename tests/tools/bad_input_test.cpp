// Malformed input through the program, every subcommand: truncated, corrupt, empty and
// mismatched images, masks that do not fit, configuration values of the wrong type or
// out of range, files of the wrong kind or of a newer format, outputs that cannot be
// written (a folder under a file, a full disk, a file-size limit).
//
// Each case is one row of a table: how its input is made, the argument line, the exit
// code the README documents and a piece of the one error message. Every case must end
// with that code (no signal, no hang), print exactly one "grainflow: error:" line that
// holds the expected text (which names the file, key or value), and leave no new file in
// its folder (no half-written output, no *.part* temporary). Adding a case is adding a
// row to the table in bad_input_cases().

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../dic/camera_file_writer.h"
#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;
namespace h5 = grainflow::h5;

namespace {

constexpr int kOk = 0, kUsage = 2, kInput = 3, kOutput = 4;
constexpr int kTimeoutSeconds = 60;  // per run; a run that takes this long hangs
constexpr int kParallelRuns = 3;

// The per-process scratch folder: other build trees may run this test at the same time.
const fs::path& scratch() {
  static const fs::path dir = grainflow::test::process_scratch("grainflow_bad_input_test");
  return dir;
}

fs::path valid_folder() {
  return scratch() / "ok";
}

// ---- Making inputs ---------------------------------------------------------------------

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 random(seed);
  std::string bytes(n, '\0');
  for (char& c : bytes)
    c = static_cast<char>(random() & 0xff);
  return bytes;
}

// The first half of a valid file.
void write_first_half(const fs::path& from, const fs::path& to) {
  const std::string bytes = read_bytes(from);
  write_bytes(to, bytes.substr(0, bytes.size() / 2));
}

// A blurred random speckle image, shifted right by `shift` px; 8 or 16 bit.
cv::Mat speckle(int width, int height, int shift, int depth = CV_8U) {
  cv::Mat noise(height, width + 8, CV_32F);
  cv::RNG random(1234);
  random.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 0, depth == CV_8U ? 255 : 65535, cv::NORM_MINMAX);
  cv::Mat out;
  noise(cv::Rect(8 - shift, 0, width, height)).convertTo(out, depth);
  return out;
}

void write_image(const fs::path& path, const cv::Mat& image) {
  REQUIRE(cv::imwrite(path.string(), image));
}

// A three-frame series f_00.png .. f_02.png of 64x64 px in `dir`.
void write_series(const fs::path& dir, const std::string& stem = "f", const char* ext = ".png",
                  int depth = CV_8U) {
  for (int n = 0; n < 3; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "%s_%02d%s", stem.c_str(), n, ext);
    write_image(dir / name, speckle(64, 64, n, depth));
  }
}

// `count` speckle frames of 64x64 px, 12-bit grey levels in 16-bit pixels (a camera's).
std::vector<cv::Mat> camera_frames(int count) {
  std::vector<cv::Mat> frames;
  for (int n = 0; n < count; ++n) {
    cv::Mat twelve;
    speckle(64, 64, n, CV_16U).convertTo(twelve, CV_16U, 4095.0 / 65535.0);
    frames.push_back(twelve);
  }
  return frames;
}

// The first bytes of a PNG that declares `side` x `side` px: enough for the header to be
// read, never decoded (the chunk checksums are not even right).
void write_png_header(const fs::path& path, std::uint32_t side) {
  std::string bytes("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (int i = 0; i < 2; ++i)
    for (int shift = 24; shift >= 0; shift -= 8)
      bytes += static_cast<char>((side >> shift) & 0xff);
  bytes += std::string("\x08\0\0\0\0\0\0\0\0", 9);
  write_bytes(path, bytes + std::string(4096, '\0'));
}

void set_format_version(const fs::path& path, std::int64_t version) {
  h5::File file(path, h5::File::Mode::read_write);
  h5::write_attribute(file.id(), "grainflow_format_version", version);
  file.close();
}

void copy_with_version(const fs::path& from, const fs::path& to, std::int64_t version) {
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  set_format_version(to, version);
}

void delete_object(const fs::path& path, const std::string& object) {
  h5::File file(path, h5::File::Mode::read_write);
  REQUIRE(H5Ldelete(file.id(), object.c_str(), H5P_DEFAULT) >= 0);
  file.close();
}

// An HDF5 file that is not a grainflow file: one dataset, no root attributes.
void write_plain_hdf5(const fs::path& path) {
  h5::File file(path, h5::File::Mode::create);
  const double values[3] = {1, 2, 3};
  h5::write_dataset(file.id(), "/values", values, {3}, {"-", "three numbers"});
  file.close();
}

// A tiny column collapse, every key in a file so that a case can override any one.
const char* kScenario = R"([scenario]
type = "column_collapse"
[particles]
spacing = 0.002
[material]
density = 1540.0
bulk_modulus = 15e6
shear_modulus = 7e6
friction_angle = 30.0
stiffness_scale = 0.01
[column]
width = 0.02
height = 0.02
floor_length = 0.06
[time]
end = 0.004
[output]
file = "sim.h5"
snapshot_interval = 0.002
)";

// The valid inputs the cases spoil or point at, made once: ok/f_%02d.png (64x64, 8 bit),
// ok/dic.h5 (their correlation at 1000 fps and 0.1 mm/px), ok/scenario.toml and ok/sim.h5 (its
// run).
void make_valid_inputs() {
  const fs::path ok = valid_folder();
  fs::create_directories(ok);
  write_series(ok);
  write_bytes(ok / "scenario.toml", kScenario);
  const std::string q = "'" + ok.string() + "/";
  auto r =
      grainflow::test::run_grainflow("correlate -q --images " + q +
                                     "f_%02d.png' --facet 16 --step 16 "
                                     "--correlation.search_margin 4 --fps 1000 --scale 0.1 -o " +
                                     q + "dic.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = grainflow::test::run_grainflow("simulate -q -c " + q + "scenario.toml' -o " + q + "sim.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
}

// ---- The table -------------------------------------------------------------------------

struct Case {
  std::string group;  // for the summary in docs/reliability.md
  std::string name;
  std::function<void(const fs::path& dir)> setup;  // makes the bad input in the case folder
  std::string arguments;                           // {d}: the case folder, {ok}: the valid inputs
  int exit_code = kUsage;
  std::string message;          // part of the error line ({d}, {ok} as above)
  std::string shell_setup;      // run before the program in the same shell ("ulimit -f 64;")
  bool needs_non_root = false;  // file permissions do not stop root
  bool needs_dev_full = false;
  // Not empty: a known defect in a file that is being changed elsewhere; the case runs
  // and is reported, but may fail (TEST_CASE tagged [!mayfail]) until that fix is in.
  std::string pending_fix;
};

std::string expand(std::string text, const fs::path& dir) {
  for (const auto& [key, value] :
       {std::pair<std::string, std::string>{"{d}", dir.string()}, {"{ok}", valid_folder()}}) {
    for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at))
      text.replace(at, key.size(), value);
  }
  return text;
}

std::vector<Case> bad_input_cases() {
  std::vector<Case> t;
  const auto add = [&t](std::string group, std::string name,
                        std::function<void(const fs::path&)> setup, std::string arguments,
                        int exit_code, std::string message) -> Case& {
    Case k;
    k.group = std::move(group);
    k.name = std::move(name);
    k.setup = std::move(setup);
    k.arguments = std::move(arguments);
    k.exit_code = exit_code;
    k.message = std::move(message);
    t.push_back(std::move(k));
    return t.back();
  };
  const auto none = [](const fs::path&) {};
  const auto file = [](const std::string& name, const std::string& text) {
    return [name, text](const fs::path& d) { write_bytes(d / name, text); };
  };
  const auto regular_file = file("file", "a regular file, not a folder\n");
  const std::string synth = "synth -q --image.width 64 --image.height 64 -n 3 ";
  const std::string synth_out = synth + "-o '{d}/f_%02d.png' --truth '{d}/truth.h5' ";
  const std::string correlate =
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 -o '{d}/run.h5' ";
  const std::string correlate_ok = correlate + "--images '{ok}/f_%02d.png' ";
  const std::string plot = "plot -q -o '{d}/p.png' ";
  const std::string render =
      "render -q -n 3 --fps 1000 --camera.width 32 --camera.height 32 -o '{d}/r_%02d.png' "
      "--truth '{d}/rt.h5' ";
  const std::string compare = "compare -q -o '{d}/c.h5' ";
  const std::string simulate = "simulate -q -c '{ok}/scenario.toml' ";
  const std::string simulate_out = simulate + "-o '{d}/sim.h5' ";

  // Images: truncated, corrupt, empty, not images, mixed size and depth.
  const std::string g = "images";
  add(
      g, "truncated PNG as the first frame",
      [](const fs::path& d) {
        write_series(d);
        write_first_half(d / "f_00.png", d / "f_00.png");
      },
      correlate + "--images '{d}/f_%02d.png'", kInput, "image '{d}/f_00.png': cannot read");
  add(
      g, "truncated PNG in the middle of the series",
      [](const fs::path& d) {
        write_series(d);
        write_first_half(d / "f_01.png", d / "f_01.png");
      },
      correlate + "--images '{d}/f_%02d.png'", kInput, "image '{d}/f_01.png': cannot read");
  add(
      g, "truncated 16-bit TIFF in a series",
      [](const fs::path& d) {
        write_series(d, "f", ".tif", CV_16U);
        write_first_half(d / "f_01.tif", d / "f_01.tif");
      },
      correlate + "--images '{d}/f_%02d.tif'", kInput, "image '{d}/f_01.tif': cannot read");
  // The pages before the cut still read: the series is shorter, here too short for a pair.
  add(
      g, "truncated multi-page TIFF",
      [](const fs::path& d) {
        std::vector<cv::Mat> pages{speckle(64, 64, 0), speckle(64, 64, 1)};
        REQUIRE(cv::imwritemulti((d / "whole.tif").string(), pages));
        write_first_half(d / "whole.tif", d / "stack.tif");
        fs::remove(d / "whole.tif");
      },
      correlate + "--images '{d}/stack.tif'", kUsage,
      "image series from '{d}/stack.tif page 0': no frame pair: the series has 1 frame(s)");
  add(
      g, "random bytes named .tif",
      [](const fs::path& d) {
        write_series(d, "f", ".tif");
        write_bytes(d / "f_00.tif", random_bytes(5000, 1));
      },
      correlate + "--images '{d}/f_%02d.tif'", kInput, "image '{d}/f_00.tif': cannot read");
  add(g, "random bytes named .avi", file("movie.avi", random_bytes(20000, 2)),
      correlate + "--images '{d}/movie.avi'", kInput, "video '{d}/movie.avi'");
  add(
      g, "empty PNG file",
      [](const fs::path& d) {
        write_series(d);
        write_bytes(d / "f_01.png", "");
      },
      correlate + "--images '{d}/f_%02d.png'", kInput, "image '{d}/f_01.png': cannot read");
  add(
      g, "text file named .png",
      [](const fs::path& d) {
        write_series(d);
        write_bytes(d / "f_00.png", "frame 0: not an image\n");
      },
      correlate + "--images '{d}/f_%02d.png'", kInput, "image '{d}/f_00.png': cannot read");
  add(
      g, "folder named like an image",
      [](const fs::path& d) { fs::create_directories(d / "frames.tif"); },
      correlate + "--images '{d}/frames.tif'", kInput, "'{d}/frames.tif'");
  add(
      g, "frames of mixed size",
      [](const fs::path& d) {
        write_series(d);
        write_image(d / "f_01.png", speckle(48, 64, 1));
      },
      correlate + "--images '{d}/f_%02d.png'", kInput,
      "image '{d}/f_01.png' is 48x64 px, the first frame '{d}/f_00.png' is 64x64 px");
  add(
      g, "frames of mixed bit depth",
      [](const fs::path& d) {
        write_series(d);
        write_image(d / "f_01.png", speckle(64, 64, 1, CV_16U));
      },
      correlate + "--images '{d}/f_%02d.png'", kInput,
      "image '{d}/f_01.png' is 16-bit, the first frame '{d}/f_00.png' is 8-bit");
  add(g, "pattern without its first file", none, correlate + "--images '{d}/none_%03d.png'", kInput,
      "'{d}/none_000.png'");
  add(g, "glob that matches nothing", none, correlate + "--images '{d}/*.png'", kInput,
      "image series '{d}/*.png': no file matches");
  add(
      g, "explicit last frame that is missing", [](const fs::path& d) { write_series(d); },
      correlate + "--images '{d}/f_%02d.png' --input.end 5", kInput,
      "image '{d}/f_03.png' of the series");

  // High-speed camera files: truncated, a header field missing, variants that are not read.
  const std::string cam = "camera files";
  add(
      cam, "truncated 12-bit .mraw",
      [](const fs::path& d) {
        grainflow::test::PhotronRecording r;
        r.frames = camera_frames(3);
        r.xml = true;
        r.cut_bytes = 1;
        grainflow::test::write_photron(d / "rec", r);
      },
      correlate + "--images '{d}/rec.cihx'", kInput,
      "Photron data '{d}/rec.mraw': 18431 bytes, fewer than the 3 frames of 6144 bytes that "
      "<frameInfo/totalFrame> in '{d}/rec.cihx' declares: truncated");
  add(
      cam, ".cih without its image width",
      [](const fs::path& d) {
        grainflow::test::PhotronRecording r;
        r.frames = camera_frames(3);
        r.omit = "Image Width";
        grainflow::test::write_photron(d / "rec", r);
      },
      correlate + "--images '{d}/rec.cih'", kInput,
      "Photron header '{d}/rec.cih': no field 'Image Width'");
  add(
      cam, ".mraw of 24-bit colour",
      [](const fs::path& d) {
        grainflow::test::PhotronRecording r;
        r.frames = camera_frames(3);
        r.bits = 24;
        r.colour_type = "Color";
        grainflow::test::write_photron(d / "rec", r);
      },
      correlate + "--images '{d}/rec.mraw'", kInput,
      "Photron header '{d}/rec.cih': 'Color Bit' is 24: unsupported bit depth");
  add(
      cam, "cine of an unknown biCompression",
      [](const fs::path& d) {
        grainflow::test::CineRecording r;
        r.frames = camera_frames(3);
        r.bi_compression = 512;
        grainflow::test::write_cine(d / "rec.cine", r);
      },
      correlate + "--images '{d}/rec.cine'", kInput,
      "Phantom cine '{d}/rec.cine': biCompression 512 is not read");
  add(
      cam, "cine whose time stamps stand still",
      [](const fs::path& d) {
        grainflow::test::CineRecording r;
        r.frames = camera_frames(3);
        r.times = {0.0, 0.0005, 0.0005};
        grainflow::test::write_cine(d / "rec.cine", r);
      },
      correlate + "--images '{d}/rec.cine'", kInput,
      "Phantom cine '{d}/rec.cine': the time stamp of frame 2 (0.0005 s) is not after that of "
      "frame 1 (0.0005 s)");
  add(
      cam, "cine cut inside its second frame",
      [](const fs::path& d) {
        grainflow::test::CineRecording r;
        r.frames = camera_frames(2);
        r.cut_bytes = 10;
        grainflow::test::write_cine(d / "rec.cine", r);
      },
      correlate + "--images '{d}/rec.cine'", kInput,
      "'{d}/rec.cine' frame 1: truncated (8182 of 8192 bytes)");

  // Masks.
  const std::string m = "masks";
  add(
      m, "mask of the wrong size",
      [](const fs::path& d) { write_image(d / "mask.png", cv::Mat(48, 64, CV_8U, 255)); },
      correlate_ok + "--mask '{d}/mask.png'", kInput,
      "mask '{d}/mask.png' is 64x48 px, the images are 64x64 px");
  add(m, "mask that is not an image", file("mask.png", "not a mask\n"),
      correlate_ok + "--mask '{d}/mask.png'", kInput, "mask '{d}/mask.png'");
  add(m, "mask that is missing", none, correlate_ok + "--mask '{d}/mask.png'", kInput,
      "mask '{d}/mask.png': no such file");
  add(
      m, "mask without material",
      [](const fs::path& d) { write_image(d / "mask.png", cv::Mat(64, 64, CV_8U, 0.0)); },
      correlate_ok + "--mask '{d}/mask.png'", kInput, "mask '{d}/mask.png' is empty");

  // Configuration: wrong type, negative, zero, NaN, huge, unknown keys, bad files.
  const std::string c = "configuration";
  add(c, "unknown key in a file", file("run.toml", "[speckle]\ndensty = 0.4\n"),
      synth_out + "-c '{d}/run.toml'", kUsage,
      "run.toml:2: unknown key 'speckle.densty' (did you mean 'speckle.density'?)");
  add(c, "unknown option on the command line", none, synth_out + "--image.widht 64", kUsage,
      "--image.widht");
  add(c, "string for an integer in a file", file("run.toml", "[image]\nwidth = \"wide\"\n"),
      synth_out + "-c '{d}/run.toml'", kUsage,
      "run.toml:2: image.width: expected an integer, got a string");
  add(c, "fraction for an integer in a file", file("run.toml", "[facet]\nwidth = 3.5\n"),
      correlate_ok + "-c '{d}/run.toml'", kUsage, "run.toml:2: facet.width");
  add(c, "word for a number on the command line", none, synth_out + "--camera.noise yes", kUsage,
      "--camera.noise yes: expected a number");
  add(c, "negative frame rate", none, synth_out + "--camera.fps -5", kUsage,
      "--camera.fps -5: must be greater than 0");
  add(c, "zero image width", none, "synth -q -n 3 --image.width 0", kUsage,
      "--image.width 0: must be between 8 and 16384");
  add(c, "NaN density", none, synth_out + "--speckle.density nan", kUsage,
      "--speckle.density nan: must be a finite number");
  add(c, "infinite length", none, simulate_out + "--column.floor_length inf", kUsage,
      "--column.floor_length inf: must be a finite number");
  add(c, "huge image width", none, "synth -q -n 3 --image.width 100000", kUsage,
      "--image.width 100000: must be between");
  add(c, "integer beyond 64 bits", none, "synth -q --image.frames 99999999999999999999", kUsage,
      "99999999999999999999: expected an integer");
  add(c, "integer beyond 32 bits (would wrap)", none, correlate_ok + "--input.stride 4294967297",
      kUsage, "--input.stride 4294967297: must be at most 2147483647");
  add(c, "search margin larger than the images", none,
      "correlate -q --images '{ok}/f_%02d.png' -o '{d}/run.h5' --facet 16 "
      "--correlation.search_margin 1000000",
      kUsage, "correlation.search_margin = 1000000");
  add(c, "facet larger than the images", none,
      "correlate -q --images '{ok}/f_%02d.png' -o '{d}/run.h5' --facet 100", kUsage,
      "facet.width = 100: larger than the region of interest");
  add(c, "region of interest outside the images", none, correlate_ok + "--roi 32,32,64,64", kUsage,
      "roi.rect");
  add(c, "even integration matrix", none, correlate_ok + "--smoothing.integration_k 4", kUsage,
      "smoothing.integration_k = 4: must be odd");
  add(c, "image pattern without a frame number", none,
      synth + "-o '{d}/frame.png' --truth '{d}/t.h5'", kUsage,
      "cannot tell the image output format of '{d}/frame.png'");
  add(c, "bit depth that is neither 8 nor 16", none, render + "'{ok}/sim.h5' --camera.bit_depth 12",
      kUsage, "camera.bit_depth = 12: must be 8 or 16");
  add(c, "stage that does not exist", none, plot + "'{ok}/dic.h5' --stage 99", kUsage,
      "plot.stage = 99: stage 99 does not exist");
  add(c, "unknown scenario type", none, simulate_out + "--scenario.type avalanche", kUsage,
      "scenario.type");
  add(c, "spacing that makes billions of particles", none,
      simulate_out + "--particles.spacing 1e-7", kUsage,
      "particles.spacing = 1e-07: would fill column.width");
  add(c, "floor of a hundred kilometres", none, simulate_out + "--column.floor_length 1e5", kUsage,
      "the wall 'back wall and floor' spans 100000 x");
  add(c, "option given twice", none, simulate_out + "--time.end 1 --time.end 2", kUsage,
      "--time.end");
  add(c, "invalid TOML", file("run.toml", "[image]\nwidth = \"64\n"),
      synth_out + "-c '{d}/run.toml'", kUsage, "run.toml:2: invalid TOML");
  add(c, "configuration file that is missing", none, synth_out + "-c '{d}/run.toml'", kUsage,
      "--config: File does not exist: {d}/run.toml");
  add(c, "unknown key in a scenario file",
      file("scenario.toml", std::string(kScenario) + "[walls]\nfriction_coefficient = 1\n"),
      "simulate -q -c '{d}/scenario.toml' -o '{d}/sim.h5'", kUsage,
      "unknown key 'walls.friction_coefficient'");

  // Result files: not HDF5, truncated, of another kind, of a newer format, incomplete.
  const std::string f = "result files";
  add(f, "empty file", file("empty.h5", ""), "info '{d}/empty.h5'", kInput,
      "{d}/empty.h5: not an HDF5 file");
  add(f, "missing file", none, "info '{d}/none.h5'", kInput, "{d}/none.h5: file not found");
  add(
      f, "folder instead of a file",
      [](const fs::path& d) { fs::create_directories(d / "run.h5"); }, "info '{d}/run.h5'", kInput,
      "{d}/run.h5: not an HDF5 file");
  add(f, "text file as a result", file("run.h5", "x, y, u, v\n"), plot + "'{d}/run.h5'", kInput,
      "{d}/run.h5: not an HDF5 file");
  add(
      f, "truncated DIC result",
      [](const fs::path& d) { write_first_half(valid_folder() / "dic.h5", d / "run.h5"); },
      plot + "'{d}/run.h5'", kInput, "'{d}/run.h5' (truncated file");
  add(
      f, "truncated simulation",
      [](const fs::path& d) { write_first_half(valid_folder() / "sim.h5", d / "sim.h5"); },
      render + "'{d}/sim.h5'", kInput, "'{d}/sim.h5' (truncated file");
  add(
      f, "HDF5 file that is not a grainflow file",
      [](const fs::path& d) { write_plain_hdf5(d / "plain.h5"); }, "info '{d}/plain.h5'", kInput,
      "{d}/plain.h5: not a grainflow file");
  add(
      f, "kind attribute that is not a string",
      [](const fs::path& d) {
        h5::File out(d / "odd.h5", h5::File::Mode::create);
        h5::write_attribute(out.id(), "grainflow_kind", std::int64_t{7});
        out.close();
      },
      "info '{d}/odd.h5'", kInput, "{d}/odd.h5: attribute 'grainflow_kind' is not a string");
  add(f, "DIC quantity of a simulation", none, plot + "'{ok}/sim.h5' --quantity exy", kUsage,
      "plot.quantity: 'exy' is no quantity of an SPH snapshot (known: speed, vx");
  add(f, "DIC result where a simulation is expected", none, render + "'{ok}/dic.h5'", kInput,
      "{ok}/dic.h5: is a 'dic' file, expected a 'sph' file");
  add(f, "DIC result and simulation swapped", none,
      compare + "--dic '{ok}/sim.h5' --sph '{ok}/dic.h5'", kInput,
      "{ok}/sim.h5: is a 'sph' file, expected a 'dic' file");
  add(f, "DIC result as a restart file", none, simulate_out + "--restart.file '{ok}/dic.h5'",
      kInput, "{ok}/dic.h5: is a 'dic' file, expected a 'sph' file");
  add(
      f, "DIC result of a newer format",
      [](const fs::path& d) { copy_with_version(valid_folder() / "dic.h5", d / "v.h5", 99); },
      plot + "'{d}/v.h5'", kInput, "{d}/v.h5: format version 99 of a 'dic' file; this grainflow");
  add(
      f, "DIC result of format version 0",
      [](const fs::path& d) { copy_with_version(valid_folder() / "dic.h5", d / "v.h5", 0); },
      compare + "--dic '{d}/v.h5' --sph '{ok}/sim.h5'", kInput,
      "{d}/v.h5: format version 0 of a 'dic' file");
  add(
      f, "simulation of a newer format",
      [](const fs::path& d) { copy_with_version(valid_folder() / "sim.h5", d / "v.h5", 3); },
      render + "'{d}/v.h5'", kInput, "{d}/v.h5: format version 3 of a 'sph' file");
  add(
      f, "restart file of a newer format",
      [](const fs::path& d) { copy_with_version(valid_folder() / "sim.h5", d / "v.h5", 3); },
      simulate_out + "--restart.file '{d}/v.h5'", kInput,
      "{d}/v.h5: format version 3 of a 'sph' file");
  add(
      f, "DIC result without its stage times",
      [](const fs::path& d) {
        fs::copy_file(valid_folder() / "dic.h5", d / "run.h5");
        delete_object(d / "run.h5", "/stages/time");
      },
      plot + "'{d}/run.h5'", kInput, "{d}/run.h5:/stages/time: no such dataset");
  add(f, "restart file that is not HDF5", file("restart.h5", "not a snapshot\n"),
      simulate_out + "--restart.file '{d}/restart.h5'", kInput, "{d}/restart.h5: not an HDF5 file");
  add(f, "DIC and simulation that do not overlap", none,
      compare + "--dic '{ok}/dic.h5' --sph '{ok}/sim.h5' --align.origin 5000,5000", kInput,
      "no spatial overlap");

#ifdef GRAINFLOW_CALIBRATE
  // Calibrations whose parameters, stages or alignment do not fit the scenario and the
  // measurement: code 2 naming the key, or 3 naming the measurement and align.*.
  const std::string k = "calibration";
  const auto calibration = [](const std::string& parameter, const std::string& extra) {
    return [parameter, extra](const fs::path& d) {
      write_bytes(d / "cal.toml",
                  "[scenario]\nfile = \"" + (valid_folder() / "scenario.toml").string() +
                      "\"\n[measurement]\nfile = \"" + (valid_folder() / "dic.h5").string() +
                      "\"\n" + extra + "[[parameters]]\n" + parameter + "\n");
    };
  };
  const std::string calibrate = "calibrate -q -c '{d}/cal.toml' -o '{d}/cal.h5' ";
  const std::string good =
      "key = \"material.friction_angle\"\nlower = 20.0\nupper = 40.0\nstart = 30.0";
  add(k, "calibration parameter that is not a scenario key",
      calibration("key = \"material.fricton_angle\"\nlower = 20.0\nupper = 40.0\nstart = 30.0", ""),
      calibrate, kUsage,
      "parameters[1].key = 'material.fricton_angle': not a key of the scenario (did you mean "
      "'material.friction_angle'?)");
  add(k, "calibration start outside its bounds",
      calibration("key = \"material.friction_angle\"\nlower = 20.0\nupper = 40.0\nstart = 50.0",
                  ""),
      calibrate, kUsage,
      "parameters[1].start = 50.0: outside the bounds [20, 40] of material.friction_angle");
  add(k, "calibration bounds beyond the key's range",
      calibration("key = \"walls.friction\"\nlower = -0.5\nupper = 0.8\nstart = 0.3", ""),
      calibrate, kUsage, "(walls.friction): lower bound -0.5 is below the key's range (>= 0)");
  add(k, "calibration stage the measurement does not have",
      calibration(good, "[objective]\nstages = [0, 99]\n"), calibrate, kUsage,
      "objective.stages: stage 99: {ok}/dic.h5 has");
  add(k, "calibration stage outside the simulated time", calibration(good, ""),
      calibrate + "--align.time_offset 1", kInput,
      "outside the scenario's [0, 0.004] s (time.end)");
  add(k, "calibration measurement that does not overlap the simulation", calibration(good, ""),
      calibrate + "--align.origin 5000,5000", kInput, "no spatial overlap");
#endif

  // Other tools' files (vector CSV/Tecplot, particle CSV, VTK series): what they lack or
  // what the command line must say about them, named.
  const std::string x = "other tools' files";
  add(x, "vector CSV without a velocity column",
      file("piv.csv", "x [mm], y [mm], zncc [-]\n1, 2, 0.9\n3, 2, 0.8\n"),
      compare + "--dic '{d}/piv.csv' --dic.y_axis up --dic.times 0.001 --sph '{ok}/sim.h5'", kInput,
      "{d}/piv.csv: no velocity columns (vx, vy) or displacement columns (u, v)");
  add(x, "vector CSV without its y direction",
      file("piv.csv", "x [mm], y [mm], vx [m/s], vy [m/s]\n1, 2, 0, 0\n3, 2, 0, 0\n"),
      compare + "--dic '{d}/piv.csv' --dic.times 0.001 --sph '{ok}/sim.h5'", kUsage,
      "{d}/piv.csv: declare the direction of the file's y axis (--dic.y_axis up|down)");
  add(x, "Tecplot field with no unit for its vectors",
      file("B0001.dat",
           "VARIABLES = \"x\", \"y\", \"Vx\", \"Vy\"\nZONE I=2, J=1, F=POINT\n"
           "1 2 0 0\n3 2 0 0\n"),
      compare +
          "--dic '{d}/B0001.dat' --dic.units mm --dic.y_axis up --dic.times 0.001 "
          "--sph '{ok}/sim.h5'",
      kUsage, "{d}/B0001.dat: the header gives no unit for vx, vy: give --dic.vector_units");
  add(x, "Tecplot zone larger than its data",
      file("B0001.dat", "VARIABLES = \"x\" \"y\" \"u\" \"v\"\nZONE I=3, J=2\n1 2 0 0\n3 2 0 0\n"),
      compare + "--dic '{d}/B0001.dat' --dic.y_axis up --dic.times 0.001 --sph '{ok}/sim.h5'",
      kInput, "{d}/B0001.dat: the zone declares 6 points, the data hold 2");
  add(x, "particle CSV without a velocity column", file("p.csv", "x,y,id\n0,0,1\n0.001,0,2\n"),
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p.csv' --sph.times 0 --sph.spacing 0.001", kInput,
      "{d}/p.csv: no velocity column 'vx'");
  add(x, "particle CSV series without times", file("p_0.csv", "x,y,vx,vy\n0,0,1,0\n"),
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p_%d.csv' --sph.spacing 0.001", kUsage,
      "{d}/p_0.csv: no time column; give the snapshot times (--sph.times");
  add(x, ".pvd naming a missing file",
      file("run.pvd",
           "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
           "<Collection>\n<DataSet timestep=\"0\" file=\"gone.vtp\"/>\n"
           "</Collection>\n</VTKFile>\n"),
      compare + "--dic '{ok}/dic.h5' --sph '{d}/run.pvd' --sph.spacing 0.001", kInput,
      "{d}/run.pvd: names '{d}/gone.vtp', which does not exist");
  add(x, "VTK file whose points array is cut short",
      file("p.vtp",
           "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\"><PolyData>"
           "<Piece NumberOfPoints=\"2\"><Points><DataArray type=\"Float64\" "
           "NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0</DataArray></Points>"
           "<PointData><DataArray type=\"Float64\" Name=\"Vel\" "
           "NumberOfComponents=\"3\" format=\"ascii\">0 0 0 0 0 0</DataArray>"
           "</PointData></Piece></PolyData></VTKFile>\n"),
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p.vtp' --sph.times 0 --sph.spacing 0.001", kInput,
      "{d}/p.vtp: DataArray 'Points': holds 5 values, the piece's 2 points need 6");
  add(
      x, "VTK appended block whose header claims 2^64 bytes",
      [](const fs::path& d) {
        write_bytes(d / "p.vtp",
                    "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" "
                    "header_type=\"UInt64\"><PolyData><Piece NumberOfPoints=\"1\"><Points>"
                    "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" "
                    "offset=\"0\"/></Points></Piece></PolyData><AppendedData encoding=\"raw\">_" +
                        std::string(8, '\xff') + "</AppendedData></VTKFile>\n");
      },
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p.vtp' --sph.times 0 --sph.spacing 0.001", kInput,
      "{d}/p.vtp: DataArray 'Points': a block header of 18446744073709551615 bytes");
  add(
      x, "particle file series with a snapshot missing",
      [](const fs::path& d) {
        for (int n : {0, 1, 3})
          write_bytes(d / ("p_" + std::to_string(n) + ".csv"), "x,y,vx,vy\n0,0,1,0\n");
      },
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p_%d.csv' --sph.times 0,1,2 --sph.spacing 0.001",
      kInput,
      "file '{d}/p_2.csv' of the series '{d}/p_%d.csv': no such file, though the series goes on "
      "to '{d}/p_3.csv'");
#ifdef GRAINFLOW_HAVE_MATIO
  add(x, "MAT file that is not one", file("piv.mat", "MATLAB 5.0 MAT-file, but cut\n"),
      compare + "--dic '{d}/piv.mat' --dic.y_axis down --dic.times 0 --sph '{ok}/sim.h5'", kInput,
      "{d}/piv.mat: not a MAT file libmatio can read");
#else
  add(x, "MAT file without libmatio", file("piv.mat", "MATLAB 5.0 MAT-file, but cut\n"),
      compare + "--dic '{d}/piv.mat' --dic.y_axis down --dic.times 0 --sph '{ok}/sim.h5'", kUsage,
      "{d}/piv.mat: this grainflow was built without libmatio");
#endif
  add(x, "particle file pattern with a string conversion", none,
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p_%s.csv' --sph.times 0 --sph.spacing 0.001",
      kUsage, "file pattern '{d}/p_%s.csv': needs exactly one integer conversion like %04d");
  add(x, "3-D particle snapshot without a section",
      file("p.csv", "x,y,z,vx,vy,vz,volume\n0,0,0,1,0,0,1e-9\n0,0,0.01,1,0,0,1e-9\n"),
      compare + "--dic '{ok}/dic.h5' --sph '{d}/p.csv' --sph.times 0 --sph.spacing 0.001", kInput,
      "{d}/p.csv: a 3-D snapshot (z from 0 to 0.01 m); compare it on a section: --sph.section z=");
  add(x, "external keys with grainflow's own file", none,
      compare + "--dic '{ok}/dic.h5' --sph '{ok}/sim.h5' --sph.spacing 0.001", kUsage,
      "describes another tool's files; {ok}/sim.h5 is grainflow's own");

  // Outputs that cannot be written.
  const std::string o = "outputs";
  add(o, "image series under a regular file", regular_file,
      synth + "-o '{d}/file/f_%02d.png' --truth '{d}/truth.h5'", kOutput,
      "cannot write '{d}/file/f_00.png': '{d}/file' is not a folder");
  add(o, "truth file under a regular file", regular_file,
      synth + "-o '{d}/f_%02d.png' --truth '{d}/file/truth.h5'", kOutput,
      "cannot write '{d}/file/truth.h5': '{d}/file' is not a folder");
  add(
      o, "truth file that is a folder",
      [](const fs::path& d) { fs::create_directories(d / "truth.h5"); }, synth_out, kOutput,
      "cannot write '{d}/truth.h5': it is a folder");
  add(
      o, "read-only folder",
      [](const fs::path& d) {
        fs::create_directories(d / "locked");
        fs::permissions(d / "locked", fs::perms(0500));
      },
      synth + "-o '{d}/locked/f_%02d.png' --truth '{d}/locked/truth.h5'", kOutput,
      "folder '{d}/locked' is not writable")
      .needs_non_root = true;
  add(o, "truth file on a full disk", none, synth + "-o '{d}/f_%02d.png' --truth /dev/full",
      kOutput, "'/dev/full' (file write failed: No space left on device)")
      .needs_dev_full = true;
  add(o, "truth file past the file-size limit", none, synth_out, kOutput,
      "cannot write to '{d}/truth.h5' (file write failed: File too large)")
      .shell_setup = "ulimit -f 16; ";
  // cv::VideoWriter says nothing when a write fails: the video is read back.
  add(o, "video past the file-size limit", none,
      "synth -q --image.width 256 --image.height 256 -n 30 -o '{d}/v.avi' --truth /dev/null",
      kOutput, "cannot write video '{d}/v.avi': it holds")
      .shell_setup = "ulimit -f 64; ";
  add(o, "DIC result under a regular file", regular_file,
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{ok}/f_%02d.png' -o '{d}/file/run.h5'",
      kOutput, "'{d}/file'");
  add(o, "Lagrangian result under a regular file", regular_file,
      "correlate -q --mode lagrangian --facet 16 --step 16 --correlation.search_margin 4 "
      "--images '{ok}/f_%02d.png' -o '{d}/file/track.h5'",
      kOutput, "'{d}/file'");
  add(o, "Lagrangian result past the file-size limit", none,
      "correlate -q --mode lagrangian --facet 16 --step 16 --correlation.search_margin 4 "
      "--images '{ok}/f_%02d.png' -o '{d}/track.h5'",
      kOutput, "'{d}/track.h5' (file write failed: File too large)")
      .shell_setup = "ulimit -f 8; ";
  add(
      o, "DIC result that is a folder",
      [](const fs::path& d) { fs::create_directories(d / "run.h5"); }, correlate_ok, kOutput,
      "cannot create HDF5 file '{d}/run.h5'");
  add(o, "DIC result on a full disk", none,
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{ok}/f_%02d.png' -o /dev/full",
      kOutput, "'/dev/full' (file write failed: No space left on device)")
      .needs_dev_full = true;
  add(o, "DIC result past the file-size limit", none, correlate_ok, kOutput,
      "'{d}/run.h5' (file write failed: File too large)")
      .shell_setup = "ulimit -f 8; ";
  add(o, "picture under a regular file", regular_file, "plot -q '{ok}/dic.h5' -o '{d}/file/p.png'",
      kOutput, "cannot write '{d}/file/p.png': '{d}/file' is not a folder");
  add(o, "rendered frames under a regular file", regular_file,
      "render -q '{ok}/sim.h5' -n 3 --fps 1000 --camera.width 32 --camera.height 32 -o "
      "'{d}/file/r_%02d.png' --truth '{d}/rt.h5'",
      kOutput, "cannot write '{d}/file/r_00.png'");
  add(o, "comparison under a regular file", regular_file,
      "compare -q --dic '{ok}/dic.h5' --sph '{ok}/sim.h5' -o '{d}/file/c.h5'", kOutput,
      "cannot write '{d}/file/c.h5'");
  add(o, "maps folder under a regular file", regular_file,
      compare + "--dic '{ok}/dic.h5' --sph '{ok}/sim.h5' --maps '{d}/file/maps'", kOutput,
      "cannot create folder '{d}/file/maps'");
  add(o, "simulation under a regular file", regular_file, simulate + "-o '{d}/file/sim.h5'",
      kOutput, "cannot write '{d}/file/sim.h5': '{d}/file' is not a folder");
  add(o, "simulation on a full disk", none, simulate + "-o /dev/full", kOutput,
      "'/dev/full' (file write failed: No space left on device)")
      .needs_dev_full = true;
  add(o, "time series under a regular file", regular_file,
      simulate_out + "--output.series '{d}/file/sim.csv'", kOutput, "{d}/file");
  add(o, "time series on a full disk", none, simulate_out + "--output.series /dev/full", kOutput,
      "cannot write the time series '/dev/full' (No space left on device)")
      .needs_dev_full = true;

  // An output that is an input, reached by name, a symlink, `..` or a hard link: code 2
  // naming both, and the input untouched (no new file; the input's bytes are compared by
  // the test below).
  const std::string cc = "clashes";
  const auto series = [](const fs::path& d) { write_series(d); };
  add(cc, "DIC result that is a frame of its series", series,
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{d}/f_%02d.png' -o '{d}/f_01.png'",
      kUsage,
      "output.file '{d}/f_01.png' and the input frame of input.images '{d}/f_01.png' are the "
      "same file");
  add(
      cc, "DIC result that is a symlink to a frame",
      [](const fs::path& d) {
        write_series(d);
        fs::create_symlink(d / "f_00.png", d / "link.h5");
      },
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{d}/f_%02d.png' -o '{d}/link.h5'",
      kUsage, "output.file '{d}/link.h5' and the input frame of input.images '{d}/f_00.png'");
  add(
      cc, "DIC result that is a hard link to a frame",
      [](const fs::path& d) {
        write_series(d);
        fs::create_hard_link(d / "f_02.png", d / "hard.h5");
      },
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{d}/f_%02d.png' -o '{d}/hard.h5'",
      kUsage, "output.file '{d}/hard.h5' and the input frame of input.images '{d}/f_02.png'");
  add(cc, "DIC result that is a frame through '..'", series,
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{d}/f_%02d.png' -o '{d}/no/../f_02.png'",
      kUsage, "and the input frame of input.images '{d}/f_02.png' are the same file");
  add(
      cc, "DIC result that is the mask",
      [](const fs::path& d) {
        write_image(d / "mask.png", cv::Mat(64, 64, CV_8U, cv::Scalar(255)));
      },
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images "
      "'{ok}/f_%02d.png' --mask '{d}/mask.png' -o '{d}/mask.png'",
      kUsage, "and the input input.mask '{d}/mask.png'");
  add(
      cc, "simulation that is its configuration file",
      [](const fs::path& d) { write_bytes(d / "sim.toml", kScenario); },
      "simulate -q -c '{d}/sim.toml' -o '{d}/sim.toml'", kUsage,
      "output.file '{d}/sim.toml' and the input configuration file '{d}/sim.toml'");
  add(
      cc, "simulation that is its restart file",
      [](const fs::path& d) { fs::copy_file(valid_folder() / "sim.h5", d / "run.h5"); },
      simulate + "--restart.file '{d}/run.h5' -o '{d}/run.h5'", kUsage,
      "output.file '{d}/run.h5' and the input restart.file '{d}/run.h5'");
  add(cc, "time series that is the simulation", none, simulate_out + "--output.series '{d}/sim.h5'",
      kUsage, "output.series '{d}/sim.h5' and output.file '{d}/sim.h5' are the same file");
  add(
      cc, "truth file that is the simulation rendered",
      [](const fs::path& d) { fs::copy_file(valid_folder() / "sim.h5", d / "sim.h5"); },
      "render -q '{d}/sim.h5' -n 3 --fps 1000 --camera.width 32 --camera.height 32 -o "
      "'{d}/r_%02d.png' --truth '{d}/sim.h5'",
      kUsage, "output.truth '{d}/sim.h5' and the input simulation '{d}/sim.h5'");
  add(
      cc, "comparison that is its DIC result",
      [](const fs::path& d) { fs::copy_file(valid_folder() / "dic.h5", d / "dic.h5"); },
      "compare -q --dic '{d}/dic.h5' --sph '{ok}/sim.h5' -o '{d}/dic.h5'", kUsage,
      "output.file '{d}/dic.h5' and the input input.dic '{d}/dic.h5'");
  add(cc, "picture that is a source frame of the result", none,
      "plot -q '{ok}/dic.h5' -o '{ok}/f_00.png'", kUsage,
      "output.file '{ok}/f_00.png' and the input a source image of input.file '{ok}/f_00.png'");
  add(cc, "truth file that is a frame of the series", none,
      synth + "-o '{d}/f_%02d.png' --truth '{d}/f_01.png'", kUsage,
      "a frame of output.images '{d}/f_01.png' and output.truth '{d}/f_01.png' are the same "
      "file");
  add(
      cc, "output that is a symlink loop",
      [](const fs::path& d) { fs::create_symlink(d / "loop", d / "loop"); },
      synth + "-o '{d}/f_%02d.png' --truth '{d}/loop'", kUsage,
      "'{d}/loop': cannot resolve the path (Too many levels of symbolic links)");

  // Series with holes, and files that are not files: code 3 naming the file.
  const std::string sr = "series";
  add(
      sr, "pattern with a frame missing inside its range",
      [](const fs::path& d) {
        write_series(d);
        fs::remove(d / "f_01.png");
      },
      correlate + "--images '{d}/f_%02d.png'", kInput,
      "image '{d}/f_01.png' of the series '{d}/f_%02d.png': no such file, though the series "
      "goes on to '{d}/f_02.png'");
  add(
      sr, "glob matching a dangling link",
      [](const fs::path& d) {
        write_series(d);
        fs::create_symlink(d / "gone.png", d / "f_05.png");
      },
      correlate + "--images '{d}/f_*.png'", kInput,
      "image series '{d}/f_*.png': '{d}/f_05.png' is a dangling symbolic link");
  add(
      sr, "FIFO as a frame",
      [](const fs::path& d) {
        write_series(d);
        fs::remove(d / "f_01.png");
        REQUIRE(::mkfifo((d / "f_01.png").c_str(), 0644) == 0);
      },
      correlate + "--images '{d}/f_%02d.png'", kInput,
      "image '{d}/f_01.png': a FIFO, not an image file");
  add(
      sr, "FIFO as a mask",
      [](const fs::path& d) { REQUIRE(::mkfifo((d / "mask.png").c_str(), 0644) == 0); },
      correlate_ok + "--mask '{d}/mask.png'", kInput, "mask '{d}/mask.png': not a regular file");
  add(
      sr, "FIFO given to info",
      [](const fs::path& d) { REQUIRE(::mkfifo((d / "run.h5").c_str(), 0644) == 0); },
      "info '{d}/run.h5'", kInput, "{d}/run.h5: not a regular file");
  add(
      sr, "image series that is a symlink loop",
      [](const fs::path& d) { fs::create_symlink(d / "loop.tif", d / "loop.tif"); },
      correlate + "--images '{d}/loop.tif'", kInput,
      "image series '{d}/loop.tif': Too many levels of symbolic links");
  add(sr, "pattern with a field width of a billion", none,
      correlate + "--images '{d}/f_%1000000000d.png'", kUsage,
      "the field width 1000000000 is too large");

  // Resource limits: code 2 naming the key, before anything runs.
  const std::string rl = "limits";
  add(rl, "a hundred thousand facet threads", none, correlate_ok + "--run.threads 100000", kUsage,
      "--run.threads 100000: must be between 0 and 1024");
  add(rl, "a hundred thousand solver threads", none, simulate_out + "--solver.threads 100000",
      kUsage, "--solver.threads 100000: must be between 0 and 1024");
  add(rl, "time step that would take 10^300 steps", none, simulate_out + "--solver.dt 1e-300",
      kUsage, "solver.dt = 1e-300: would need at least 4e+297 time steps");
  add(rl, "bulk modulus that would take 10^150 steps", none,
      simulate_out + "--material.bulk_modulus 1e300", kUsage,
      "material.bulk_modulus = 1e+300: would need at least");

  add(
      rl, "PNG frames of 30000 x 30000 px",
      [](const fs::path& d) {
        write_png_header(d / "f_00.png", 30000);
        write_png_header(d / "f_01.png", 30000);
      },
      correlate + "--images '{d}/f_%02d.png'", kUsage,
      "image '{d}/f_00.png' is 30000x30000 px, 3433 MB decoded, more than run.max_image_mb = "
      "1024");
  add(
      rl, "mask of 30000 x 30000 px",
      [](const fs::path& d) { write_png_header(d / "mask.png", 30000); },
      correlate_ok + "--mask '{d}/mask.png'", kInput,
      "mask '{d}/mask.png' is 30000x30000 px, the images are 64x64 px");

  const std::string cl = "command line";
  add(cl, "unknown subcommand", none, "frobnicate --images x", kUsage,
      "unknown subcommand 'frobnicate' (did you mean");
  add(cl, "misspelt subcommand", none, "corelate --images x", kUsage,
      "unknown subcommand 'corelate' (did you mean 'correlate'?");
  return t;
}

// ---- Running ---------------------------------------------------------------------------

struct Outcome {
  bool skipped = false;
  std::string why_skipped;
  std::string command;
  int exit_code = -1;
  std::string output;
  std::vector<std::string> new_files;  // in the case folder, after the run
};

std::set<std::string> files_under(const fs::path& dir) {
  std::set<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != end(it);
       it.increment(ec)) {
    std::error_code type_ec;  // a symlink loop a case made is a file here, not an error
    if (!it->is_directory(type_ec))
      out.insert(it->path().string());
  }
  return out;
}

fs::path case_folder(std::size_t index) {
  return scratch() / ("case_" + std::to_string(index));
}

// Every case of the table, run once per process (Catch2 re-enters the test case for
// each section); the runs go kParallelRuns at a time.
const std::vector<Outcome>& outcomes() {
  static const std::vector<Outcome> all = [] {
    make_valid_inputs();
    const std::vector<Case> table = bad_input_cases();
    std::vector<Outcome> out(table.size());
    std::vector<std::set<std::string>> before(table.size());
    for (std::size_t i = 0; i < table.size(); ++i) {
      const Case& k = table[i];
      if (k.needs_non_root && geteuid() == 0) {
        out[i].skipped = true;
        out[i].why_skipped = "running as root, whom file permissions do not stop";
        continue;
      }
      if (k.needs_dev_full && !fs::is_character_file("/dev/full")) {
        out[i].skipped = true;
        out[i].why_skipped = "no /dev/full on this system";
        continue;
      }
      const fs::path dir = case_folder(i);
      fs::create_directories(dir);
      k.setup(dir);
      before[i] = files_under(dir);
      out[i].command = k.shell_setup + "timeout -k 5 " + std::to_string(kTimeoutSeconds) + " '" +
                       GRAINFLOW_BINARY + "' " + expand(k.arguments, dir) + " 2>&1";
    }
    for (std::size_t first = 0; first < table.size(); first += kParallelRuns) {
      std::vector<std::pair<std::size_t, std::future<grainflow::test::ProgramResult>>> running;
      for (std::size_t i = first; i < std::min(table.size(), first + kParallelRuns); ++i) {
        if (!out[i].skipped)
          running.emplace_back(
              i, std::async(std::launch::async, grainflow::test::run_shell, out[i].command));
      }
      for (auto& [i, future] : running) {
        const auto result = future.get();
        out[i].exit_code = result.exit_code;
        out[i].output = result.output;
      }
    }
    for (std::size_t i = 0; i < table.size(); ++i) {
      if (out[i].skipped)
        continue;
      for (const auto& path : files_under(case_folder(i))) {
        if (!before[i].count(path))
          out[i].new_files.push_back(path);
      }
    }
    return out;
  }();
  return all;
}

std::vector<std::string> lines_with(const std::string& text, const std::string& prefix) {
  std::vector<std::string> found;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0)
      found.push_back(line);
  }
  return found;
}

void check_case(const Case& k, const Outcome& r, std::size_t index) {
  INFO("case: " << k.name);
  INFO("command: " << r.command);
  INFO("output:\n" << r.output);
  if (r.skipped) {
    WARN("'" << k.name << "' not checked: " << r.why_skipped);
    return;
  }
  CHECK(r.exit_code != 124);  // timeout: the run hung
  CHECK(r.exit_code != 137);
  CHECK(r.exit_code < 128);  // no signal
  for (const char* crash : {"terminate called", "Segmentation fault", "Aborted", "core dumped",
                            "internal error", "AddressSanitizer", "runtime error:"}) {
    CHECK_THAT(r.output, !Catch::Contains(crash));
  }
  CHECK(r.exit_code == k.exit_code);
  const auto errors = lines_with(r.output, "grainflow: error: ");
  CHECK(errors.size() == 1);  // one message
  if (!errors.empty())
    CHECK_THAT(errors.front(), Catch::Contains(expand(k.message, case_folder(index))));
  CHECK(r.new_files.empty());  // no output, partial or complete, and no temporary
  for (const auto& path : r.new_files)
    UNSCOPED_INFO("left behind: " << path);
}

}  // namespace

TEST_CASE("bad input: documented exit code, one message naming the culprit, nothing left",
          "[bad_input]") {
  const auto table = bad_input_cases();
  const auto& results = outcomes();
  REQUIRE(results.size() == table.size());
  std::size_t checked = 0;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (!table[i].pending_fix.empty())
      continue;
    ++checked;
    DYNAMIC_SECTION(table[i].group << ": " << table[i].name) {
      check_case(table[i], results[i], i);
    }
  }
  CHECK(checked >= 40);
}

// Cases whose fix belongs in a file that is being changed elsewhere: run and reported, not
// yet required. A case that passes here should move to the table proper.
TEST_CASE("bad input awaiting a fix", "[bad_input][!mayfail]") {
  const auto table = bad_input_cases();
  const auto& results = outcomes();
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (table[i].pending_fix.empty())
      continue;
    DYNAMIC_SECTION(table[i].group << ": " << table[i].name) {
      WARN("pending fix: " << table[i].pending_fix);
      check_case(table[i], results[i], i);
    }
  }
}

// Devices are written in place: nothing is renamed over them and no sidecar goes beside
// them into /dev.
TEST_CASE("bad input: /dev/full and /dev/null are still devices, nothing was made beside them",
          "[bad_input]") {
  (void)outcomes();
  if (!fs::is_character_file("/dev/full") || !fs::is_character_file("/dev/null"))
    return;
  const fs::path dir = scratch() / "dev_null";
  const auto r =
      grainflow::test::run_grainflow("synth -q --image.width 32 --image.height 32 -n 2 -o '" +
                                     (dir / "f_%02d.png").string() + "' --truth /dev/null");
  CHECK(r.exit_code == kOk);
  // A result into /dev/null: no sidecar (.xmf) and no time series (.csv) beside it.
  const std::string ok = valid_folder().string();
  const auto dic = grainflow::test::run_grainflow(
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --images '" + ok +
      "/f_%02d.png' -o /dev/null");
  INFO(dic.output);
  CHECK(dic.exit_code == kOk);
  const auto sim =
      grainflow::test::run_grainflow("simulate -q -c '" + ok + "/scenario.toml' -o /dev/null");
  INFO(sim.output);
  CHECK(sim.exit_code == kOk);
  CHECK(fs::is_character_file("/dev/full"));
  CHECK(fs::is_character_file("/dev/null"));
  for (const auto& entry : fs::directory_iterator("/dev")) {
    const std::string name = entry.path().filename().string();
    CHECK_FALSE(name.rfind("full.", 0) == 0);
    CHECK_FALSE(name.rfind("null.", 0) == 0);
  }
}

// A stage-by-stage file that meets a full disk (here the file-size limit, which fails the
// same write() with EFBIG) keeps its finished stages: it opens, is marked incomplete, and
// --resume finishes it.
TEST_CASE("bad input: a result past the file-size limit keeps its finished stages", "[bad_input]") {
  (void)outcomes();
  const fs::path dir = scratch() / "size_limit";
  fs::create_directories(dir);
  for (int n = 0; n < 30; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "g_%02d.png", n);
    write_image(dir / name, speckle(64, 64, n % 4));
  }
  const std::string simulate = "simulate -q -c '" + valid_folder().string() +
                               "/scenario.toml' --time.end 0.04 --output.snapshot_interval "
                               "0.001 -o ";
  const std::string correlate =
      "correlate -q --facet 8 --step 4 --correlation.search_margin 4 "
      "--images '" +
      (dir / "g_%02d.png").string() + "' -o ";
  for (const auto& [command, name, stack] : {std::tuple{simulate, "sim", "/snapshots/time"},
                                             std::tuple{correlate, "dic", "/stages/time"}}) {
    INFO(command);
    // The limit is 100 KiB short of the whole file: more than the header, less than the
    // reservation for the last stages.
    const fs::path whole = dir / (std::string(name) + "_whole.h5");
    const auto full = grainflow::test::run_grainflow(command + "'" + whole.string() + "'");
    REQUIRE(full.exit_code == kOk);
    const auto limit = fs::file_size(whole) / 1024 - 100;
    const fs::path file = dir / (std::string(name) + ".h5");
    const auto r =
        grainflow::test::run_shell("ulimit -f " + std::to_string(limit) + "; '" + GRAINFLOW_BINARY +
                                   "' " + command + "'" + file.string() + "' 2>&1");
    INFO(r.output);
    CHECK(r.exit_code == kOutput);
    CHECK_THAT(r.output, Catch::Contains("File too large"));
    {
      h5::File f(file, h5::File::Mode::read);
      CHECK(h5::read_integer_attribute(f.id(), "complete") == 0);
      CHECK(h5::dataset_dims(f.id(), stack)[0] >= 1);
      CHECK_FALSE(h5::list_objects(f.id()).empty());  // every object header is readable
    }
    const auto resumed =
        grainflow::test::run_grainflow(command + "'" + file.string() + "' --resume");
    INFO(resumed.output);
    CHECK(resumed.exit_code == kOk);
    h5::File f(file, h5::File::Mode::read);
    CHECK(h5::read_integer_attribute(f.id(), "complete") == 1);
  }
}

// With --allow-gaps a missing frame is skipped and said so, one warning per frame.
TEST_CASE("bad input: --allow-gaps skips a missing frame and reports it", "[bad_input]") {
  (void)outcomes();
  const fs::path dir = scratch() / "gaps";
  fs::create_directories(dir);
  for (int n : {0, 1, 3, 5})
    write_image(dir / ("f_0" + std::to_string(n) + ".png"), speckle(64, 64, n));
  const auto r = grainflow::test::run_grainflow(
      "correlate -q --facet 16 --step 16 --correlation.search_margin 4 --fps 100 --scale 0.1 "
      "--images '" +
      (dir / "f_%02d.png").string() + "' --allow-gaps -o '" + (dir / "run.h5").string() + "'");
  INFO(r.output);
  CHECK(r.exit_code == kOk);
  CHECK(lines_with(r.output, "grainflow: warning: ").size() == 2);
  CHECK_THAT(r.output,
             Catch::Contains("frame '" + (dir / "f_02.png").string() + "' is missing, skipped"));
  CHECK_THAT(r.output,
             Catch::Contains("frame '" + (dir / "f_04.png").string() + "' is missing, skipped"));
  h5::File f(dir / "run.h5", h5::File::Mode::read);
  CHECK(h5::dataset_dims(f.id(), "/stages/time")[0] == 3);  // 4 frames, 3 pairs
}

TEST_CASE("bad input: the valid inputs the cases start from are accepted", "[bad_input]") {
  (void)outcomes();
  const fs::path ok = valid_folder();
  const auto r = grainflow::test::run_grainflow("info '" + (ok / "dic.h5").string() + "'");
  CHECK(r.exit_code == kOk);
  CHECK_THAT(r.output, Catch::Contains("dic (format 3)"));
}
