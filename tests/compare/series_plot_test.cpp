// A CSV time series drawn as lines by `grainflow plot run.csv --series ...`: each series
// through its points in its own colour, on axes in the columns' units.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "../dic/colour_check.h"
#include "../tools/run_program.h"
#include "grainflow/common/error.h"
#include "grainflow/compare/series_plot.h"
#include "grainflow/dic/vector_figure.h"

namespace fs = std::filesystem;
using namespace grainflow;
using grainflow::test::max_channel_difference;
using grainflow::test::run_grainflow;

TEST_CASE("plot draws a CSV time series as lines in its columns' units", "[plot][compare]") {
  const fs::path dir = "series_plot_test.d";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path csv = dir / "run.csv";
  {
    std::ofstream out(csv);
    out << "time [s],rise [m],fall [m],kinetic_energy [J/m]\n";
    for (int k = 0; k <= 100; ++k)
      out << 0.01 * k << "," << 0.01 * k << "," << 1 - 0.01 * k << "," << 5.0 << "\n";
  }
  const fs::path png = dir / "lines.png";
  const auto result =
      run_grainflow("plot " + csv.string() + " --series rise,fall -o " + png.string());
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  REQUIRE(!picture.empty());

  const compare::SeriesColumns data = compare::read_series_columns(csv, "time", {"rise", "fall"});
  CHECK(data.x_unit == "s");
  CHECK(data.y_unit == "m");
  REQUIRE(data.series.size() == 2);
  CHECK(data.series[1].y[100] == Approx(0).margin(1e-12));
  const dic::LineView view = dic::fit_line_view(data.series, {800, 450});
  // y from the round tick 0 to 1, with 4 % room either side.
  CHECK(view.y0 == Approx(-0.04));
  CHECK(view.y1 == Approx(1.04));
  dic::FigureParams figure;
  figure.colour_bar = false;
  figure.axis_left = 80;
  figure.axes = dic::line_axes(view, "time", "s", "", "m");
  REQUIRE(picture.size() == dic::figure_size(view.size, 1, figure));
  const cv::Point origin = dic::panel_origin(view.size, 0, figure);
  // Along each line its colour, at points away from where the two cross (t = 0.5).
  for (double t : {0.1, 0.25, 0.4, 0.6, 0.75, 0.9}) {
    for (std::size_t k = 0; k < 2; ++k) {
      const cv::Point2d p = view.pixel(t, k == 0 ? t : 1 - t);
      const cv::Vec3b shown = picture.at<cv::Vec3b>(origin.y + static_cast<int>(std::lround(p.y)),
                                                    origin.x + static_cast<int>(std::lround(p.x)));
      INFO("t = " << t << ", series " << k);
      CHECK(max_channel_difference(shown, dic::series_colour(k)) < 40);
    }
  }
  // Halfway between the lines, the white plot area.
  const cv::Point2d gap = view.pixel(0.25, 0.5);
  CHECK(picture.at<cv::Vec3b>(origin.y + static_cast<int>(std::lround(gap.y)),
                              origin.x + static_cast<int>(std::lround(gap.x))) ==
        cv::Vec3b(255, 255, 255));

  // The same plot as SVG where built with cairo: the curves as paths, no embedded picture.
  const fs::path svg = dir / "lines.svg";
  const auto vector =
      run_grainflow("plot " + csv.string() + " --series rise,fall -o " + svg.string());
  if (dic::vector_figures_available()) {
    INFO(vector.output);
    CHECK(vector.exit_code == 0);
    std::ifstream in(svg);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    CHECK(text.rfind("<?xml", 0) == 0);
    CHECK(text.find("</svg>") != std::string::npos);
    CHECK(text.find("<image") == std::string::npos);
  } else {
    CHECK(vector.exit_code == 2);
    CHECK_THAT(vector.output, Catch::Contains("GRAINFLOW_CAIRO"));
  }

  const auto missing =
      run_grainflow("plot " + csv.string() + " --series rise,nope -o " + png.string());
  CHECK(missing.exit_code == 2);
  CHECK_THAT(missing.output, Catch::Contains("'nope'") && Catch::Contains("columns: time"));
  const auto units =
      run_grainflow("plot " + csv.string() + " --series rise,kinetic_energy -o " + png.string());
  CHECK(units.exit_code == 2);
  CHECK_THAT(units.output, Catch::Contains("[J/m]") && Catch::Contains("different units"));
}
