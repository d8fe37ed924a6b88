#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/io.hpp"
#include "afm/plot.hpp"
#include "png_check.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
const fs::path kSample = afm::test::source_dir() / "data/samples/silica-sample.csv";
}  // namespace

TEST(Plot, CurveFigureHasUnitsAndBothSegments) {
  auto c = afm::io::read_all(kSample).at(0);
  afm::figures::CurveFigureOptions fo;
  fo.force = true;
  auto f = afm::figures::curve(c, fo);
  EXPECT_EQ(f.x_label, "piezo position z (nm), toward the sample");
  EXPECT_EQ(f.y_label, "force F (nN)");
  ASSERT_EQ(f.series.size(), 2u);
  // Last retract point: deflection 0.05 sin(199 * 0.9) nm, force = 0.485 N/m times it.
  EXPECT_NEAR(f.series[1].y.back(), 0.485 * 0.05 * std::sin(199 * 0.9), 1e-4);
}

TEST(Plot, RendersSvgWithAxisLabelsAndSeries) {
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed (scripts/setup.sh installs it)";
  auto dir = afm::test::temp_dir("plot");
  auto c = afm::io::read_all(kSample).at(0);
  afm::plot::render(afm::figures::curve(c), dir / "c.svg");
  const std::string svg = slurp(dir / "c.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("piezo position z (nm), toward the sample"), std::string::npos);
  EXPECT_NE(svg.find("cantilever deflection d (nm)"), std::string::npos);
  EXPECT_NE(svg.find(">approach<"), std::string::npos);
  EXPECT_NE(svg.find(">retract<"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Plot, RendersPngOfTheRequestedSizeWithInk) {
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed (scripts/setup.sh installs it)";
  auto dir = afm::test::temp_dir("plotpng");
  auto c = afm::io::read_all(kSample).at(0);
  afm::plot::render(afm::figures::curve(c), dir / "c.png", {640, 480});
  auto img = afm::test::read_png(dir / "c.png");
  EXPECT_EQ(img.width, 640u);
  EXPECT_EQ(img.height, 480u);
  const double ink = afm::test::ink_fraction(img);
  EXPECT_GT(ink, 0.01) << "plot area looks blank";
  EXPECT_LT(ink, 0.9) << "plot area looks filled";
  fs::remove_all(dir);
}

TEST(Plot, HeatMapAndErrors) {
  afm::plot::HeatMap m;
  m.nx = 2;
  m.ny = 2;
  m.values = {1, 2, 3};
  EXPECT_THROW(afm::plot::script(m, "x.svg"), afm::InvalidArgument);
  afm::plot::Figure f;
  afm::plot::Series ser;
  ser.label = "a";
  ser.x = {1};
  ser.y = {2};
  f.series.push_back(ser);
  EXPECT_THROW(afm::plot::script(f, "x.svg"), afm::InvalidArgument);  // no axis labels
  f.x_label = "x (m)";
  f.y_label = "y (N)";
  EXPECT_THROW(afm::plot::script(f, "x.gif"), afm::InvalidArgument);
  const auto s = afm::plot::script(f, "x.svg");
  EXPECT_NE(s.find("set xlabel \"x (m)\""), std::string::npos);
}

TEST(Plot, CliDrawsACurve) {
  auto dir = afm::test::temp_dir("plotcli");
  auto r = afm::test::run_afm("plot curve '" + kSample.string() + "' --force -o '" + (dir / "f.svg").string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(slurp(dir / "f.svg").find("force F (nN)"), std::string::npos);
  r = afm::test::run_afm("plot curve '" + kSample.string() + "' -o '" + (dir / "f.gif").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expected a .svg, .png, .pdf or .eps file name"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

// Issue 21, figures for a paper: PDF and EPS output by the suffix, at the size --width and
// --height give (96 px per inch); a wrong suffix is refused when the options are parsed,
// before any work (here before the diagnosis would ask for the missing Hamaker constant).
TEST(Plot, PdfAndEpsOutputAndTheSuffixCheckedFirst) {
  auto dir = afm::test::temp_dir("plotpdf");
  auto r = afm::test::run_afm("plot curve '" + kSample.string() + "' --width 960 --height 480 -o '" +
                              (dir / "f.pdf").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string pdf = slurp(dir / "f.pdf");
  EXPECT_EQ(pdf.rfind("%PDF-", 0), 0u);
  // 960 x 480 px at 96 px/in = 10 x 5 in = 720 x 360 pt.
  EXPECT_NE(pdf.find("/MediaBox [ 0 0 720 360 ]"), std::string::npos) << pdf.substr(0, 600);
  r = afm::test::run_afm("plot curve '" + kSample.string() + "' -o '" + (dir / "f.eps").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string eps = slurp(dir / "f.eps");
  EXPECT_EQ(eps.rfind("%!PS-Adobe-3.0 EPSF", 0), 0u) << eps.substr(0, 80);
  EXPECT_NE(eps.find("%%BoundingBox: 0 0 675 450"), std::string::npos) << eps.substr(0, 400);  // 900 x 600 px
  r = afm::test::run_afm("plot diagnose '" + kSample.string() + "' -o '" + (dir / "d.gif").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expected a .svg, .png, .pdf or .eps file name"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("Hamaker"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

// Issue 21, units in figures: gnuplot is told the labels are UTF-8, and the Hamaker chart
// and force-map axes write 10⁻²⁰ J, µm and ±, not 1e-20 J, um and +-.
TEST(Plot, LabelsWriteUnitsAsInPrint) {
  auto dir = afm::test::temp_dir("plotunits");
  auto r = afm::test::run_afm("plot hamaker -o '" + (dir / "h.svg").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = slurp(dir / "h.svg");
  EXPECT_NE(svg.find("Hamaker constant A (10⁻²⁰ J)"), std::string::npos);
  EXPECT_NE(svg.find("DMT (computed, ± 95 %)"), std::string::npos);
  EXPECT_EQ(svg.find("1e-20 J"), std::string::npos);
  EXPECT_EQ(svg.find("+- 95"), std::string::npos);
  r = afm::test::run_afm("plot map '" + (afm::test::source_dir() / "data/samples/force-map-8x8").string() +
                         "'/*.csv.gz -o '" + (dir / "m.svg").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string map = slurp(dir / "m.svg");
  EXPECT_NE(map.find("stage position x (µm)"), std::string::npos);
  EXPECT_EQ(map.find("(um)"), std::string::npos);
  fs::remove_all(dir);
}
