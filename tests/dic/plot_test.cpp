#include "grainflow/dic/plot.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "colour_check.h"
#include "grainflow/common/error.h"

using namespace grainflow;
using namespace grainflow::dic;

using grainflow::test::max_channel_difference;

namespace {

bool same(const cv::Vec3b& a, const cv::Vec3b& b) {
  return a == b;
}

cv::Vec3b expected_blend(const cv::Vec3b& under, const cv::Vec3b& over, double alpha) {
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<std::uint8_t>(std::lround((1 - alpha) * under[c] + alpha * over[c]));
  }
  return out;
}

// A 64 x 64 image with a horizontal grey ramp 0..252 and a 4 x 4 facet grid, step 16.
cv::Mat ramp_image() {
  cv::Mat image(64, 64, CV_8U);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x)
      image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(4 * x);
  }
  return image;
}

PanelData grid_4x4(double value) {
  PanelData data;
  data.grid = {4, 4, 7.5, 7.5, 16, 16};
  data.values.assign(16, value);
  data.valid.assign(16, 1);
  return data;
}

}  // namespace

TEST_CASE("colour scale maps the limits to the end colours of the map", "[plot]") {
  for (const Colormap map : {Colormap::viridis, Colormap::inferno, Colormap::diverging}) {
    const auto& lut = colormap_lut(map);
    REQUIRE(lut.size() == 256);
    const ColourScale scale{map, -2.0, 5.0};
    CHECK(same(scale.colour(-2.0), lut.front()));
    CHECK(same(scale.colour(5.0), lut.back()));
    CHECK(same(scale.colour(-100.0), lut.front()));  // clamped
    CHECK(same(scale.colour(100.0), lut.back()));
  }
  // viridis runs from dark purple to yellow (BGR).
  const auto& viridis = colormap_lut(Colormap::viridis);
  CHECK(viridis.front()[2] < 100);  // little red at the bottom
  CHECK(viridis.front()[0] > 60);   // bluish purple
  CHECK(viridis.back()[2] > 200);   // yellow at the top: red and green high, blue low
  CHECK(viridis.back()[1] > 200);
  CHECK(viridis.back()[0] < 80);
}

TEST_CASE("the colour bar's ramp runs from the upper limit at the top to the lower at the bottom",
          "[plot]") {
  FigureParams params;
  params.label = "|v|";
  params.units = "m/s";
  for (const Colormap map : {Colormap::viridis, Colormap::diverging}) {
    const ColourScale scale{map, 0.0, 0.25};
    const ColourBar bar = render_colour_bar(scale, 301, params);
    REQUIRE(bar.image.rows == 301);
    REQUIRE(bar.image.cols == params.colour_bar_area);
    REQUIRE(bar.ramp.height > 200);
    const int x = bar.ramp.x + bar.ramp.width / 2;
    const auto& lut = colormap_lut(map);
    CHECK(same(bar.image.at<cv::Vec3b>(bar.ramp.y, x), lut.back()));
    CHECK(same(bar.image.at<cv::Vec3b>(bar.ramp.y + bar.ramp.height - 1, x), lut.front()));
    // Tick labels are drawn to the right of the ramp: some dark text pixels there.
    const cv::Mat labels =
        bar.image(cv::Rect(bar.ramp.x + bar.ramp.width + 7, bar.ramp.y,
                           bar.image.cols - bar.ramp.x - bar.ramp.width - 7, bar.ramp.height));
    cv::Mat grey;
    cv::extractChannel(labels, grey, 0);
    CHECK(cv::countNonZero(grey < 100) > 50);
  }
}

TEST_CASE("the diverging map shows zero as white, negative blue, positive red", "[plot]") {
  const auto [lo, hi] = automatic_limits({-1.0, 0.5, 2.0, 40.0}, {1, 1, 1, 0}, Colormap::diverging);
  CHECK(lo == -2.0);  // symmetric about zero; the invalid 40 is ignored
  CHECK(hi == 2.0);
  const ColourScale scale{Colormap::diverging, lo, hi};
  CHECK(same(scale.colour(0.0), cv::Vec3b(255, 255, 255)));
  const cv::Vec3b negative = scale.colour(-1.5), positive = scale.colour(1.5);
  CHECK(negative[0] > negative[2] + 60);  // BGR: blue well above red
  CHECK(positive[2] > positive[0] + 60);

  // The middle row of an odd-height ramp is the centre of the map: white.
  FigureParams params;
  const ColourBar bar = render_colour_bar(scale, 22 + 8 + 201, params);
  REQUIRE(bar.ramp.height == 201);
  CHECK(same(bar.image.at<cv::Vec3b>(bar.ramp.y + 100, bar.ramp.x + 3), cv::Vec3b(255, 255, 255)));

  const auto [plo, phi] = automatic_limits({3.0, 1.0, 2.0}, {1, 1, 1}, Colormap::viridis);
  CHECK(plo == 1.0);
  CHECK(phi == 3.0);
  const auto [elo, ehi] = automatic_limits({}, {}, Colormap::viridis);
  CHECK(elo == 0.0);
  CHECK(ehi == 1.0);
}

TEST_CASE("invalid facets are transparent, valid ones blend the map over the image", "[plot]") {
  const cv::Mat image = ramp_image();
  PanelData data = grid_4x4(1.0);
  data.valid[data.grid.nx * 1 + 1] = 0;  // facet (1, 1): cell x, y in [16, 32)
  const ColourScale scale{Colormap::viridis, 0.0, 1.0};
  PanelParams params;
  params.alpha = 0.6;
  params.arrows_every = 0;
  params.stretch_percent = 0;
  const cv::Mat base = display_image(image, 0);
  CHECK(base.at<cv::Vec3b>(0, 0) == cv::Vec3b(0, 0, 0));
  CHECK(base.at<cv::Vec3b>(0, 63) == cv::Vec3b(255, 255, 255));  // stretched 0..252 -> 0..255

  const cv::Mat panel = render_field_panel(image, data, scale, params);
  REQUIRE(panel.size() == image.size());
  REQUIRE(panel.type() == CV_8UC3);
  int untouched = 0, blended = 0;
  for (int y = 16; y < 32; ++y) {
    for (int x = 16; x < 32; ++x)
      untouched += panel.at<cv::Vec3b>(y, x) == base.at<cv::Vec3b>(y, x);
  }
  CHECK(untouched == 256);  // the whole invalid cell
  const cv::Vec3b top = colormap_lut(Colormap::viridis).back();
  for (int y = 32; y < 48; ++y) {
    for (int x = 32; x < 48; ++x) {
      blended += max_channel_difference(panel.at<cv::Vec3b>(y, x),
                                        expected_blend(base.at<cv::Vec3b>(y, x), top, 0.6)) <= 1;
    }
  }
  CHECK(blended == 256);
  // The image shows through: two blended pixels over different grey differ.
  CHECK(panel.at<cv::Vec3b>(40, 33) != panel.at<cv::Vec3b>(40, 46));

  // With alpha 0 the panel is the image.
  params.alpha = 0;
  const cv::Mat plain = render_field_panel(image, data, scale, params);
  CHECK(cv::norm(plain, base, cv::NORM_INF) == 0);
}

TEST_CASE("16-bit images are stretched to 8 bits for display", "[plot]") {
  cv::Mat image(8, 256, CV_16U);
  for (int x = 0; x < 256; ++x)
    image.col(x).setTo(1000 + 200 * x);
  const cv::Mat shown = display_image(image, 0);
  REQUIRE(shown.type() == CV_8UC3);
  CHECK(shown.at<cv::Vec3b>(3, 0) == cv::Vec3b(0, 0, 0));
  CHECK(shown.at<cv::Vec3b>(3, 255) == cv::Vec3b(255, 255, 255));
  CHECK(std::abs(int(shown.at<cv::Vec3b>(3, 128)[1]) - 128) <= 1);
  const cv::Mat none = display_image({}, 0, {40, 30});
  CHECK(none.size() == cv::Size(40, 30));
  CHECK(none.at<cv::Vec3b>(10, 10) == cv::Vec3b(128, 128, 128));
}

TEST_CASE("bilinear interpolation between facet centres", "[plot]") {
  cv::Mat image(16, 48, CV_8U, cv::Scalar(0));  // constant image: displayed mid-grey
  PanelData data;
  data.grid = {2, 1, 8, 8, 32, 16};  // centres at x = 8 and x = 40
  data.values = {0.0, 1.0};
  data.valid = {1, 1};
  const ColourScale scale{Colormap::viridis, 0.0, 1.0};
  PanelParams params;
  params.alpha = 1.0;
  params.arrows_every = 0;
  params.interpolation = Interpolation::bilinear;
  const cv::Mat panel = render_field_panel(image, data, scale, params);
  CHECK(panel.at<cv::Vec3b>(8, 8) == scale.colour(0.0));
  CHECK(panel.at<cv::Vec3b>(8, 40) == scale.colour(1.0));
  CHECK(panel.at<cv::Vec3b>(8, 24) == scale.colour(0.5));
  CHECK(panel.at<cv::Vec3b>(8, 16) == scale.colour(0.25));
  // With one side invalid, the valid facet's value fills its own cell only.
  data.valid = {1, 0};
  const cv::Mat half = render_field_panel(image, data, scale, params);
  CHECK(half.at<cv::Vec3b>(8, 20) == scale.colour(0.0));
  CHECK(half.at<cv::Vec3b>(8, 30) == cv::Vec3b(128, 128, 128));
}

TEST_CASE("quiver arrows are drawn at every n-th valid facet only", "[plot]") {
  cv::Mat image(96, 96, CV_8U, cv::Scalar(50));  // displayed as mid-grey 128
  PanelData data;
  data.grid = {3, 3, 16, 16, 32, 32};
  data.values.assign(9, 0.0);
  data.valid.assign(9, 1);
  data.arrow_u.assign(9, 1.0);
  data.arrow_v.assign(9, 0.0);
  data.valid[4] = 0;      // facet (1, 1) invalid: no arrow
  data.arrow_u[2] = 0.1;  // facet (2, 0): 2 px long, below the 4 px an arrow needs
  PanelParams params;
  params.alpha = 0;         // arrows only
  params.arrows_every = 2;  // facets (0,0), (2,0), (0,2), (2,2); (1,0) is skipped
  params.arrow_scale = 20;
  const cv::Mat panel =
      render_field_panel(image, data, ColourScale{Colormap::viridis, 0, 1}, params);
  const cv::Vec3b grey(128, 128, 128);
  // Shaft of the arrow of facet (0, 0): from (16, 16) to (36, 16), black on a white rim.
  CHECK(max_channel_difference(panel.at<cv::Vec3b>(16, 24), cv::Vec3b(0, 0, 0)) < 30);
  CHECK(panel.at<cv::Vec3b>(14, 24)[0] > 200);
  CHECK(panel.at<cv::Vec3b>(16, 12) == grey);  // behind the tail: untouched
  CHECK(max_channel_difference(panel.at<cv::Vec3b>(80, 88), cv::Vec3b(0, 0, 0)) < 30);  // (2, 2)
  // Facet (1, 0), skipped by arrows_every, and the invalid facet (1, 1): untouched.
  for (int x = 50; x < 66; ++x) {
    CHECK(panel.at<cv::Vec3b>(16, x) == grey);
    CHECK(panel.at<cv::Vec3b>(48, x) == grey);
  }
  for (int x = 76; x < 86; ++x)
    CHECK(panel.at<cv::Vec3b>(16, x) == grey);
  // The automatic scale makes the longest arrow 0.9 of the distance between drawn arrows.
  CHECK(automatic_arrow_scale(data, 2) == Approx(0.9 * 64.0));
}

TEST_CASE("figure layout: panels side by side, one colour bar, a title line", "[plot]") {
  const cv::Mat image = ramp_image();
  const ColourScale scale{Colormap::diverging, -1, 1};
  PanelParams panel_params;
  std::vector<cv::Mat> panels;
  for (double value : {-1.0, 0.0, 1.0}) {
    PanelData data = grid_4x4(value);
    data.title = "panel";
    panels.push_back(render_field_panel(image, data, scale, panel_params));
  }
  const FigureParams params{.title = "stage 3, t = 0.75 ms", .label = "u", .units = "px"};
  const cv::Mat figure = compose_figure(panels, scale, params);
  CHECK(figure.cols == 8 + 3 * 64 + 2 * 8 + 8 + 120);
  CHECK(figure.rows == 30 + 64 + 8);
  CHECK(figure.size() == figure_size({64, 64}, 3, params));
  // The second panel sits at x = 8 + 64 + 8, y = 30; its lower-right pixel is a copy.
  CHECK(figure.at<cv::Vec3b>(30 + 63, 80 + 63) == panels[1].at<cv::Vec3b>(63, 63));
  // The title line holds dark text, the gap between panels is background.
  cv::Mat title_blue;
  cv::extractChannel(figure(cv::Rect(0, 0, figure.cols, 30)), title_blue, 0);
  CHECK(cv::countNonZero(title_blue < 100) > 30);
  CHECK(figure.at<cv::Vec3b>(60, 76) == cv::Vec3b(255, 255, 255));
  CHECK_THROWS_AS(compose_figure({panels[0], cv::Mat(10, 10, CV_8UC3)}, scale, params),
                  std::invalid_argument);
}

TEST_CASE("a comparison figure: three panels over one image on one scale", "[plot]") {
  const cv::Mat image = ramp_image();
  PanelData dic = grid_4x4(0.5), sph = grid_4x4(0.25), difference = grid_4x4(0.25);
  dic.title = "DIC";
  sph.title = "SPH";
  difference.title = "DIC - SPH";
  sph.valid[15] = 0;  // facet (3, 3): no material there in the simulation
  const ColourScale scale{Colormap::diverging, -0.5, 0.5};
  PanelParams panel_params;
  panel_params.arrows_every = 0;
  const FigureParams params{.title = "stage 0", .label = "vx", .units = "m/s"};
  const cv::Mat figure = render_figure(image, {dic, sph, difference}, scale, panel_params, params);
  REQUIRE(figure.size() == figure_size(image.size(), 3, params));
  const cv::Mat base = display_image(image, panel_params.stretch_percent);
  const auto at = [&](int panel, int x, int y) {
    return figure.at<cv::Vec3b>(params.title_height + y, params.margin + panel * 72 + x);
  };
  // Away from the panel titles: each panel is its own field blended over the same image.
  CHECK(max_channel_difference(at(0, 40, 40), expected_blend(base.at<cv::Vec3b>(40, 40),
                                                             scale.colour(0.5), 0.6)) <= 1);
  CHECK(max_channel_difference(at(1, 40, 40), expected_blend(base.at<cv::Vec3b>(40, 40),
                                                             scale.colour(0.25), 0.6)) <= 1);
  CHECK(at(1, 5, 30) != at(0, 5, 30));
  // The SPH panel's facet (3, 3) is transparent.
  CHECK(at(1, 60, 60) == base.at<cv::Vec3b>(60, 60));
  CHECK(at(0, 60, 60) != base.at<cv::Vec3b>(60, 60));
}

TEST_CASE("tick values are round numbers inside the limits", "[plot]") {
  const auto tenths = tick_values(0, 1, 5);
  REQUIRE(tenths.size() == 6);
  for (std::size_t k = 0; k < 6; ++k)
    CHECK(tenths[k] == Approx(0.2 * static_cast<double>(k)).margin(1e-12));
  const auto ticks = tick_values(-0.0031, 0.0031, 5);
  REQUIRE(ticks.size() == 3);  // step 0.002: the round step nearest to (range / 4)
  CHECK(ticks[1] == 0.0);
  CHECK(ticks.front() == Approx(-0.002));
  CHECK(ticks.back() == Approx(0.002));
}

TEST_CASE("bad plot parameters are configuration errors", "[plot]") {
  CHECK_THROWS_AS(colormap_from_name("jet"), ConfigError);
  CHECK(colormap_from_name("inferno") == Colormap::inferno);
  CHECK(colormap_name(Colormap::diverging) == "diverging");
  PanelParams params;
  params.alpha = 1.5;
  CHECK_THROWS_AS(validate(params), ConfigError);
  params.alpha = 0.5;
  params.arrows_every = -1;
  CHECK_THROWS_AS(validate(params), ConfigError);
}

TEST_CASE("a tracked field is drawn where the material went, cells deformed by F", "[plot]") {
  const cv::Mat image = ramp_image();
  PanelData data = grid_4x4(1.0);
  const std::size_t n = data.values.size();
  // Every facet moved 8 px right; facet 5 (ix 1, iy 1) sheared: F = (1 0.5; 0 1).
  data.x.resize(n);
  data.y.resize(n);
  data.fxx.assign(n, 1.0);
  data.fxy.assign(n, 0.0);
  data.fyx.assign(n, 0.0);
  data.fyy.assign(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    data.x[i] = 7.5 + 16.0 * static_cast<double>(i % 4) + 8.0;
    data.y[i] = 7.5 + 16.0 * static_cast<double>(i / 4);
  }
  data.valid.assign(n, 0);
  data.valid[5] = 1;
  data.fxy[5] = 0.5;
  const ColourScale scale{Colormap::viridis, 0.0, 1.0};
  PanelParams params;
  params.alpha = 1.0;
  params.arrows_every = 0;
  params.stretch_percent = 0;
  const cv::Mat base = display_image(image, 0);
  const cv::Mat panel = render_field_panel(image, data, scale, params);
  const cv::Vec3b top = colormap_lut(Colormap::viridis).back();
  // The cell centre (31.5, 23.5): the facet's new position. Its sheared cell leans right
  // with y: at the bottom row (y 30) it covers x = 31.5 + 0.5 * 6.5 +- 8.
  CHECK(panel.at<cv::Vec3b>(23, 31) == top);
  CHECK(panel.at<cv::Vec3b>(30, 41) == top);
  CHECK(panel.at<cv::Vec3b>(30, 25) == base.at<cv::Vec3b>(30, 25));
  // The old, undeformed position of the cell is the image.
  CHECK(panel.at<cv::Vec3b>(23, 17) == base.at<cv::Vec3b>(23, 17));
  // Lost facets (not valid, or no finite position) draw nothing.
  data.x[5] = std::nan("");
  const cv::Mat none = render_field_panel(image, data, scale, params);
  CHECK(cv::norm(none, base, cv::NORM_INF) == 0);
}

TEST_CASE("tick labels stay distinct and true to their values on narrow ranges", "[plot]") {
  CHECK(tick_label(0.25, 0.05) == "0.25");
  CHECK(tick_label(1.0002, 1e-4) == "1.0002");
  CHECK(tick_label(-0.002, 0.002) == "-0.002");
  CHECK(tick_label(1500000, 200) == "1.5000e+06");
  const auto narrow = tick_labels(tick_values(1.0001, 1.0005, 5));
  CHECK(narrow == std::vector<std::string>{"1.0001", "1.0002", "1.0003", "1.0004", "1.0005"});
  // Ranges that once labelled every tick alike ("1", "1", ...).
  const std::vector<std::pair<double, double>> ranges{
      {1.0001, 1.0005},  {0.30001, 0.30009}, {12345.61, 12345.69}, {-2e-8, 3e-8},
      {1.5e6, 1.5004e6}, {0.0199, 0.0201},   {-0.3, 0.3},          {7.0, 7.000003}};
  for (const auto& [lower, upper] : ranges) {
    const auto ticks = tick_values(lower, upper, 5);
    const auto labels = tick_labels(ticks);
    INFO(lower << " .. " << upper);
    REQUIRE(ticks.size() >= 2);
    REQUIRE(labels.size() == ticks.size());
    const double step = ticks[1] - ticks[0];
    for (std::size_t k = 0; k < ticks.size(); ++k) {
      INFO(labels[k]);
      // The label reads back as its tick, to well within half a step.
      CHECK(std::abs(std::stod(labels[k]) - ticks[k]) < 0.01 * step);
      if (k > 0)
        CHECK(labels[k] != labels[k - 1]);
    }
  }
}

TEST_CASE("percentile limits follow the spread of a difference field, not its outliers", "[plot]") {
  // |values| = 1 .. 100, a NaN and an invalid entry ignored: the 98th percentile is at
  // rank 0.98 * 99 = 97.02 of the sorted magnitudes, 98.02.
  std::vector<double> values;
  for (int k = 1; k <= 100; ++k)
    values.push_back(k % 2 ? -k : k);
  values.push_back(std::nan(""));
  values.push_back(1e9);
  std::vector<std::uint8_t> valid(values.size(), 1);
  valid.back() = 0;
  CHECK(magnitude_percentile(values, valid, 98) == Approx(98.02).epsilon(1e-12));
  CHECK(magnitude_percentile(values, valid, 100) == Approx(100));
  CHECK(magnitude_percentile(values, valid, 0) == Approx(1));
  CHECK(std::isnan(magnitude_percentile({}, {}, 98)));

  // A difference field of 990 values evenly over [-0.05, 0.05] m/s and 10 outliers of
  // +-0.3 m/s: the 98th percentile (rank 979.02 of 1000) is among the even ones,
  // 0.05 * (979.02 - 484.5) / 494.5 ~ 0.0494 (the |value| grid runs 0 .. 0.05 in steps
  // of 0.1/989, two entries per step), where the maximum would be 0.3.
  std::vector<double> differences;
  for (int k = 0; k < 990; ++k)
    differences.push_back(-0.05 + 0.1 * k / 989.0);
  for (int k = 0; k < 10; ++k)
    differences.push_back(k % 2 ? 0.3 : -0.3);
  const double limit =
      magnitude_percentile(differences, std::vector<std::uint8_t>(differences.size(), 1), 98);
  CHECK(limit == Approx(0.0494).margin(3e-4));
  CHECK(round_length(7.3) == 5);
  CHECK(round_length(0.034) == Approx(0.02));
  CHECK(round_length(1.0) == 1);
  CHECK(round_length(0) == 0);
}

TEST_CASE("axes in object units along the left and bottom edges, and a scale bar", "[plot]") {
  const ColourScale scale{Colormap::viridis, 0, 1};
  const cv::Mat panel(100, 200, CV_8UC3, cv::Scalar(128, 128, 128));
  FigureParams params{.title = "", .label = "|v|", .units = "m/s"};
  params.axes =
      PanelAxes{.units_per_px = 0.1, .origin_x = 0, .origin_y = 100, .y_up = true, .unit = "mm"};
  const cv::Mat figure = compose_figure({panel}, scale, params);
  CHECK(figure.size() == figure_size({200, 100}, 1, params));
  CHECK(figure.size() == cv::Size(8 + 64 + 200 + 8 + 120, 30 + 100 + 38));
  const cv::Point o = panel_origin({200, 100}, 0, params);
  CHECK(o == cv::Point(8 + 64, 30));
  // Without axes the layout is as before.
  CHECK(panel_origin({200, 100}, 1, FigureParams{}) == cv::Point(8 + 200 + 8, 30));
  const auto dark = [&](const cv::Rect& r) {
    cv::Mat grey;
    cv::cvtColor(figure(r), grey, cv::COLOR_BGR2GRAY);
    return cv::countNonZero(grey < 100);
  };
  // Tick labels x = 0, 5, 10, 15 mm under the panel; y = 2, 4, ..., 10 mm left of it.
  CHECK(dark(cv::Rect(o.x, o.y + 101, 200, 20)) > 60);
  CHECK(dark(cv::Rect(8, o.y, 60, 100)) > 60);
  // A tick mark under x = 10 mm (pixel column 100), none halfway between two ticks.
  CHECK(dark(cv::Rect(o.x + 100, o.y + 101, 1, 3)) == 3);
  CHECK(dark(cv::Rect(o.x + 75, o.y + 101, 1, 3)) == 0);
  // The scale bar: 5 mm (a quarter of the 20 mm width rounded down to 1, 2, 5 x 10^k)
  // = 50 px of black in the panel's lower-right corner.
  int longest = 0;
  for (int y = o.y + 60; y < o.y + 100; ++y) {
    int run = 0;
    for (int x = o.x + 100; x < o.x + 200; ++x) {
      run = figure.at<cv::Vec3b>(y, x) == cv::Vec3b(0, 0, 0) ? run + 1 : 0;
      longest = std::max(longest, run);
    }
  }
  CHECK(longest == 50);
  // Printed limits: a second heading line in the colour bar.
  params.print_limits = true;
  const ColourBar bar = render_colour_bar({Colormap::diverging, -0.0213, 0.0213}, 100, params);
  CHECK(bar.ramp.y == 36);
}
