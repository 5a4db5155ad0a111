// Pictures of SPH snapshots: discs in the colour of their particle's value, the walls
// drawn over them, axes in mm; `grainflow plot run.h5 --snapshot N` end to end.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "../dic/colour_check.h"
#include "../tools/run_program.h"
#include "grainflow/common/config.h"
#include "grainflow/common/error.h"
#include "grainflow/compare/snapshot_plot.h"
#include "grainflow/dic/vector_figure.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

namespace fs = std::filesystem;
using namespace grainflow;
using grainflow::test::run_grainflow;

using grainflow::test::max_channel_difference;

namespace {

bool dark(const cv::Vec3b& c) {
  return c[0] < 100 && c[1] < 100 && c[2] < 100;
}

double segment_distance(double px, double py, const std::array<double, 2>& a,
                        const std::array<double, 2>& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double l2 = dx * dx + dy * dy;
  const double t = l2 > 0 ? std::clamp(((px - a[0]) * dx + (py - a[1]) * dy) / l2, 0.0, 1.0) : 0;
  return std::hypot(px - a[0] - t * dx, py - a[1] - t * dy);
}

// A plane column collapse at 1 cm spacing (200 particles), 3 snapshots over 20 ms.
const fs::path& column_run() {
  static const fs::path out = fs::path("snapshot_plot_test.d") / "column.h5";
  static bool done = false;
  if (done)
    return out;
  fs::remove_all(out.parent_path());
  fs::create_directories(out.parent_path());
  const config::Config c = config::Config::resolve(
      sph::scenario_schema(),
      fs::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios" / "column_collapse.toml",
      {{"particles.spacing", "0.01", ""},
       {"time.end", "0.02", ""},
       {"output.snapshot_interval", "0.01", ""},
       {"output.file", out.string(), "-o"}});
  sph::RunOptions o = sph::run_options(c);
  o.progress = false;
  o.threads = 1;
  sph::run_simulation(sph::build_scenario(c), c, o);
  done = true;
  return out;
}

}  // namespace

TEST_CASE("a snapshot panel: discs in their value's colour, walls on top", "[plot][compare]") {
  compare::SnapshotField field;
  field.x = {0.01, 0.03, 0.05};
  field.y = {0.01, 0.01, 0.02};
  field.values = {0.0, 0.5, 1.0};
  field.disc_diameter = 0.01;
  field.walls = {{{0.0, 0.0}, {0.06, 0.0}}, {{0.0, 0.04}, {0.0, 0.0}}};
  const compare::SnapshotView view = compare::fit_view(field, 400);
  // The walls span 0.06 x 0.04 m, 4 % of the longer side added around: 0.0648 m = 400 px.
  CHECK(view.px_per_m == Approx(400 / 0.0648));
  CHECK(view.size == cv::Size(400, static_cast<int>(std::ceil(0.0448 * 400 / 0.0648))));
  CHECK(view.pixel(-0.0024, 0.0424).x == Approx(0).margin(1e-9));
  CHECK(view.pixel(-0.0024, 0.0424).y == Approx(0).margin(1e-9));
  const dic::ColourScale scale{dic::Colormap::viridis, 0, 1};
  const cv::Mat panel = compare::render_snapshot_panel(field, view, scale);
  REQUIRE(panel.size() == view.size);
  for (std::size_t i = 0; i < 3; ++i) {
    const cv::Point2d p = view.pixel(field.x[i], field.y[i]);
    // Inside the disc (radius 0.005 m = 31 px) the colour is the value's, exactly.
    for (const auto& [dx, dy] : {std::pair{0, 0}, {20, 0}, {0, -20}}) {
      const cv::Point at(static_cast<int>(std::lround(p.x)) + dx,
                         static_cast<int>(std::lround(p.y)) + dy);
      CHECK(panel.at<cv::Vec3b>(at) == scale.colour(field.values[i]));
    }
    // Beyond it (0.0065 m from the centre, nothing else there) the white background.
    const cv::Point2d out = view.pixel(field.x[i], field.y[i] + 0.0065);
    CHECK(panel.at<cv::Vec3b>(cv::Point(static_cast<int>(std::lround(out.x)),
                                        static_cast<int>(std::lround(out.y)))) ==
          cv::Vec3b(255, 255, 255));
  }
  // Along both walls, 2 px wide and black; the floor over the first particle's disc.
  for (double t = 0.05; t < 1.0; t += 0.1) {
    const cv::Point2d floor = view.pixel(0.06 * t, 0.0);
    const cv::Point2d side = view.pixel(0.0, 0.04 * t);
    CHECK(dark(panel.at<cv::Vec3b>(cv::Point(static_cast<int>(std::lround(floor.x)),
                                             static_cast<int>(std::lround(floor.y))))));
    CHECK(dark(panel.at<cv::Vec3b>(
        cv::Point(static_cast<int>(std::lround(side.x)), static_cast<int>(std::lround(side.y))))));
  }
  // The axes: mm, y up, the origin where the simulation's is.
  const dic::PanelAxes axes = compare::snapshot_axes(view);
  CHECK(axes.unit == "mm");
  CHECK(axes.y_up);
  CHECK(axes.units_per_px == Approx(0.0648e3 / 400));
  CHECK(axes.origin_x == Approx(view.pixel(0, 0).x));
  CHECK(axes.origin_y == Approx(view.pixel(0, 0).y));
}

TEST_CASE("plot draws an SPH snapshot: each particle's pressure at its place, the walls",
          "[plot][compare][program]") {
  const fs::path& run = column_run();
  const fs::path png = run.parent_path() / "p1.png";
  // The pressure of the 0.1 m column (up to about rho g h = 1.5 kPa) on fixed limits.
  const auto result = run_grainflow("plot " + run.string() +
                                    " --snapshot 1 --quantity p --limits 0,1500 "
                                    "--plot.scale_bar false -o " +
                                    png.string());
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  REQUIRE(!picture.empty());

  const compare::SnapshotField field = compare::read_snapshot_field(run, 1, "p");
  REQUIRE(field.x.size() == 200);
  CHECK(field.disc_diameter == 0.01);
  CHECK(field.time == Approx(0.01).margin(5e-4));  // the first step past 10 ms
  const compare::SnapshotView view = compare::fit_view(field, 800);
  dic::FigureParams figure;
  figure.axes = compare::snapshot_axes(view);
  REQUIRE(picture.size() == dic::figure_size(view.size, 1, figure));
  const cv::Point origin = dic::panel_origin(view.size, 0, figure);
  const dic::ColourScale scale{dic::Colormap::viridis, 0, 1500};

  // Every particle clear of the walls and of its neighbours' discs shows its own colour
  // at its centre (discs are drawn in file order, a later one over an earlier one).
  int checked = 0, matched = 0;
  double p_max = 0;
  for (std::size_t i = 0; i < field.x.size(); ++i) {
    p_max = std::max(p_max, field.values[i]);
    bool clear = true;
    for (std::size_t j = i + 1; j < field.x.size(); ++j) {
      clear = clear && std::hypot(field.x[j] - field.x[i], field.y[j] - field.y[i]) > 0.006;
    }
    for (const auto& line : field.walls) {
      for (std::size_t k = 0; k + 1 < line.size(); ++k)
        clear = clear && segment_distance(field.x[i], field.y[i], line[k], line[k + 1]) > 0.008;
    }
    if (!clear)
      continue;
    const cv::Point2d p = view.pixel(field.x[i], field.y[i]);
    const cv::Vec3b shown = picture.at<cv::Vec3b>(origin.y + static_cast<int>(std::lround(p.y)),
                                                  origin.x + static_cast<int>(std::lround(p.x)));
    ++checked;
    matched += max_channel_difference(shown, scale.colour(field.values[i])) <= 1;
  }
  CHECK(checked > 50);
  CHECK(matched == checked);
  CHECK(p_max > 300);  // a real spread of colours, not one value everywhere
  // The column's walls: the floor and the back wall at x = 0, black along their length.
  REQUIRE(!field.walls.empty());
  int wall_samples = 0, wall_dark = 0;
  for (const auto& line : field.walls) {
    for (std::size_t k = 0; k + 1 < line.size(); ++k) {
      for (double t = 0.1; t < 0.95; t += 0.1) {
        const cv::Point2d p = view.pixel(line[k][0] + t * (line[k + 1][0] - line[k][0]),
                                         line[k][1] + t * (line[k + 1][1] - line[k][1]));
        ++wall_samples;
        wall_dark += dark(picture.at<cv::Vec3b>(origin.y + static_cast<int>(std::lround(p.y)),
                                                origin.x + static_cast<int>(std::lround(p.x))));
      }
    }
  }
  CHECK(wall_samples >= 9);
  CHECK(wall_dark == wall_samples);
}

TEST_CASE("plot of an SPH result: errors name the quantity, the snapshot or the key",
          "[plot][compare][program]") {
  const fs::path& run = column_run();
  const fs::path png = run.parent_path() / "bad.png";
  const auto quantity =
      run_grainflow("plot " + run.string() + " --quantity pressure -o " + png.string());
  CHECK(quantity.exit_code == 2);
  CHECK_THAT(quantity.output, Catch::Contains("pressure") && Catch::Contains("eps_p"));
  const auto snapshot = run_grainflow("plot " + run.string() + " --snapshot 3 -o " + png.string());
  CHECK(snapshot.exit_code == 2);
  CHECK_THAT(snapshot.output,
             Catch::Contains("plot.snapshot") && Catch::Contains("holds snapshots 0 to"));
  const auto section =
      run_grainflow("plot " + run.string() + " --sph.section z=0,0.01 -o " + png.string());
  CHECK(section.exit_code == 2);
  CHECK_THAT(section.output, Catch::Contains("2-D run"));
  const auto video =
      run_grainflow("plot " + run.string() + " --video " + (run.parent_path() / "v.mp4").string());
  CHECK(video.exit_code == 2);
  CHECK_THAT(video.output, Catch::Contains("one snapshot"));
  CHECK(!fs::exists(png));
  CHECK_THROWS_AS(compare::read_snapshot_field(run, 0, "vz"), ConfigError);
}

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Filled discs in cairo's SVG: <path> elements outside <defs> (where the glyphs of the
// text are) whose outline is made of curves.
int svg_curve_paths(std::string svg) {
  for (std::size_t a; (a = svg.find("<defs>")) != std::string::npos;) {
    const std::size_t b = svg.find("</defs>", a);
    svg.erase(a, b == std::string::npos ? std::string::npos : b + 7 - a);
  }
  int count = 0;
  for (std::size_t at = svg.find("<path"); at != std::string::npos;
       at = svg.find("<path", at + 1)) {
    const std::size_t end = svg.find("/>", at);
    const std::string element = svg.substr(at, end - at);
    const std::size_t d = element.find(" d=\"");
    count += d != std::string::npos && element.find(" C ", d) != std::string::npos;
  }
  return count;
}

}  // namespace

TEST_CASE("plot writes an SPH snapshot as SVG and PDF where built with cairo",
          "[plot][compare][program]") {
  const fs::path& run = column_run();
  const fs::path svg = run.parent_path() / "speed.svg", pdf = run.parent_path() / "speed.pdf";
  const auto to_svg = run_grainflow("plot " + run.string() + " --snapshot 2 -o " + svg.string());
  const auto to_pdf = run_grainflow("plot " + run.string() + " --snapshot 2 -o " + pdf.string());
  if (!dic::vector_figures_available()) {
    // Without cairo: a configuration error that says so, and no file.
    CHECK(to_svg.exit_code == 2);
    CHECK_THAT(to_svg.output, Catch::Contains("speed.svg") && Catch::Contains("cairo") &&
                                  Catch::Contains("-DGRAINFLOW_CAIRO=ON"));
    CHECK(!fs::exists(svg));
    CHECK(to_pdf.exit_code == 2);
    return;
  }
  INFO(to_svg.output << to_pdf.output);
  REQUIRE(to_svg.exit_code == 0);
  REQUIRE(to_pdf.exit_code == 0);
  const std::string text = read_text(svg);
  REQUIRE(text.rfind("<?xml", 0) == 0);
  CHECK(text.find("</svg>") != std::string::npos);
  // The figure's size in points is the PNG's in pixels.
  const compare::SnapshotField field = compare::read_snapshot_field(run, 2, "speed");
  const compare::SnapshotView view = compare::fit_view(field, 800);
  dic::FigureParams figure;
  figure.axes = compare::snapshot_axes(view);
  const cv::Size size = dic::figure_size(view.size, 1, figure);
  CHECK_THAT(text, Catch::Contains("width=\"" + std::to_string(size.width) + "pt\"") &&
                       Catch::Contains("height=\"" + std::to_string(size.height) + "pt\""));
  // One disc per particle: the 20 x 10 of a 0.2 x 0.1 m column at 1 cm spacing.
  CHECK(field.x.size() == 200);
  CHECK(svg_curve_paths(text) == 200);
  const std::string bytes = read_text(pdf);
  CHECK(bytes.rfind("%PDF-", 0) == 0);
  CHECK(bytes.find("%%EOF") != std::string::npos);
  CHECK(bytes.size() > 3000);
  for (const auto& entry : fs::directory_iterator(run.parent_path()))
    CHECK(entry.path().filename().string().find(".part") == std::string::npos);
}
