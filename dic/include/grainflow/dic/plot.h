#pragma once
// Pictures of per-facet fields: the grey camera image under a semi-transparent colour
// map of one scalar (|v|, u, a strain-rate component, a DIC-minus-SPH difference), sparse
// quiver arrows, a title line and one colour bar with tick labels and units. Invalid or
// masked facets are transparent: the camera image shows through unchanged.
//
// Colour maps: perceptually uniform ones from cv::applyColorMap (viridis, inferno, magma,
// plasma, cividis) for magnitudes, and a blue-white-red diverging map (ColorBrewer RdBu
// control points with a pure white centre, Brewer 2003) for signed fields and errors,
// whose limits are made symmetric about zero so that zero is white.
//
// Panels and figures are separate steps so that several panels (DIC | SPH | difference)
// can share one colour scale and one colour bar: render_field_panel() per panel, then
// compose_figure().
//
// Images are BGR CV_8UC3 throughout (OpenCV's convention, what cv::imwrite expects).
//
// Threading: free functions on values; no shared state, safe to call from any thread.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/facet_grid.h"

namespace grainflow::dic {

enum class Colormap { viridis, inferno, magma, plasma, cividis, diverging };
Colormap colormap_from_name(const std::string& name);  // ConfigError naming the value
std::string colormap_name(Colormap map);
std::vector<std::string> colormap_names();
// Whether the map is meant for signed data (centred on zero).
bool is_diverging(Colormap map);

// The 256 BGR colours of a map, index 0 for the lower limit, 255 for the upper.
const std::vector<cv::Vec3b>& colormap_lut(Colormap map);

// A colour map with its limits: `colour(lower)` is the first LUT colour, `colour(upper)`
// the last; values outside are clamped.
struct ColourScale {
  Colormap map = Colormap::viridis;
  double lower = 0, upper = 1;
  cv::Vec3b colour(double value) const;
};

// Limits for `values` where `valid` is non-zero (finite values only): [min, max] for a
// perceptual map, [-m, m] with m = max |value| for a diverging one. Degenerate ranges
// are widened so that lower < upper. An empty selection gives [0, 1] or [-1, 1].
std::pair<double, double> automatic_limits(const std::vector<double>& values,
                                           const std::vector<std::uint8_t>& valid, Colormap map);

// Facet centres on a regular grid: facet (ix, iy) sits at (x0 + ix * step_x,
// y0 + iy * step_y) in pixels of the image it is drawn over.
struct GridGeometry {
  int nx = 0, ny = 0;
  double x0 = 0, y0 = 0;
  double step_x = 1, step_y = 1;
};
GridGeometry grid_geometry(const FacetGrid& grid);

// One panel's data, row-major nx * ny like dic::Field.
struct PanelData {
  GridGeometry grid;
  std::vector<double> values;            // the scalar shown in colour
  std::vector<std::uint8_t> valid;       // non-zero: draw this facet; zero: transparent
  std::vector<double> arrow_u, arrow_v;  // arrow vectors in image axes (v down); empty: none
  std::string title;                     // drawn in the panel's top-left corner; may be empty
  // A tracked (Lagrangian) field, drawn where the material carried it (paper A fig. 11):
  // with `x`, `y` given (current facet centres [px]) each facet's step cell is drawn as
  // the quadrilateral its deformation gradient F = (fxx fxy; fyx fyy) makes of it, and the
  // outline of every arrows_every-th facet (facet_width x facet_height px, deformed) is
  // traced; arrows start at the current centres. `grid` then only gives nx, ny and steps.
  std::vector<double> x, y, fxx, fxy, fyx, fyy;
  double facet_width = 0, facet_height = 0;
};

enum class Interpolation {
  cell,     // each facet's value fills its step cell
  bilinear  // bilinear between valid facet centres, inside the valid cells
};

struct PanelParams {
  double alpha = 0.6;  // opacity of the colour map over the image (0: image only)
  Interpolation interpolation = Interpolation::cell;
  // Contrast stretch of the grey image: the darkest and brightest `stretch_percent` % of
  // the pixels saturate (0: plain min..max).
  double stretch_percent = 0.5;
  // An arrow at every n-th valid facet in x and y (0: none); arrows shorter than 4 px
  // are left out (they would draw as blots).
  int arrows_every = 4;
  double arrow_scale = 0;  // pixels drawn per unit of arrow vector; 0: automatic
  cv::Vec3b arrow_colour{0, 0, 0};
  cv::Vec3b arrow_halo{255, 255, 255};  // a 1 px rim so arrows read on any colour
  double font_scale = 0.5;
};
// ConfigError naming the parameter for values out of range.
void validate(const PanelParams& params);

// The camera image (CV_8U, CV_16U or CV_32F grey; colour is converted to grey) as an
// 8-bit BGR picture, contrast-stretched. An empty image gives a mid-grey picture of
// `size_if_empty`.
cv::Mat display_image(const cv::Mat& image, double stretch_percent, cv::Size size_if_empty = {});

// The arrow scale that automatic arrow_scale picks: the longest drawn arrow spans 0.9 of
// the distance between two drawn arrows.
double automatic_arrow_scale(const PanelData& data, int arrows_every);

// The picture of one panel, the size of `image` (or `size_if_empty` for no image):
// display_image(image) with the colour map blended in where facets are valid, then the
// arrows of valid facets, then the panel title.
cv::Mat render_field_panel(const cv::Mat& image, const PanelData& data, const ColourScale& scale,
                           const PanelParams& params, cv::Size size_if_empty = {});
// The picture under what render_field_panel() draws on top: the image and the colour map
// only (no arrows, outlines or title), for a vector figure that draws those as lines.
cv::Mat render_field_underlay(const cv::Mat& image, const PanelData& data, const ColourScale& scale,
                              const PanelParams& params, cv::Size size_if_empty = {});

// What render_field_panel() draws over the colour map, in panel pixels, shared by the
// raster and the vector figure: the arrows (from the facet centre to its tip; `tip` is
// the head's length as a fraction of the arrow's), each drawn as arrow_strokes() (the
// shaft, then the head's two strokes through the tip, as cv::arrowedLine draws them),
// and a tracked field's traced facet outlines (closed quadrilaterals).
struct PanelArrow {
  cv::Point2d from, to;
  double tip = 0.3;
};
std::vector<PanelArrow> panel_arrows(const PanelData& data, const PanelParams& params);
std::array<std::vector<cv::Point2d>, 2> arrow_strokes(const PanelArrow& arrow);
std::vector<std::array<cv::Point2d, 4>> facet_outlines(const PanelData& data,
                                                       const PanelParams& params);

// Axes along the left and bottom edges of a figure's panels, in object units: image pixel
// (x, y) lies at ((x - origin_x) * units_per_px, (y - origin_y) * units_per_px), the
// second negated where y points up. `unit` names the units ("mm", or "px" for an
// unscaled result with units_per_px = 1).
struct PanelAxes {
  double units_per_px = 1;
  double origin_x = 0, origin_y = 0;  // [px] where the object's origin is
  bool y_up = false;
  std::string unit = "px";
  int ticks = 5;          // about this many tick labels per axis
  bool scale_bar = true;  // a bar of round length in the first panel's lower-right corner
  // Line plots, whose axes are different quantities: y's own scale and unit (0 and
  // empty: those of x; the scale bar is then left out) and the axes' names.
  double y_units_per_px = 0;
  std::string y_unit{};
  std::string x_name = "x", y_name = "y";
};
void validate(const PanelAxes& axes);

struct FigureParams {
  std::string title;          // the line above the panels ("stage 12, t = 3.1 ms")
  std::string label;          // quantity shown, for the colour bar ("|v|")
  std::string units;          // its units ("m/s")
  int title_height = 30;      // [px]
  int margin = 8;             // around the figure and between panels [px]
  int colour_bar_area = 120;  // width of the colour bar with its labels [px]
  int colour_bar_width = 18;  // width of the colour ramp itself [px]
  int ticks = 5;              // about this many tick labels
  double font_scale = 0.5;
  cv::Vec3b background{255, 255, 255};
  cv::Vec3b text_colour{0, 0, 0};
  // With axes: tick labels left of the first panel and under every panel, in these
  // extra strips; without them a figure is as before.
  std::optional<PanelAxes> axes{};
  int axis_left = 64;    // [px] strip left of the first panel
  int axis_bottom = 38;  // [px] strip under the panels (instead of the margin)
  // Print the colour limits themselves under the colour bar's heading ("limits +-0.021"),
  // for limits that are not round numbers (the ticks then do not reach them).
  bool print_limits = false;
  bool colour_bar = true;  // false: no colour bar, 24 px right of the panels (line plots)
};
void validate(const FigureParams& params);

struct ColourBar {
  cv::Mat image;  // BGR, colour_bar_area wide
  cv::Rect ramp;  // the colour ramp inside it: top row is the upper limit, bottom the lower
};
// A vertical colour bar of `height` pixels: "label [units]" on top, the ramp, tick marks
// and labels at round values between the limits.
ColourBar render_colour_bar(const ColourScale& scale, int height, const FigureParams& params);

// Round tick values inside [lower, upper], about `count` of them: multiples of a step of
// 1, 2 or 5 times a power of ten.
std::vector<double> tick_values(double lower, double upper, int count);
// A tick's label with the decimals its step needs, so that the labels of neighbouring
// ticks differ however narrow the range ("1.0001", "1.0002"; exponent form only for
// magnitudes of a million and more or steps below 1e-6).
std::string tick_label(double value, double step);
// The labels of tick_values(), from their spacing.
std::vector<std::string> tick_labels(const std::vector<double>& ticks);

// The `percent` percentile of |value| over the finite values where `valid` is non-zero,
// linear between order statistics (rank percent/100 * (n - 1), as numpy's default);
// NaN for an empty selection. Symmetric limits +-m from it follow the spread of a
// difference field rather than its few largest outliers.
double magnitude_percentile(const std::vector<double>& values,
                            const std::vector<std::uint8_t>& valid, double percent);

// A round length (1, 2 or 5 times a power of ten) no longer than `at_most`; 0 for
// at_most <= 0.
double round_length(double at_most);

// What a panel's axes show, for the raster and the vector figure alike: the ticks inside
// the panel (pixels from its left or top edge) with their labels, the axis names with
// their units, and the scale bar (bar_px 0: none; only where x and y share a scale).
struct AxisTick {
  int px = 0;
  std::string label;
};
struct AxisMarks {
  std::vector<AxisTick> x, y;
  std::string x_name, y_name;  // "name [unit]"
  int bar_px = 0;
  std::string bar_label;  // "5 mm"
};
AxisMarks axis_marks(const PanelAxes& axes, cv::Size panel);

// The colour bar's limits line, for the raster and the vector figure alike: "limits +-u"
// for a diverging map centred on zero, else "limits lo, hi".
std::string colour_bar_limits(const ColourScale& scale);

// Panels side by side (all the same size) under the title line, one colour bar on the
// right. Size: width  = margin [+ axis_left] + n * panel_width + (n - 1) * margin + margin
//                       + colour_bar_area,
//              height = title_height + panel_height + (axes ? axis_bottom : margin).
// With axes, tick marks and labels run along the first panel's left edge and every
// panel's bottom edge, and the first panel holds a scale bar.
cv::Mat compose_figure(const std::vector<cv::Mat>& panels, const ColourScale& scale,
                       const FigureParams& params);
cv::Size figure_size(cv::Size panel, int panel_count, const FigureParams& params);
// Where panel k's top-left pixel sits in the figure.
cv::Point panel_origin(cv::Size panel, int k, const FigureParams& params);

// Every panel drawn over the same camera image on one colour scale, then composed: the
// DIC | SPH | difference maps of a comparison, or a single panel. Each PanelData's
// title labels its panel.
cv::Mat render_figure(const cv::Mat& image, const std::vector<PanelData>& panels,
                      const ColourScale& scale, const PanelParams& panel_params,
                      const FigureParams& figure_params, cv::Size size_if_empty = {});

// Line plots of series over a common x (a run's time series): one polyline per series in
// its own colour, a legend of their names in the upper-right corner, axes in the data's
// units. NaN values break a line.
struct LineSeries {
  std::string name;
  std::vector<double> x, y;
};
// The plot area: data limits widened to round ticks, and pixels.
struct LineView {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  cv::Size size{640, 360};
  cv::Point2d pixel(double x, double y) const {
    return {(x - x0) / (x1 - x0) * (size.width - 1), (y1 - y) / (y1 - y0) * (size.height - 1)};
  }
};
// Limits over the finite points of all series; a flat series gets a range around it.
LineView fit_line_view(const std::vector<LineSeries>& series, cv::Size size);
// Series k's colour: the colour-blind-safe palette of Okabe & Ito (2008), in turn.
cv::Vec3b series_colour(std::size_t k);
// The polylines of the series in the view's pixels, one per stretch between NaNs (of at
// least two points), for the raster and the vector plot alike.
struct LineRun {
  std::size_t series = 0;  // index into the series, for series_colour()
  std::vector<cv::Point2d> points;
};
std::vector<LineRun> line_runs(const std::vector<LineSeries>& series, const LineView& view);
cv::Mat render_line_panel(const std::vector<LineSeries>& series, const LineView& view,
                          double line_width = 2, double font_scale = 0.5);
// Axes for a panel drawn through `view`.
PanelAxes line_axes(const LineView& view, const std::string& x_name, const std::string& x_unit,
                    const std::string& y_name, const std::string& y_unit);

}  // namespace grainflow::dic
