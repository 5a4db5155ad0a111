// `grainflow plot` end to end: synth -> correlate -> plot on a small shear-band series.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "../tools/run_program.h"
#include "grainflow/common/h5.h"
#include "grainflow/dic/plot.h"
#include "grainflow/dic/result_reader.h"
#include "grainflow/dic/vector_figure.h"

namespace fs = std::filesystem;
using grainflow::test::run_grainflow;
using namespace grainflow::dic;

namespace {

// 256 x 192 px, 4 frames: a plug 80 px wide in the middle moves down 1.2 px per frame,
// static material beyond the two 20 px shear bands. 3 pairs.
const fs::path kDir = "plot_program_test";

void make_series() {
  static bool done = false;
  if (done)
    return;
  fs::remove_all(kDir);
  const auto synth = run_grainflow(
      "synth --config '" + std::string(GRAINFLOW_SOURCE_DIR) +
      "/data/synth/shear_band.toml' --image.width 256 --image.height 192 --image.frames 4 "
      "--motion.plug_width 80 --motion.band_width 20 --output.images " +
      (kDir / "frame_%03d.png").string() + " --output.truth " + (kDir / "truth.h5").string());
  INFO(synth.output);
  REQUIRE(synth.exit_code == 0);
  const auto correlate = run_grainflow("correlate --images '" + (kDir / "frame_%03d.png").string() +
                                       "' --facet 32 --step 16 --fps 4000 --scale 0.1 -o " +
                                       (kDir / "run.h5").string());
  INFO(correlate.output);
  REQUIRE(correlate.exit_code == 0);
  done = true;
}

std::string run_file() {
  return (kDir / "run.h5").string();
}

// The layout `plot` draws by default: axes (in mm) left of and under the panel.
FigureParams default_figure() {
  FigureParams figure;
  figure.axes = PanelAxes{};
  return figure;
}
const cv::Point kPanel = panel_origin({256, 192}, 0, default_figure());
const cv::Size kPicture = figure_size({256, 192}, 1, default_figure());

// The colour the map added at a pixel: (picture - (1 - alpha) * image) / alpha.
cv::Vec3d overlay_colour(const cv::Vec3b& picture, const cv::Vec3b& image, double alpha) {
  cv::Vec3d c;
  for (int k = 0; k < 3; ++k)
    c[k] = (picture[k] - (1 - alpha) * image[k]) / alpha;
  return c;
}

double distance(const cv::Vec3d& a, const cv::Vec3b& b) {
  double d = 0;
  for (int k = 0; k < 3; ++k)
    d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

int count_frames(const fs::path& video, cv::Size& size) {
  cv::VideoCapture capture(video.string());
  if (!capture.isOpened())
    return -1;
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) {
    size = frame.size();
    ++frames;
  }
  return frames;
}

}  // namespace

TEST_CASE("plot draws one stage of a correlated shear band over its frame", "[plot][program]") {
  make_series();
  const fs::path png = kDir / "stage1.png";
  const auto result =
      run_grainflow("plot " + run_file() + " --stage 1 --limits 0,0.48 -o " + png.string());
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  REQUIRE(!picture.empty());
  CHECK(picture.size() == kPicture);
  CHECK(picture.size() == cv::Size(8 + 64 + 256 + 8 + 120, 30 + 192 + 38));
  CHECK(kPanel == cv::Point(8 + 64, 30));

  // Stage 1 is drawn over frame 1 (the pair is 1-2); the panel starts at (72, 30).
  const cv::Mat frame = cv::imread((kDir / "frame_001.png").string(), cv::IMREAD_UNCHANGED);
  REQUIRE(!frame.empty());
  const cv::Mat base = display_image(frame, 0.5);
  const auto panel_pixel = [&](int x, int y) {
    return picture.at<cv::Vec3b>(kPanel.y + y, kPanel.x + x);
  };
  const auto& viridis = colormap_lut(Colormap::viridis);
  // Plug centre (x = 127, between arrow columns): 1.2 px/frame * 0.1 mm * 4000/s =
  // 0.48 m/s, the top of the scale; static material (x = 20): 0, the bottom.
  for (int y : {60, 100, 140}) {
    CHECK(distance(overlay_colour(panel_pixel(127, y), base.at<cv::Vec3b>(y, 127), 0.6),
                   viridis.back()) < 25);
    CHECK(distance(overlay_colour(panel_pixel(20, y), base.at<cv::Vec3b>(y, 20), 0.6),
                   viridis.front()) < 25);
  }
  // Right of the last facet's cell (centre 15.5 + 14 * 16 = 239.5, cell to 247.5) nothing
  // is drawn: the image shows through unchanged.
  CHECK(panel_pixel(255, 100) == base.at<cv::Vec3b>(100, 255));
  // The x axis in mm (--scale 0.1 mm/px, origin at pixel 0): ticks every 5 mm, 50 px,
  // and a 5 mm scale bar (a quarter of 25.6 mm rounded down) of 50 black pixels.
  const auto dark_column = [&](int x) {
    int dark = 0;
    for (int y = 1; y <= 3; ++y) {
      const cv::Vec3b c = picture.at<cv::Vec3b>(kPanel.y + 192 + y, kPanel.x + x);
      dark += c[0] < 100 && c[1] < 100 && c[2] < 100;
    }
    return dark;
  };
  CHECK(dark_column(50) == 3);
  CHECK(dark_column(150) == 3);
  CHECK(dark_column(75) == 0);
  int bar = 0;
  for (int y = 150; y < 192; ++y) {
    int run = 0;
    for (int x = 128; x < 256; ++x) {
      run = panel_pixel(x, y) == cv::Vec3b(0, 0, 0) ? run + 1 : 0;
      bar = std::max(bar, run);
    }
  }
  CHECK(bar == 50);
  // No temporary file is left beside the picture.
  for (const auto& entry : fs::directory_iterator(kDir)) {
    CHECK(entry.path().filename().string().find(".part") == std::string::npos);
  }
}

TEST_CASE("plot finds a stage's frame through the series range the run read", "[plot][program]") {
  make_series();
  // Frames 1..3 only: stage 0 is the pair (1, 2) of the files, positions (0, 1).
  const auto correlate =
      run_grainflow("correlate --images '" + (kDir / "frame_%03d.png").string() +
                    "' --input.start 1 --facet 32 --step 16 -o " + (kDir / "from1.h5").string());
  INFO(correlate.output);
  REQUIRE(correlate.exit_code == 0);
  const fs::path png = kDir / "from1.png";
  // No scale bar: it would cover the lower end of the strip compared below.
  const auto result = run_grainflow("plot " + (kDir / "from1.h5").string() +
                                    " --plot.scale_bar false -o " + png.string());
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  REQUIRE(!picture.empty());
  // The strip right of the facet grid (x >= 248) is the plain stretched frame.
  const cv::Rect strip(248, 0, 8, 192);
  const cv::Mat shown = picture(cv::Rect(kPanel.x + strip.x, kPanel.y, strip.width, strip.height));
  const auto base = [&](const char* name) {
    return display_image(cv::imread((kDir / name).string(), cv::IMREAD_UNCHANGED), 0.5)(strip);
  };
  CHECK(cv::norm(shown, base("frame_001.png"), cv::NORM_INF) == 0);
  CHECK(cv::norm(shown, base("frame_000.png"), cv::NORM_INF) > 0);
}

TEST_CASE("plot writes every stage and a video on one colour scale", "[plot][program]") {
  make_series();
  const auto all = run_grainflow("plot " + run_file() + " --all --quantity exy -o " +
                                 (kDir / "frames/stage_%04d.png").string() + " --video " +
                                 (kDir / "run.avi").string());
  INFO(all.output);
  REQUIRE(all.exit_code == 0);
  const cv::Size expected = kPicture;
  for (int k = 0; k < 3; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frames/stage_%04d.png", k);
    const cv::Mat picture = cv::imread((kDir / name).string());
    REQUIRE(!picture.empty());
    CHECK(picture.size() == expected);
  }
  CHECK(!fs::exists(kDir / "frames/stage_0003.png"));
  cv::Size size;
  CHECK(count_frames(kDir / "run.avi", size) == 3);
  CHECK(size == expected);

  const auto mp4 = run_grainflow("plot " + run_file() + " --quantity u --arrows-every 0 --video " +
                                 (kDir / "run.mp4").string());
  INFO(mp4.output);
  REQUIRE(mp4.exit_code == 0);
  size = {};
  CHECK(count_frames(kDir / "run.mp4", size) == 3);
  CHECK(size == expected);
}

TEST_CASE("plot draws the standard uncertainty; a file without it still reads", "[plot][program]") {
  make_series();
  const fs::path png = kDir / "sigma.png";
  const auto result =
      run_grainflow("plot " + run_file() + " --stage 1 --quantity sigma_u -o " + png.string());
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  REQUIRE(!picture.empty());
  const cv::Mat frame = cv::imread((kDir / "frame_001.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat base = display_image(frame, 0.5);
  // The static facets are drawn, in viridis (a magnitude), not left transparent.
  const auto& viridis = colormap_lut(Colormap::viridis);
  for (int y : {60, 100, 140}) {
    const cv::Vec3d colour = overlay_colour(picture.at<cv::Vec3b>(kPanel.y + y, kPanel.x + 20),
                                            base.at<cv::Vec3b>(y, 20), 0.6);
    double nearest = 1e9;
    for (const auto& entry : viridis)
      nearest = std::min(nearest, distance(colour, entry));
    CHECK(nearest < 25);
    CHECK(picture.at<cv::Vec3b>(kPanel.y + y, kPanel.x + 20) != base.at<cv::Vec3b>(y, 20));
  }

  // A file of format 2 (no uncertainties): the same run with them removed.
  const fs::path old = kDir / "format2.h5";
  fs::copy_file(run_file(), old, fs::copy_options::overwrite_existing);
  {
    grainflow::h5::File file(old, grainflow::h5::File::Mode::read_write);
    for (const char* name : {"/fields/sigma_u", "/fields/sigma_v", "/fields/sigma_vx",
                             "/fields/sigma_vy", "/stages/noise_level"}) {
      REQUIRE(H5Ldelete(file.id(), name, H5P_DEFAULT) >= 0);
    }
    grainflow::h5::write_attribute(file.id(), "grainflow_format_version", std::int64_t{2});
  }
  const DicResultReader reader(old);
  CHECK(reader.pairs() == 3);
  CHECK(reader.field("u", 1).size() == reader.size());
  CHECK_FALSE(reader.has_field("sigma_u"));
  CHECK(std::isnan(reader.noise_level()[1]));
  const auto speed =
      run_grainflow("plot " + old.string() + " --stage 1 -o " + (kDir / "old_speed.png").string());
  CHECK(speed.exit_code == 0);
  const auto sigma = run_grainflow("plot " + old.string() + " --stage 1 --quantity sigma_u -o " +
                                   (kDir / "old_sigma.png").string());
  CHECK(sigma.exit_code == 3);
  CHECK_THAT(sigma.output, Catch::Contains("format2.h5") && Catch::Contains("sigma_u") &&
                               Catch::Contains("before uncertainties were stored"));
  // The new file's noise level: 8-bit rounding plus the synth series' noise.
  const DicResultReader current(run_file());
  CHECK(current.noise_level()[1] > 0.1);
}

TEST_CASE("plot draws a tracking file's uncertainties where its material is", "[plot][program]") {
  make_series();
  const fs::path track = kDir / "track.h5";
  const auto correlate =
      run_grainflow("correlate --mode lagrangian --images '" + (kDir / "frame_%03d.png").string() +
                    "' --facet 32 --step 16 --fps 4000 --scale 0.1 -o " + track.string());
  INFO(correlate.output);
  REQUIRE(correlate.exit_code == 0);
  const DicResultReader reader(track);
  REQUIRE(reader.lagrangian());
  REQUIRE(reader.pairs() == 4);
  const cv::Mat frame = cv::imread((kDir / "frame_002.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat base = display_image(frame, 0.5);
  const auto& viridis = colormap_lut(Colormap::viridis);
  for (const char* quantity : {"sigma_u", "sigma_v", "sigma_vx", "sigma_vy"}) {
    INFO(quantity);
    REQUIRE(reader.has_field(quantity));
    const fs::path png = kDir / (std::string("track_") + quantity + ".png");
    const auto result = run_grainflow("plot " + track.string() + " --stage 2 --quantity " +
                                      quantity + " --arrows-every 0 -o " + png.string());
    INFO(result.output);
    REQUIRE(result.exit_code == 0);
    const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
    REQUIRE(picture.size() == kPicture);
    // The static material left of the band: its facets are drawn at their current
    // positions in viridis (a magnitude), where the stage's values are known.
    const auto x = reader.field("x", 2), y = reader.field("y", 2);
    const auto values = reader.field(quantity, 2);
    const auto status = reader.status(2);
    std::size_t drawn = 0;
    for (std::size_t i = 0; i < reader.size(); ++i) {
      if (status[i] != FacetStatus::valid || !std::isfinite(values[i]) || x[i] > 40)
        continue;
      const int px = static_cast<int>(std::lround(x[i])), py = static_cast<int>(std::lround(y[i]));
      const cv::Vec3d colour = overlay_colour(picture.at<cv::Vec3b>(kPanel.y + py, kPanel.x + px),
                                              base.at<cv::Vec3b>(py, px), 0.6);
      double nearest = 1e9;
      for (const auto& entry : viridis)
        nearest = std::min(nearest, distance(colour, entry));
      CHECK(nearest < 25);
      ++drawn;
    }
    CHECK(drawn >= 8);
  }

  // A tracking file of format 2 had no velocity uncertainty: its other fields still draw.
  const fs::path old = kDir / "track_format2.h5";
  fs::copy_file(track, old, fs::copy_options::overwrite_existing);
  {
    grainflow::h5::File file(old, grainflow::h5::File::Mode::read_write);
    for (const char* name : {"/fields/sigma_vx", "/fields/sigma_vy"})
      REQUIRE(H5Ldelete(file.id(), name, H5P_DEFAULT) >= 0);
    grainflow::h5::write_attribute(file.id(), "grainflow_format_version", std::int64_t{2});
  }
  const auto sigma_u = run_grainflow("plot " + old.string() + " --stage 2 --quantity sigma_u -o " +
                                     (kDir / "old_track_sigma_u.png").string());
  CHECK(sigma_u.exit_code == 0);
  const auto sigma_vx =
      run_grainflow("plot " + old.string() + " --stage 2 --quantity sigma_vx -o " +
                    (kDir / "old_track_sigma_vx.png").string());
  CHECK(sigma_vx.exit_code == 3);
  CHECK_THAT(sigma_vx.output, Catch::Contains("track_format2.h5") && Catch::Contains("sigma_vx") &&
                                  Catch::Contains("format 3"));
  CHECK_FALSE(fs::exists(kDir / "old_track_sigma_vx.png"));
}

TEST_CASE("plot writes a stage as SVG or PDF in the PNG's layout where built with cairo",
          "[plot][program]") {
  make_series();
  const fs::path svg = kDir / "stage1.svg", pdf = kDir / "stage1.pdf";
  const auto to_svg = run_grainflow("plot " + run_file() + " --stage 1 -o " + svg.string());
  const auto to_pdf = run_grainflow("plot " + run_file() + " --stage 1 -o " + pdf.string());
  if (!vector_figures_available()) {
    CHECK(to_svg.exit_code == 2);
    CHECK_THAT(to_svg.output, Catch::Contains("stage1.svg") && Catch::Contains("cairo") &&
                                  Catch::Contains("GRAINFLOW_CAIRO"));
    CHECK(!fs::exists(svg));
    return;
  }
  INFO(to_svg.output << to_pdf.output);
  REQUIRE(to_svg.exit_code == 0);
  REQUIRE(to_pdf.exit_code == 0);
  std::ifstream in(svg);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  CHECK(text.rfind("<?xml", 0) == 0);
  CHECK_THAT(text, Catch::Contains("width=\"" + std::to_string(kPicture.width) + "pt\"") &&
                       Catch::Contains("height=\"" + std::to_string(kPicture.height) + "pt\""));
  // The camera image under its colour map is embedded once, as a picture of the panel's size.
  std::size_t images = 0;
  for (std::size_t at = text.find("<image"); at != std::string::npos;
       at = text.find("<image", at + 1))
    ++images;
  CHECK(images == 1);
  // The arrows are paths over it: per arrow a halo 3 pt wide for its shaft and one for its
  // head (cairo leaves out a head that lies wholly beyond the panel's edge).
  std::size_t halos = 0;
  for (std::size_t at = text.find("stroke-width:3;"); at != std::string::npos;
       at = text.find("stroke-width:3;", at + 1))
    ++halos;
  INFO(halos << " arrow halo strokes");
  CHECK(halos >= 4);
  CHECK(text.find("</svg>") != std::string::npos);
  std::ifstream pdf_in(pdf, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(pdf_in)), {});
  CHECK(bytes.rfind("%PDF-", 0) == 0);
  CHECK(bytes.size() > 20000);  // the embedded 256 x 192 picture
}

TEST_CASE("plot errors name the file, the key or the stage", "[plot][program]") {
  make_series();
  const auto wrong_kind =
      run_grainflow("plot " + (kDir / "truth.h5").string() + " -o " + (kDir / "x.png").string());
  CHECK(wrong_kind.exit_code == 3);
  CHECK_THAT(wrong_kind.output, Catch::Contains("truth.h5") && Catch::Contains("'dic'"));

  const auto stage =
      run_grainflow("plot " + run_file() + " --stage 3 -o " + (kDir / "x.png").string());
  CHECK(stage.exit_code == 2);
  CHECK_THAT(stage.output, Catch::Contains("plot.stage") && Catch::Contains("0 to 2"));

  const auto quantity =
      run_grainflow("plot " + run_file() + " --quantity speeed -o " + (kDir / "x.png").string());
  CHECK(quantity.exit_code == 2);
  CHECK_THAT(quantity.output, Catch::Contains("speeed") && Catch::Contains("vorticity"));

  const auto pattern =
      run_grainflow("plot " + run_file() + " --all -o " + (kDir / "x.png").string());
  CHECK(pattern.exit_code == 2);
  CHECK_THAT(pattern.output, Catch::Contains("printf pattern"));

  const auto video = run_grainflow("plot " + run_file() + " --video " + (kDir / "x.mkv").string());
  CHECK(video.exit_code == 2);
  CHECK_THAT(video.output, Catch::Contains("output.video"));
  CHECK(!fs::exists(kDir / "x.png"));
}

TEST_CASE("plot without the source frames: grey background and a warning, or an error",
          "[plot][program]") {
  make_series();
  const fs::path moved = "plot_program_test_moved";
  fs::remove_all(moved);
  fs::create_directories(moved);
  fs::copy_file(kDir / "run.h5", moved / "copy.h5");
  // The file names 'plot_program_test/frame_%03d.png'; hide the frames from it.
  fs::create_directories(kDir / "hidden");
  for (int k = 0; k < 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    fs::rename(kDir / name, kDir / "hidden" / name);
  }
  const auto grey = run_grainflow("plot " + (moved / "copy.h5").string() + " --stage 0 -o " +
                                  (moved / "grey.png").string());
  const auto strict =
      run_grainflow("plot " + (moved / "copy.h5").string() + " --plot.require_images true -o " +
                    (moved / "strict.png").string());
  for (int k = 0; k < 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    fs::rename(kDir / "hidden" / name, kDir / name);
  }
  INFO(grey.output);
  CHECK(grey.exit_code == 0);
  CHECK_THAT(grey.output, Catch::Contains("warning") && Catch::Contains("grey background"));
  const cv::Mat picture = cv::imread((moved / "grey.png").string());
  REQUIRE(!picture.empty());
  // The panel is the facets' extent (15.5 + 14 * 16 + 16.5 = 256 by 192): mid-grey where
  // nothing is drawn (right of the last facet centre's cell is x >= 247.5).
  CHECK(picture.size() == kPicture);
  CHECK(picture.at<cv::Vec3b>(kPanel.y + 100, kPanel.x + 250) == cv::Vec3b(128, 128, 128));

  INFO(strict.output);
  CHECK(strict.exit_code == 3);
  CHECK_THAT(strict.output, Catch::Contains("frame_%03d.png"));
  CHECK(!fs::exists(moved / "strict.png"));
}
