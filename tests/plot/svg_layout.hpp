// The clipped-text check of issue 21: every text element of a gnuplot SVG (its position,
// anchor, rotation and font size as gnuplot wrote them; its width estimated from DejaVu
// Sans advance widths, the font viewers substitute for Helvetica) must lie inside the
// canvas, no two texts may overlap (tick labels running together, a mean label over
// another, a title over a key), and no drawn path (a key box) may leave the canvas.
// The estimate is this test's own, not the one libafm lays figures out with.
#pragma once

#include <string>
#include <vector>

namespace afm::test {

struct SvgText {
  std::string text;
  double x = 0, y = 0;      ///< the anchor (translate), px
  double angle = 0;         ///< degrees, as SVG rotate()
  double size = 13;         ///< font size, px
  std::string anchor;       ///< start, middle or end
  double width = 0;         ///< estimated advance width, px
};

struct SvgLayout {
  double width = 0, height = 0;
  std::vector<SvgText> texts;
  std::vector<std::pair<double, double>> path_points;  ///< every vertex of every <path>
};

/// Parses gnuplot's svg terminal output (also one <svg> element cut out of an HTML page).
SvgLayout parse_svg(const std::string& svg);

/// One line per problem ("text 'X' leaves the canvas by 12 px on the right", "texts 'A'
/// and 'B' overlap (8 x 11 px)", "a path leaves the canvas at (903, 40)"); empty when none.
std::vector<std::string> layout_problems(const SvgLayout& layout);

/// Estimated advance width of `text` at `size` px (DejaVu Sans widths per character).
double estimated_width(const std::string& text, double size);

}  // namespace afm::test
