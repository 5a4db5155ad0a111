#pragma once
// Figures as vector files, SVG or PDF through cairo, in the layout of compose_figure()
// (plot.h): the same figure_size() and panel_origin(), title line, axes with the same
// ticks and labels, scale bar and colour bar, one picture pixel = one point. Text,
// lines, discs and the colour bar stay sharp at any zoom; what is a picture by nature (a
// camera image under its colour map) is embedded as a raster of the panel's size.
//
// Built only where cairo is (pkg-config "cairo"); elsewhere vector_figures_available()
// is false and write_vector_figure() is a ConfigError that says to write a PNG.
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

// A panel's content in panel pixels (x right, y down): a raster underlay, then discs,
// then polylines.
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
};

// Writes the figure to `path` (format from its extension) through a temporary file, so a
// failure leaves nothing half-written. ConfigError for another extension or a build
// without cairo; OutputError naming the file when it cannot be written.
void write_vector_figure(const std::filesystem::path& path, const std::vector<VectorPanel>& panels,
                         const ColourScale& scale, const FigureParams& params);

}  // namespace grainflow::dic
