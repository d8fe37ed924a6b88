// Figures. A Figure is data (series, markers, shaded regions, reference lines) with axis
// labels that carry units; render() draws it through gnuplot (driven by a pipe with a
// generated script and inline data) into SVG, PNG, PDF or EPS, chosen by the output's extension.
// gnuplot is the reference plotting tool here: well kept, in Debian (gnuplot-nox), with
// publication-quality SVG and cairo PNG terminals; nothing to hand-write.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace afm::plot {

enum class Style { line, points, linespoints, errorbars, boxes, steps };

/// Point glyphs. A marker kind keeps its glyph in every figure (the pull-off is always a
/// diamond), whatever other markers the figure has.
enum class Shape { circle, triangle, inverted_triangle, diamond, square, filled_circle, filled_diamond };

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::vector<double> y_err;  ///< half-widths, for Style::errorbars (and boxes with bars)
  Style style = Style::line;
  std::string color;          ///< "#rrggbb"; empty: the default palette
  double width = 1.5;
  bool dashed = false;
  Shape shape = Shape::filled_circle;  ///< points, linespoints, errorbars
  double point_size = 0.6;             ///< points: gnuplot's `ps`
};

struct Marker {
  double x = 0, y = 0;
  std::string label;
  std::string color;  ///< empty: black
  Shape shape = Shape::circle;
};

/// A shaded interval of x (vertical = true) or y.
struct Band {
  double from = 0, to = 0;
  std::string label;
  std::string color = "#dddddd";
  bool vertical = true;
};

/// A reference line at x = value (vertical) or y = value.
struct RefLine {
  double value = 0;
  bool vertical = true;
  std::string label;
  std::string color = "#555555";
  bool dashed = true;
};

struct Figure {
  std::string title;
  std::string x_label;  ///< with unit, e.g. "z (nm)"; required
  std::string y_label;  ///< with unit; required
  std::vector<Series> series;
  std::vector<Marker> markers;
  std::vector<Band> bands;
  std::vector<RefLine> lines;
  std::optional<std::pair<double, double>> x_range, y_range;
  bool log_x = false, log_y = false;
  /// Categorical x axis: tick labels at x = 0, 1, 2, ... (bar charts).
  std::vector<std::string> x_categories;
  std::string key = "top right";  ///< gnuplot key position, or "off"
  /// Room around autoscaled data, as a fraction of the range on each side (markers at the
  /// extremes of the data, e.g. the pull-off minimum, are then not cut by the axis).
  double pad = 0.0;
};

/// A scalar field on a regular grid (force maps). values[iy * nx + ix]; NaN = no data.
struct HeatMap {
  std::string title, x_label, y_label, colorbar_label;
  std::size_t nx = 0, ny = 0;
  std::vector<double> values;
  double x0 = 0, y0 = 0, dx = 1, dy = 1;  ///< centre of cell (0, 0) and spacing
};

/// Several figures in a grid (rows x cols), e.g. a diagnosis before and after each step.
struct Multiplot {
  std::string title;
  std::size_t rows = 1, cols = 1;
  std::vector<Figure> panels;
};

struct RenderOptions {
  int width_px = 900;
  int height_px = 600;
  /// Text size relative to the terminal's default (svg 13 px, png 11 px, pdf/eps 10 pt);
  /// the CLI scales it with --width/--height against the figure's default size.
  double font_scale = 1.0;
};

/// Estimated width in px of `text` in a sans-serif font of `font_px` (per-character widths
/// of Helvetica, rounded up; used to lay out ticks, titles and keys).
double text_width_px(const std::string& text, double font_px);

/// Draws into `out` (.svg, .png, .pdf or .eps). Throws afm::Error when gnuplot is missing (naming the
/// package to install) or fails, InvalidArgument for an empty figure or missing labels.
void render(const Figure& fig, const std::filesystem::path& out, const RenderOptions& = {});
void render(const HeatMap& map, const std::filesystem::path& out, const RenderOptions& = {});
void render(const Multiplot& mp, const std::filesystem::path& out, const RenderOptions& = {});

/// The gnuplot script render() would run (for tests and for users who want to edit it).
std::string script(const Figure& fig, const std::filesystem::path& out, const RenderOptions& = {});
std::string script(const HeatMap& map, const std::filesystem::path& out, const RenderOptions& = {});
std::string script(const Multiplot& mp, const std::filesystem::path& out, const RenderOptions& = {});

/// Path of the gnuplot executable (AFM_GNUPLOT, else PATH), or nullopt.
std::optional<std::filesystem::path> find_gnuplot();

}  // namespace afm::plot
