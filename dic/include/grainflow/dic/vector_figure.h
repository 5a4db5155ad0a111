#pragma once
// Figures as vector files, SVG or PDF through cairo, in the layout of compose_figure()
// (plot.h): the same figure_size() and panel_origin(), title line, axes with the same
// ticks and labels, scale bar and colour bar, one picture pixel = one point. Text,
// lines, arrows, discs, a line plot's curves and legend and the colour bar are vector
// paths that stay sharp at any zoom; only what is a picture by nature (a camera image
// under its colour map) is embedded as a raster of the panel's size.
//
// Built only where cairo is (pkg-config "cairo", CMake option GRAINFLOW_CAIRO); elsewhere
// vector_figures_available() is false and writing one is a ConfigError that names the
// option and says to write a PNG.
//
// Threading: free functions on values; no shared state.

#include <filesystem>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/plot.h"

namespace grainflow::dic {

enum class VectorFormat { svg, pdf };
// .svg or .pdf (any case), else none.
std::optional<VectorFormat> vector_format(const std::filesystem::path& path);
bool vector_figures_available();
// Why a build cannot write `path` as a vector figure, for the ConfigError of a caller that
// checks before its work: names the file, cairo and the CMake option GRAINFLOW_CAIRO.
std::string vector_figures_missing(const std::filesystem::path& path);

// A panel's content in panel pixels (x right, y down): a raster underlay, then discs,
// then polylines, then the title in a white box in the top-left corner (as
// render_field_panel() writes it) and a legend of line swatches in the upper-right one
// (as render_line_panel()).
struct VectorPanel {
  cv::Size size;
  cv::Vec3b background{255, 255, 255};
  cv::Mat raster;  // BGR CV_8UC3 of `size`, or empty
  struct Disc {
    double x = 0, y = 0, radius = 1;
    cv::Vec3b colour;
  };
  std::vector<Disc> discs;
  struct Line {
    std::vector<cv::Point2d> points;
    cv::Vec3b colour{0, 0, 0};
    double width = 1;
  };
  std::vector<Line> lines;
  std::string title;
  struct LegendEntry {
    std::string name;
    cv::Vec3b colour;
    double width = 2;
  };
  std::vector<LegendEntry> legend;
  double font_scale = 0.5;  // of the title and (times 0.8) the legend, as in plot.h
};

// A field panel in vector form: render_field_underlay() as the raster, the arrows (with
// their halos) and a tracked field's facet outlines as lines, the title as text.
VectorPanel field_vector_panel(const cv::Mat& image, const PanelData& data,
                               const ColourScale& scale, const PanelParams& params,
                               cv::Size size_if_empty = {});
// A line plot's area in vector form: line_runs() as polylines, the legend as text.
VectorPanel line_vector_panel(const std::vector<LineSeries>& series, const LineView& view,
                              double line_width = 2, double font_scale = 0.5);

// One compose_figure() layout placed on a page at `at` (its top-left corner) [pt].
struct VectorFigure {
  std::vector<VectorPanel> panels;
  ColourScale scale;
  FigureParams params;
  cv::Point at{0, 0};
};
// A line of text on the page, its baseline starting at `baseline` [pt].
struct VectorText {
  std::string text;
  cv::Point2d baseline;
  double font_scale = 0.5;
};

// Writes the figure to `path` (format from its extension) through a temporary file, so a
// failure leaves nothing half-written. ConfigError for another extension or a build
// without cairo; OutputError naming the file when it cannot be written.
void write_vector_figure(const std::filesystem::path& path, const std::vector<VectorPanel>& panels,
                         const ColourScale& scale, const FigureParams& params);
// Several figures (and text lines) on one page of `size` [pt], e.g. compare's rows of
// DIC | SPH | difference maps; the same errors as write_vector_figure().
void write_vector_page(const std::filesystem::path& path, cv::Size size,
                       const std::vector<VectorFigure>& figures,
                       const std::vector<VectorText>& texts = {});

}  // namespace grainflow::dic
