#include "grainflow/dic/vector_figure.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"

#ifdef GRAINFLOW_HAVE_CAIRO
#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#endif

namespace grainflow::dic {

std::optional<VectorFormat> vector_format(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (auto& ch : ext)
    ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext == ".svg")
    return VectorFormat::svg;
  if (ext == ".pdf")
    return VectorFormat::pdf;
  return std::nullopt;
}

std::string vector_figures_missing(const std::filesystem::path& path) {
  std::string text = "'";  // appended: "'" + std::string&& trips GCC 12's -Wrestrict
  text += path.string();
  text += "': this grainflow was built without cairo, so it writes pictures as .png only "
          "(for .svg and .pdf, install libcairo2-dev and configure with -DGRAINFLOW_CAIRO=ON)";
  return text;
}

VectorPanel field_vector_panel(const cv::Mat& image, const PanelData& data,
                               const ColourScale& scale, const PanelParams& params,
                               cv::Size size_if_empty) {
  VectorPanel panel;
  panel.raster = render_field_underlay(image, data, scale, params, size_if_empty);
  panel.size = panel.raster.size();
  panel.title = data.title;
  panel.font_scale = params.font_scale;
  for (const auto& outline : facet_outlines(data, params)) {
    VectorPanel::Line line{{outline.begin(), outline.end()}, params.arrow_colour, 1};
    line.points.push_back(outline.front());
    panel.lines.push_back(std::move(line));
  }
  const std::vector<PanelArrow> arrows = panel_arrows(data, params);
  // Halos first for every arrow, so that no halo covers a neighbouring arrow (as in the PNG).
  for (int pass = 0; pass < 2; ++pass) {
    for (const PanelArrow& arrow : arrows) {
      for (auto& stroke : arrow_strokes(arrow)) {
        panel.lines.push_back({std::move(stroke),
                               pass == 0 ? params.arrow_halo : params.arrow_colour,
                               pass == 0 ? 3.0 : 1.0});
      }
    }
  }
  return panel;
}

VectorPanel line_vector_panel(const std::vector<LineSeries>& series, const LineView& view,
                              double line_width, double font_scale) {
  VectorPanel panel;
  panel.size = view.size;
  panel.font_scale = font_scale;
  for (LineRun& run : line_runs(series, view))
    panel.lines.push_back({std::move(run.points), series_colour(run.series), line_width});
  for (std::size_t k = 0; k < series.size(); ++k)
    panel.legend.push_back({series[k].name, series_colour(k), line_width});
  return panel;
}

void write_vector_figure(const std::filesystem::path& path, const std::vector<VectorPanel>& panels,
                         const ColourScale& scale, const FigureParams& params) {
  if (panels.empty())
    throw std::invalid_argument("write_vector_figure: no panel");
  write_vector_page(path, figure_size(panels.front().size, static_cast<int>(panels.size()), params),
                    {{panels, scale, params, {0, 0}}});
}

#ifndef GRAINFLOW_HAVE_CAIRO

bool vector_figures_available() {
  return false;
}

void write_vector_page(const std::filesystem::path& path, cv::Size,
                       const std::vector<VectorFigure>&, const std::vector<VectorText>&) {
  throw ConfigError(vector_figures_missing(path));
}

#else

bool vector_figures_available() {
  return true;
}

namespace {

// Hershey simplex at font_scale s is about as tall as a sans-serif face of 24 s points.
constexpr double kPointsPerFontScale = 24.0;

struct CairoDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};

void set_colour(cairo_t* cr, const cv::Vec3b& bgr) {
  cairo_set_source_rgb(cr, bgr[2] / 255.0, bgr[1] / 255.0, bgr[0] / 255.0);
}

double text_width(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

void show_text(cairo_t* cr, const std::string& text, double x, double baseline) {
  cairo_move_to(cr, x, baseline);
  cairo_show_text(cr, text.c_str());
}

void line(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  cairo_stroke(cr);
}

// render_field_panel()'s title box in vector form: the text in a white box in the corner.
void draw_panel_title(cairo_t* cr, const VectorPanel& panel) {
  cairo_set_font_size(cr, panel.font_scale * kPointsPerFontScale);
  cairo_text_extents_t text;
  cairo_text_extents(cr, panel.title.c_str(), &text);
  cairo_font_extents_t font;
  cairo_font_extents(cr, &font);
  const double height = -text.y_bearing;
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, 0, 0, text.x_advance + 8, height + font.descent + 8);
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  show_text(cr, panel.title, 4, 4 + height);
}

// render_line_panel()'s legend in vector form: a swatch and the name per line, in a box in
// the upper-right corner, left out where the panel is too small for it.
void draw_legend(cairo_t* cr, const VectorPanel& panel) {
  cairo_set_font_size(cr, 0.8 * panel.font_scale * kPointsPerFontScale);
  double width = 0;
  for (const auto& entry : panel.legend)
    width = std::max(width, text_width(cr, entry.name));
  cairo_font_extents_t font;
  cairo_font_extents(cr, &font);
  const double row = font.ascent + 8;
  const double box_x = panel.size.width - width - 44, box_y = 6, box_w = width + 38;
  const double box_h = static_cast<double>(panel.legend.size()) * row + 6;
  if (box_x <= 0 || box_y + box_h >= panel.size.height)
    return;
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, box_x, box_y, box_w, box_h);
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 160 / 255.0, 160 / 255.0, 160 / 255.0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, box_x + 0.5, box_y + 0.5, box_w - 1, box_h - 1);
  cairo_stroke(cr);
  for (std::size_t k = 0; k < panel.legend.size(); ++k) {
    const auto& entry = panel.legend[k];
    const double y = box_y + 4 + static_cast<double>(k) * row + 0.5 * row;
    set_colour(cr, entry.colour);
    cairo_set_line_width(cr, entry.width);
    line(cr, box_x + 6, y, box_x + 26, y);
    cairo_set_source_rgb(cr, 0, 0, 0);
    show_text(cr, entry.name, box_x + 32, y + 0.35 * font.ascent);
  }
}

void draw_panel(cairo_t* cr, const VectorPanel& panel, cv::Point origin) {
  cairo_save(cr);
  cairo_rectangle(cr, origin.x, origin.y, panel.size.width, panel.size.height);
  cairo_clip(cr);
  set_colour(cr, panel.background);
  cairo_paint(cr);
  cairo_translate(cr, origin.x, origin.y);
  if (!panel.raster.empty()) {
    // The pixels go into memory cairo owns: the pattern that paints them lives on in
    // cairo's state (and in the vector surface's snapshot) after this block.
    std::unique_ptr<cairo_surface_t, CairoDeleter> image(
        cairo_image_surface_create(CAIRO_FORMAT_RGB24, panel.raster.cols, panel.raster.rows));
    if (cairo_surface_status(image.get()) != CAIRO_STATUS_SUCCESS)
      throw OutputError("cannot make a picture of " + std::to_string(panel.raster.cols) + " x " +
                        std::to_string(panel.raster.rows) + " px for the figure");
    cairo_surface_flush(image.get());
    const int stride = cairo_image_surface_get_stride(image.get());
    cv::Mat bgra(panel.raster.rows, panel.raster.cols, CV_8UC4,
                 cairo_image_surface_get_data(image.get()), static_cast<std::size_t>(stride));
    cv::cvtColor(panel.raster, bgra, cv::COLOR_BGR2BGRA);  // cairo's RGB24: B, G, R, x bytes
    cairo_surface_mark_dirty(image.get());
    cairo_set_source_surface(cr, image.get(), 0, 0);
    // Each camera pixel stays a square when zoomed in, as in the PNG.
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
    cairo_paint(cr);
  }
  // Panel coordinates are pixel centres: pixel i spans [i, i + 1) here.
  for (const auto& disc : panel.discs) {
    set_colour(cr, disc.colour);
    cairo_new_sub_path(cr);
    cairo_arc(cr, disc.x + 0.5, disc.y + 0.5, disc.radius, 0, 2 * std::numbers::pi);
    cairo_fill(cr);
  }
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (const auto& polyline : panel.lines) {
    if (polyline.points.size() < 2)
      continue;
    set_colour(cr, polyline.colour);
    cairo_set_line_width(cr, polyline.width);
    cairo_move_to(cr, polyline.points[0].x + 0.5, polyline.points[0].y + 0.5);
    for (std::size_t k = 1; k < polyline.points.size(); ++k)
      cairo_line_to(cr, polyline.points[k].x + 0.5, polyline.points[k].y + 0.5);
    cairo_stroke(cr);
  }
  if (!panel.title.empty())
    draw_panel_title(cr, panel);
  if (!panel.legend.empty())
    draw_legend(cr, panel);
  cairo_restore(cr);
}

// The raster draw_axes() in vector form: the same ticks at the same pixels.
void draw_axes(cairo_t* cr, cv::Size panel, int panel_count, const FigureParams& params) {
  const AxisMarks marks = axis_marks(*params.axes, panel);
  const double label_size = 0.8 * params.font_scale * kPointsPerFontScale;
  set_colour(cr, params.text_colour);
  cairo_set_line_width(cr, 1);
  cairo_set_font_size(cr, label_size);
  for (int k = 0; k < panel_count; ++k) {
    const cv::Point o = panel_origin(panel, k, params);
    const double bottom = o.y + panel.height;
    cairo_rectangle(cr, o.x - 0.5, o.y - 0.5, panel.width + 1, panel.height + 1);
    cairo_stroke(cr);
    for (const AxisTick& tick : marks.x) {
      const double x = o.x + tick.px + 0.5;
      line(cr, x, bottom, x, bottom + 5);
      show_text(cr, tick.label, x - 0.5 * text_width(cr, tick.label),
                bottom + 7 + label_size * 0.75);
    }
    show_text(cr, marks.x_name, o.x + 0.5 * (panel.width - text_width(cr, marks.x_name)),
              bottom + params.axis_bottom - 6);
  }

  const cv::Point o = panel_origin(panel, 0, params);
  for (const AxisTick& tick : marks.y) {
    const double y = o.y + tick.px + 0.5;
    line(cr, o.x - 5, y, o.x, y);
    show_text(cr, tick.label, o.x - 7 - text_width(cr, tick.label), y + 0.35 * label_size);
  }
  cairo_save(cr);
  cairo_translate(cr, o.x - params.axis_left + 2 + 0.8 * label_size,
                  o.y + 0.5 * (panel.height + text_width(cr, marks.y_name)));
  cairo_rotate(cr, -0.5 * std::numbers::pi);
  show_text(cr, marks.y_name, 0, 0);
  cairo_restore(cr);

  if (marks.bar_px > 0) {
    const double bar = marks.bar_px;
    const double label_w = text_width(cr, marks.bar_label);
    const double box_w = std::max(bar, label_w) + 12, box_h = 0.75 * label_size + 18;
    const double bx = o.x + panel.width - box_w - 6, by = o.y + panel.height - box_h - 6;
    if (bx > o.x && by > o.y) {
      cairo_set_source_rgb(cr, 1, 1, 1);
      cairo_rectangle(cr, bx, by, box_w, box_h);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      const double x1 = bx + box_w - 6, y = by + box_h - 6;
      cairo_rectangle(cr, x1 - bar, y - 2, bar, 4);
      cairo_fill(cr);
      show_text(cr, marks.bar_label, x1 - 0.5 * bar - 0.5 * label_w, y - 6);
      set_colour(cr, params.text_colour);
    }
  }
}

// render_colour_bar() in vector form, its top-left corner at `at`.
void draw_colour_bar(cairo_t* cr, const ColourScale& scale, int height, const FigureParams& params,
                     cv::Point at) {
  const int header = params.print_limits ? 36 : 22, footer = 8;
  const double ramp_x = at.x + 6, ramp_y = at.y + header;
  const double ramp_h = std::max(2, height - header - footer);
  if (header + ramp_h > height)
    return;
  const double font = params.font_scale * kPointsPerFontScale;
  set_colour(cr, params.text_colour);
  std::string heading = params.label;
  if (!params.units.empty())
    heading += (heading.empty() ? "[" : " [") + params.units + "]";
  double heading_size = font;
  cairo_set_font_size(cr, heading_size);
  while (heading_size > 0.3 * kPointsPerFontScale &&
         text_width(cr, heading) > params.colour_bar_area - 4) {
    heading_size -= 0.05 * kPointsPerFontScale;
    cairo_set_font_size(cr, heading_size);
  }
  show_text(cr, heading, at.x + 2, at.y + (params.print_limits ? 14 : header - 8));
  cairo_set_font_size(cr, 0.8 * font);
  if (params.print_limits) {
    const std::string limits = colour_bar_limits(scale);
    show_text(cr, limits, at.x + 2, at.y + header - 8);
  }

  // The ramp as a gradient through every colour of the map, the upper limit on top.
  const auto& lut = colormap_lut(scale.map);
  cairo_pattern_t* ramp = cairo_pattern_create_linear(0, ramp_y + ramp_h, 0, ramp_y);
  for (std::size_t i = 0; i < lut.size(); ++i) {
    cairo_pattern_add_color_stop_rgb(ramp,
                                     static_cast<double>(i) / static_cast<double>(lut.size() - 1),
                                     lut[i][2] / 255.0, lut[i][1] / 255.0, lut[i][0] / 255.0);
  }
  cairo_rectangle(cr, ramp_x, ramp_y, params.colour_bar_width, ramp_h);
  cairo_set_source(cr, ramp);
  cairo_fill(cr);
  cairo_pattern_destroy(ramp);
  set_colour(cr, params.text_colour);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, ramp_x - 0.5, ramp_y - 0.5, params.colour_bar_width + 1, ramp_h + 1);
  cairo_stroke(cr);

  const auto ticks = tick_values(scale.lower, scale.upper, params.ticks);
  const auto labels = tick_labels(ticks);
  for (std::size_t k = 0; k < ticks.size(); ++k) {
    const double t = (ticks[k] - scale.lower) / (scale.upper - scale.lower);
    const double row = ramp_y + std::round((1.0 - t) * (ramp_h - 1)) + 0.5;
    const double x = ramp_x + params.colour_bar_width + 1;
    line(cr, x, row, x + 4, row);
    show_text(cr, labels[k], x + 7, row + 0.3 * font);
  }
}

cairo_status_t write_to_file(void* closure, const unsigned char* data, unsigned int length) {
  auto* file = static_cast<std::FILE*>(closure);
  return std::fwrite(data, 1, length, file) == length ? CAIRO_STATUS_SUCCESS
                                                      : CAIRO_STATUS_WRITE_ERROR;
}

}  // namespace

namespace {

void check_figure(const VectorFigure& figure) {
  validate(figure.params);
  if (figure.panels.empty())
    throw std::invalid_argument("write_vector_page: a figure without panels");
  const cv::Size panel = figure.panels.front().size;
  for (const auto& p : figure.panels) {
    if (p.size != panel ||
        (!p.raster.empty() && (p.raster.size() != panel || p.raster.type() != CV_8UC3)))
      throw std::invalid_argument(
          "write_vector_page: a figure's panels must all be of one size (BGR rasters)");
  }
}

void draw_figure(cairo_t* cr, const VectorFigure& figure) {
  const FigureParams& params = figure.params;
  const cv::Size panel = figure.panels.front().size;
  const int n = static_cast<int>(figure.panels.size());
  const cv::Size size = figure_size(panel, n, params);
  cairo_save(cr);
  cairo_translate(cr, figure.at.x, figure.at.y);
  set_colour(cr, params.background);
  cairo_rectangle(cr, 0, 0, size.width, size.height);
  cairo_fill(cr);
  for (int k = 0; k < n; ++k)
    draw_panel(cr, figure.panels[static_cast<std::size_t>(k)], panel_origin(panel, k, params));
  if (!params.title.empty()) {
    set_colour(cr, params.text_colour);
    cairo_set_font_size(cr, params.font_scale * kPointsPerFontScale);
    show_text(cr, params.title, params.margin, params.title_height - 9);
  }
  if (params.axes)
    draw_axes(cr, panel, n, params);
  if (params.colour_bar)
    draw_colour_bar(cr, figure.scale, panel.height, params, panel_origin(panel, n, params));
  cairo_restore(cr);
}

}  // namespace

void write_vector_page(const std::filesystem::path& path, cv::Size size,
                       const std::vector<VectorFigure>& figures,
                       const std::vector<VectorText>& texts) {
  const auto format = vector_format(path);
  if (!format)
    throw ConfigError("'" + path.string() + "': vector figures are written as .svg or .pdf");
  if (figures.empty())
    throw std::invalid_argument("write_vector_page: no figure");
  for (const auto& figure : figures)
    check_figure(figure);

  AtomicOutput out(path);
  std::FILE* file = std::fopen(out.temp_path().string().c_str(), "wb");
  if (!file)
    throw OutputError("cannot write " + path.string());
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  {
    std::unique_ptr<cairo_surface_t, CairoDeleter> surface(
        *format == VectorFormat::svg
            ? cairo_svg_surface_create_for_stream(write_to_file, file, size.width, size.height)
            : cairo_pdf_surface_create_for_stream(write_to_file, file, size.width, size.height));
    std::unique_ptr<cairo_t, CairoDeleter> cr(cairo_create(surface.get()));
    cairo_select_font_face(cr.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           CAIRO_FONT_WEIGHT_NORMAL);
    set_colour(cr.get(), figures.front().params.background);
    cairo_paint(cr.get());
    for (const auto& figure : figures)
      draw_figure(cr.get(), figure);
    for (const auto& text : texts) {
      set_colour(cr.get(), figures.front().params.text_colour);
      cairo_set_font_size(cr.get(), text.font_scale * kPointsPerFontScale);
      show_text(cr.get(), text.text, text.baseline.x, text.baseline.y);
    }
    status = cairo_status(cr.get());
    cairo_surface_finish(surface.get());
    if (status == CAIRO_STATUS_SUCCESS)
      status = cairo_surface_status(surface.get());
  }
  const bool closed = std::fclose(file) == 0;
  if (status != CAIRO_STATUS_SUCCESS || !closed) {
    throw OutputError("cannot write " + path.string() + ": " +
                      (closed ? cairo_status_to_string(status) : "write failed"));
  }
  out.commit();
}

#endif

}  // namespace grainflow::dic
