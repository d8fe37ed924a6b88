// The HTML report opened in headless Chromium: the screenshot must show the figures.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "png_check.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {
// Pixels close to an sRGB colour (anti-aliasing blends the edges).
std::size_t count_colour(const afm::test::Image& img, std::uint32_t rgb, int tol = 40) {
  const int r0 = (rgb >> 16) & 255, g0 = (rgb >> 8) & 255, b0 = rgb & 255;
  std::size_t n = 0;
  for (std::uint32_t y = 0; y < img.height; ++y)
    for (std::uint32_t x = 0; x < img.width; ++x) {
      const auto p = img.pixel(x, y);
      const int r = (p >> 16) & 255, g = (p >> 8) & 255, b = p & 255;
      if (std::abs(r - r0) + std::abs(g - g0) + std::abs(b - b0) < tol) ++n;
    }
  return n;
}
}  // namespace

TEST(ReportInBrowser, ScreenshotShowsTheCurveFigure) {
  auto dir = afm::test::temp_dir("browser");
  const auto sample = afm::test::source_dir() / "data/samples/silica-sample.csv";
  auto r = afm::test::run_afm("report '" + sample.string() + "' -o '" + (dir / "r.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(dir / "r.html");
  std::string html((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org"));  // no external resources
  EXPECT_NE(html.find("SHA-256"), std::string::npos);
  const std::string cmd = "chromium --headless --no-sandbox --disable-gpu --disable-background-networking "
                          "--disable-component-update --disable-sync --no-first-run --disable-quic "
                          "--hide-scrollbars --user-data-dir='" + (dir / "profile").string() +
                          "' --window-size=1200,1500 --screenshot='" + (dir / "shot.png").string() +
                          "' 'file://" + (dir / "r.html").string() + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  auto img = afm::test::read_png(dir / "shot.png");
  EXPECT_EQ(img.width, 1200u);
  // The approach (#0072B2) and retract (#D55E00) traces of the embedded figure are drawn.
  EXPECT_GT(count_colour(img, 0x0072B2), 200u);
  EXPECT_GT(count_colour(img, 0xD55E00), 200u);
  fs::remove_all(dir);
}

TEST(ReportInBrowser, ReportWithSeveralFiguresRenders) {
  // The shipped force map (curve, pull-off distribution, heat map) plus the thesis
  // reproduction (Hamaker chart): four inline SVG figures in one page.
  auto dir = afm::test::temp_dir("browser2");
  const auto map = afm::test::source_dir() / "data/samples/force-map-8x8";
  auto r = afm::test::run_afm("report '" + map.string() + "'/*.csv.gz --max-figures 1 --thesis -o '" +
                              (dir / "r.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(dir / "r.html");
  std::string html((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::size_t svgs = 0;
  for (auto p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 4)) ++svgs;
  EXPECT_EQ(svgs, 4u);
  EXPECT_NE(html.find("Figure 4."), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org"));  // no external resources
  const std::string cmd = "chromium --headless --no-sandbox --disable-gpu --disable-background-networking "
                          "--disable-component-update --disable-sync --no-first-run --disable-quic "
                          "--hide-scrollbars --user-data-dir='" + (dir / "profile").string() +
                          "' --window-size=1200,4200 --screenshot='" + (dir / "shot.png").string() +
                          "' 'file://" + (dir / "r.html").string() + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  auto img = afm::test::read_png(dir / "shot.png");
  EXPECT_EQ(img.width, 1200u);
  EXPECT_EQ(img.height, 4200u);
  // Curve traces (approach #0072B2 also colours the DMT bars), the retract (#D55E00), the
  // heat map's palette ends (#440154 low, #fde725 high) and the histogram grey (#999999).
  EXPECT_GT(count_colour(img, 0x0072B2), 2000u);
  EXPECT_GT(count_colour(img, 0xD55E00), 200u);
  EXPECT_GT(count_colour(img, 0xfde725, 60) + count_colour(img, 0x440154, 60), 500u);
  EXPECT_GT(count_colour(img, 0x999999, 20), 500u);
  fs::remove_all(dir);
}
