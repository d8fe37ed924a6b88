// Issue 21, figures for a paper: no text is clipped or runs into another. Every figure kind
// `afm plot` draws, and the figures of `afm report`, are rendered as SVG at the default size
// and at --width 1600 (pull-off distributions with 1, 2 and 6 groups); svg_layout.hpp says
// what is checked: each text element's estimated box inside the canvas, no two text boxes
// overlapping (tick labels running together, mean labels over each other, a title over a
// key), no path (a key box) outside the canvas; and the same figure as PNG carries no ink in
// its outermost 2 pixel rows and columns (clipped text in cairo's layout). The first test
// shows both checks fail on figures with the old defects.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <fstream>
#include <random>
#include <regex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "afm/plot.hpp"
#include "png_check.hpp"
#include "svg_layout.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

const fs::path kData = afm::test::source_dir() / "data";

std::string problems_of(const std::string& svg) {
  std::string s;
  for (const auto& p : afm::test::layout_problems(afm::test::parse_svg(svg))) s += "\n  " + p;
  return s;
}

// An `afm pulloff --json` result drawn from normal distributions (not libafm's analysis):
// `groups` groups of 40 curves, the first one bimodal (two populations 3.2x apart, as the
// thesis' PC), k = 0.485 N/m.
void write_pulloff_json(const fs::path& path, const std::vector<std::string>& groups, unsigned seed) {
  std::mt19937 rng(seed);
  nlohmann::json j;
  j["curves"] = nlohmann::json::array();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (int i = 0; i < 40; ++i) {
      const double mean_nm = g == 0 ? (i % 2 == 0 ? 36.9 : 116.3) : 20.0 + 15.0 * static_cast<double>(g);
      std::normal_distribution<double> d(mean_nm, g == 0 ? 2.0 + 4.0 * (i % 2) : 1.5);
      const double defl = d(rng) * 1e-9;
      nlohmann::json c;
      c["group"] = groups[g];
      c["ok"] = true;
      c["pulloff_deflection_m"] = defl;
      c["pulloff_force_N"] = 0.485 * defl;
      j["curves"].push_back(c);
    }
  }
  std::ofstream(path) << j.dump();
}

// Ink (a pixel that is not the white background) in the outermost 2 rows or columns of a
// PNG: something drawn runs off that edge (gnuplot keeps data inside the axes, so only
// text or a key box reaches the border). Empty when clean, else the edges with ink.
std::string border_ink(const fs::path& png) {
  const auto img = afm::test::read_png(png);
  std::string out;
  auto edge = [&](const char* name, std::uint32_t x0, std::uint32_t y0, std::uint32_t x1, std::uint32_t y1) {
    for (std::uint32_t y = y0; y < y1; ++y)
      for (std::uint32_t x = x0; x < x1; ++x)
        if (img.pixel(x, y) != 0xFFFFFF) {
          out += fmt::format("{}ink on the {} edge at ({}, {})", out.empty() ? "" : "; ", name, x, y);
          return;
        }
  };
  edge("left", 0, 0, 2, img.height);
  edge("right", img.width - 2, 0, img.width, img.height);
  edge("top", 0, 0, img.width, 2);
  edge("bottom", 0, img.height - 2, img.width, img.height);
  return out;
}

void need_gnuplot() {
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed (scripts/setup.sh installs it)";
}

// Runs gnuplot on a script (the old layout: a script with the fixes taken out).
void run_gnuplot(const std::string& script, const fs::path& dir) {
  const fs::path gp = dir / "old.gp";
  std::ofstream(gp) << script;
  const std::string cmd = afm::plot::find_gnuplot()->string() + " " + q(gp) + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
}

}  // namespace

TEST(TextLayout, TheCheckFailsOnTheOldDefects) {
  need_gnuplot();
  const auto dir = afm::test::temp_dir("text_layout_old");
  namespace plot = afm::plot;
  // Six narrow panels with x from 100 to 1000 nm, as a diagnosis with five steps: gnuplot's
  // own tick spacing runs the labels together ("100150200..."); libafm's does not.
  plot::Multiplot mp;
  mp.title = "diagnosis: six stages";
  mp.rows = 1;
  mp.cols = 6;
  const afm::plot::RenderOptions size{1600, 600};
  for (int p = 0; p < 6; ++p) {
    plot::Figure f;
    f.title = fmt::format("step {}: + virtual_deflection, gap 0.0584 nN", p);
    f.x_label = "piezo position z (nm)";
    f.y_label = "force F (nN)";
    plot::Series s;
    s.label = "model";
    for (int i = 0; i <= 90; ++i) {
      s.x.push_back(1000.0 + 100.0 * i);
      s.y.push_back(std::sin(0.1 * i));
    }
    f.series.push_back(s);
    f.key = "off";
    mp.panels.push_back(f);
  }
  const fs::path now = dir / "now.svg", old = dir / "old.svg";
  plot::render(mp, now, size);
  EXPECT_EQ(problems_of(slurp(now)), "") << "libafm's layout";
  // The same script without libafm's tick steps and title wrapping: the old layout.
  std::string script = plot::script(mp, old, size);
  script = std::regex_replace(script, std::regex("\nset [xy]tics [-0-9.e+]+\n"), "\n");
  for (std::size_t p = script.find("\\n"); p != std::string::npos; p = script.find("\\n", p)) script.replace(p, 2, " ");
  run_gnuplot(script, dir);
  const auto found = afm::test::layout_problems(afm::test::parse_svg(slurp(old)));
  bool ticks = false, title = false;
  for (const auto& f : found) {
    ticks = ticks || (f.find("texts '") == 0 && std::isdigit(static_cast<unsigned char>(f[7])));
    title = title || f.find("'step ") != std::string::npos;
  }
  EXPECT_TRUE(ticks) << "tick labels running together were not found:" << problems_of(slurp(old));
  EXPECT_TRUE(title) << "titles over each other / cut off were not found:" << problems_of(slurp(old));

  // A title wider than the figure that cannot be wrapped, and two labels at one place (the
  // old mean labels of two close populations).
  plot::Figure f;
  f.title = std::string(120, 'W');
  f.x_label = "x (nm)";
  f.y_label = "y (nN)";
  plot::Series s;
  s.label = "data";
  s.x = {0, 1, 2};
  s.y = {0, 1, 0};
  f.series.push_back(s);
  f.lines.push_back({1.0, true, "A: mean 56.43 ± 2.94 nN", "#D55E00", false});
  f.lines.push_back({1.02, true, "B: mean 17.90 ± 0.67 nN", "#0072B2", false});
  plot::render(f, dir / "bad.svg", {600, 400});
  const std::string bad = problems_of(slurp(dir / "bad.svg"));
  EXPECT_NE(bad.find("leaves the 600 x 400 canvas"), std::string::npos) << bad;
  EXPECT_NE(bad.find("'A: mean 56.43 ± 2.94 nN' and 'B: mean 17.90 ± 0.67 nN' overlap"), std::string::npos) << bad;

  // The raster check. Category labels (the Hamaker chart's) end at their tick, inside the PNG.
  plot::Figure bars;
  bars.title = "Hamaker constants against Si3N4 (thesis Tables 3.6/3.7), mean ± 95 %";
  bars.x_label = "material, environment, constant";
  bars.y_label = "Hamaker constant A (10⁻²⁰ J)";
  plot::Series b;
  b.label = "DMT (computed, ± 95 %)";
  b.style = plot::Style::boxes;
  const char* rows[] = {"mica air A12",       "silica air A12",     "calcite air A12",  "PC(A) air A12",
                        "PC(B) air A12",      "GGBFS air A12",      "silica water A132", "calcite water A132",
                        "PC(A) water A132",   "PC(B) water A132",   "GGBFS water A132", "PC(A) water A131",
                        "PC(B) water A131",   "GGBFS water A131"};
  for (int i = 0; i < 14; ++i) {
    bars.x_categories.push_back(rows[i]);
    b.x.push_back(i);
    b.y.push_back(14.0 - i);
  }
  bars.y_range = std::pair{0.0, 46.0};
  bars.series.push_back(b);
  plot::render(bars, dir / "bars.png", {800, 500});
  EXPECT_EQ(border_ink(dir / "bars.png"), "");
  // The old pull-off panel: the mean's label to the right of its line, at the top of a
  // narrow panel (6 groups), ran off the right edge of the PNG.
  plot::Figure panel;
  panel.title = "pull-off distribution: calcite";
  panel.x_label = "pull-off force F (nN)";
  panel.y_label = "curves per bin (count)";
  plot::Series hist;
  hist.label = "calcite: n = 40";
  hist.style = plot::Style::boxes;
  hist.x = {7, 8, 9, 10, 11, 12, 13};
  hist.y = {1, 6, 11, 11, 4, 3, 4};
  panel.series.push_back(hist);
  panel.lines.push_back({10.2, true, "mean 10.20 ± 0.57 nN", "#D55E00", false});
  panel.x_range = std::pair{4.0, 16.5};
  plot::render(panel, dir / "old.png", {300, 300});
  plot::render(panel, dir / "old.svg", {300, 300});
  EXPECT_NE(border_ink(dir / "old.png").find("right"), std::string::npos) << "the clipped label was not found";
  EXPECT_NE(problems_of(slurp(dir / "old.svg")).find("'mean 10.20 ± 0.57 nN' leaves"), std::string::npos);
  if (!HasFailure()) fs::remove_all(dir);
  else std::cerr << "figures kept in " << dir << "\n";
}

TEST(TextLayout, EveryFigureKindAtTheDefaultSizeAndAt1600) {
  need_gnuplot();
  const auto dir = afm::test::temp_dir("text_layout");
  write_pulloff_json(dir / "g1.json", {"silica"}, 1);
  write_pulloff_json(dir / "g2.json", {"PC", "GGBFS"}, 2);
  write_pulloff_json(dir / "g6.json", {"PC", "GGBFS", "calcite", "mica", "silica", "fly ash (class F)"}, 6);
  auto r = afm::test::run_afm("pulloff " + q(kData / "thesis-campaign") + "/*.csv.gz --group-by sample --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir / "campaign.json") << r.out;
  r = afm::test::run_afm("simulate -o " + q(dir / "m.csv") +
                         " --points 600 --start-gap 60 --press-travel 40 --noise 0.2 --seed 21"
                         " --asperity --asperity-fraction 0.332 --virtual-deflection --vd-slope 0.01");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string sample = q(kData / "samples/silica-sample.csv");
  const std::string dem = q(kData / "dem/thesis_pc_air.toml");
  const std::vector<std::pair<std::string, std::string>> kinds = {
      {"curve", "plot curve " + sample},
      {"curve-separation", "plot curve " + sample + " --separation --force"},
      {"curve-raw", "plot curve " + sample + " --no-markers"},
      {"curve-fit", "plot curve " + sample + " --fit"},
      {"pulloff-1-group", "plot pulloff " + q(dir / "g1.json")},
      {"pulloff-2-groups", "plot pulloff " + q(dir / "g2.json")},
      {"pulloff-6-groups", "plot pulloff " + q(dir / "g6.json")},
      {"hamaker", "plot hamaker --campaign-pulloff " + q(dir / "campaign.json")},
      {"map", "plot map " + q(kData / "samples/force-map-8x8") + "/*.csv.gz"},
      {"friction-setpoint", "plot friction " + q(kData / "friction/pc_pc_dry_air.csv")},
      {"friction-load", "plot friction --load " + q(kData / "friction/load_jkr.csv")},
      {"dem", "plot dem -q --config " + dem},
      {"dem-convergence", "plot dem -q --convergence --stiffness 31,310 --config " + dem},
      {"diagnose", "plot diagnose " + q(dir / "m.csv") + " --candidates asperity,virtual_deflection"},
  };
  for (const auto& [name, cmd] : kinds) {
    for (const char* size : {"", " --width 1600"}) {
      const fs::path out = dir / (name + (*size ? "-1600" : "") + ".svg");
      r = afm::test::run_afm(cmd + size + " -o " + q(out));
      ASSERT_EQ(r.exit_code, 0) << cmd << size << ": " << r.err;
      const std::string svg = slurp(out);
      EXPECT_EQ(problems_of(svg), "") << name << size;
      // The same figure as PNG (cairo's font metrics, another layout): nothing at the border.
      const fs::path png = dir / (name + (*size ? "-1600" : "") + ".png");
      r = afm::test::run_afm(cmd + size + " -o " + q(png));
      ASSERT_EQ(r.exit_code, 0) << cmd << size << ": " << r.err;
      EXPECT_EQ(border_ink(png), "") << name << size;
      if (*size) {
        // --width 1600 alone keeps the aspect ratio and scales the fonts.
        const auto big = afm::test::parse_svg(svg);
        const auto small = afm::test::parse_svg(slurp(dir / (name + ".svg")));
        EXPECT_EQ(big.width, 1600.0) << name;
        EXPECT_NEAR(big.height / big.width, small.height / small.width, 0.002) << name;
        ASSERT_FALSE(big.texts.empty());
        EXPECT_NEAR(big.texts.front().size / small.texts.front().size, 1600.0 / small.width, 0.01) << name;
      }
    }
  }
  fs::remove_all(dir);
}

// The report's figures (inline SVG), at the report's sizes.
TEST(TextLayout, ReportFigures) {
  need_gnuplot();
  const auto dir = afm::test::temp_dir("text_layout_report");
  const auto r = afm::test::run_afm("report " + q(kData / "samples/force-map-8x8") + "/*.csv.gz " +
                                    q(kData / "thesis-campaign") + "/PC_00*.csv.gz --thesis -o " + q(dir / "r.html"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = slurp(dir / "r.html");
  std::size_t figures = 0;
  for (std::size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) {
    const std::size_t end = html.find("</svg>", p);
    ASSERT_NE(end, std::string::npos);
    ++figures;
    EXPECT_EQ(problems_of(html.substr(p, end + 6 - p)), "") << "report figure " << figures;
  }
  EXPECT_GE(figures, 5u);
  fs::remove_all(dir);
}
