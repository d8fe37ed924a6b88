// Adhesion figures from the shipped data: annotated curve (vs z and vs separation),
// pull-off distributions (data/thesis-campaign), the Hamaker bar chart (data/thesis) and
// the synthetic force map (data/samples/force-map-8x8); `afm plot` and `afm report`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/io.hpp"
#include "afm/plot.hpp"
#include "afm/thesis.hpp"
#include "png_check.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
namespace fig = afm::figures;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

const fs::path kData = afm::test::source_dir() / "data";
const fs::path kSample = kData / "samples/silica-sample.csv";
const fs::path kMap = kData / "samples/force-map-8x8";

void need_gnuplot() {
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed (scripts/setup.sh installs it)";
}

// PNG of the requested size with drawn content in the plot area.
void expect_png(const fs::path& png, unsigned w, unsigned h) {
  auto img = afm::test::read_png(png);
  EXPECT_EQ(img.width, w);
  EXPECT_EQ(img.height, h);
  const double ink = afm::test::ink_fraction(img);
  EXPECT_GT(ink, 0.01) << png << ": plot area looks blank";
  EXPECT_LT(ink, 0.95) << png << ": plot area looks filled";
}

const afm::plot::Marker* marker(const afm::plot::Figure& f, const std::string& prefix) {
  for (const auto& m : f.markers)
    if (m.label.rfind(prefix, 0) == 0) return &m;
  return nullptr;
}

const afm::plot::Series* series(const afm::plot::Figure& f, const std::string& prefix) {
  for (const auto& s : f.series)
    if (s.label.rfind(prefix, 0) == 0) return &s;
  return nullptr;
}

std::vector<afm::ForceCurve> campaign(const std::string& sample, std::size_t n) {
  std::vector<afm::ForceCurve> out;
  for (std::size_t i = 1; i <= n; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "thesis-campaign/%s_%03zu.csv.gz", sample.c_str(), i);
    out.push_back(afm::io::read_all(kData / name).at(0));
  }
  return out;
}

}  // namespace

// ---- force curve ---------------------------------------------------------------------

TEST(PlotAdhesion, AnnotatedCurveMarksTheAnalysis) {
  const auto c = afm::io::read_all(kSample).at(0);
  const auto r = afm::adhesion::analyze_pulloff(c);
  ASSERT_TRUE(r.ok());
  fig::CurveFigureOptions fo;
  fo.force = true;
  fo.annotate = true;
  const auto f = fig::curve(c, fo);
  ASSERT_NE(series(f, "approach baseline"), nullptr);
  ASSERT_NE(series(f, "retract baseline"), nullptr);
  // Both segments' baseline windows are shaded (they differ: the approach's ends next to
  // the contact, the retract's runs from the far end).
  ASSERT_EQ(f.bands.size(), 2u);
  EXPECT_EQ(f.bands[0].label, "approach baseline window");
  EXPECT_NEAR(f.bands[0].from, r.approach_baseline.z_lo_m * 1e9, 1e-9);
  EXPECT_NEAR(f.bands[0].to, r.approach_baseline.z_hi_m * 1e9, 1e-9);
  EXPECT_EQ(f.bands[1].label, "retract baseline window");
  EXPECT_NEAR(f.bands[1].from, r.retract_baseline.z_lo_m * 1e9, 1e-9);
  EXPECT_NEAR(f.bands[1].to, r.retract_baseline.z_hi_m * 1e9, 1e-9);
  const auto* contact = marker(f, "contact point");
  ASSERT_NE(contact, nullptr);
  EXPECT_NEAR(contact->x, r.contact.z_m * 1e9, 1e-9);
  // The marker sits on the retract minimum (the snap-off sample), at k times its raw
  // deflection, i.e. k (retract baseline - delta).
  const auto* off = marker(f, "pull-off");
  ASSERT_NE(off, nullptr);
  EXPECT_NEAR(off->y, 0.485 * c.segments[1].deflection[*r.snap_off_index] * 1e9, 1e-9);
  const double baseline = r.retract_baseline.at(c.segments[1].z_m[*r.snap_off_index]);
  EXPECT_NEAR(off->y, 0.485 * (baseline - *r.pulloff_deflection_m) * 1e9, 1e-6);
  EXPECT_NE(off->label.find(fmt::format("{:.2f} nN", *r.pulloff_force_N * 1e9)), std::string::npos) << off->label;
}

TEST(PlotAdhesion, SeparationAxisPutsContactAtZero) {
  const auto c = afm::io::read_all(kSample).at(0);
  const auto r = afm::adhesion::analyze_pulloff(c);
  fig::CurveFigureOptions fo;
  fo.separation = true;
  fo.annotate = true;
  const auto f = fig::curve(c, fo);
  EXPECT_EQ(f.x_label, "tip-sample separation s = (z_c - z) + d (nm)");
  const auto* contact = marker(f, "contact point");
  ASSERT_NE(contact, nullptr);
  EXPECT_DOUBLE_EQ(contact->x, 0.0);
  // First approach sample: s = (z_c - z0) + (d0 - baseline(z0)).
  const auto& s = c.segments[0];
  const double d0 = s.deflection[0] - r.approach_baseline.at(s.z_m[0]);
  EXPECT_NEAR(f.series[0].x[0], ((r.contact.z_m - s.z_m[0]) + d0) * 1e9, 1e-9);
  EXPECT_NEAR(f.series[0].y[0], d0 * 1e9, 1e-9);
  // Issue 21: the snap-off jump is not drawn as a diagonal: the retract line breaks (an
  // undefined point) right after the snap-off sample, which the pull-off marker sits on.
  const auto& ret = f.series[1];
  ASSERT_GT(ret.x.size(), *r.snap_off_index + 2);
  EXPECT_TRUE(std::isnan(ret.x[*r.snap_off_index + 1]));
  EXPECT_EQ(std::count_if(ret.x.begin(), ret.x.end(), [](double v) { return std::isnan(v); }), 1);
  const auto* off = marker(f, "pull-off");
  ASSERT_NE(off, nullptr);
  EXPECT_DOUBLE_EQ(off->x, ret.x[*r.snap_off_index]);
  // The key sits top right, away from the contact at s <= 0; autoscaled axes get room.
  EXPECT_EQ(f.key, "top right");
  EXPECT_GT(f.pad, 0.0);
}

// Issue 21: a marker kind keeps its glyph in every curve figure (vs z, vs separation, with or
// without a snap-in marker before it).
TEST(PlotAdhesion, MarkerGlyphsAreFixedPerKind) {
  const auto c = afm::io::read_all(kSample).at(0);
  for (bool separation : {false, true}) {
    fig::CurveFigureOptions fo;
    fo.separation = separation;
    fo.annotate = true;
    const auto f = fig::curve(c, fo);
    ASSERT_NE(marker(f, "pull-off"), nullptr);
    EXPECT_EQ(marker(f, "pull-off")->shape, afm::plot::Shape::diamond);
    EXPECT_EQ(marker(f, "contact point")->shape, afm::plot::Shape::circle);
    if (const auto* in = marker(f, "snap-in")) {
      EXPECT_EQ(in->shape, afm::plot::Shape::triangle);
    }
    const std::string script = afm::plot::script(f, "x.svg");
    EXPECT_NE(script.find("with points pt 12 ps 1.8 lw 2 lc rgb \"#D55E00\" title \"pull-off"), std::string::npos);
  }
}

TEST(PlotAdhesion, CurveCommandWritesPngAndSvg) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("plotcurve");
  auto r = afm::test::run_afm("plot curve '" + kSample.string() + "' --force --separation --width 640 --height 480 -o '" +
                              (dir / "c.png").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "c.png", 640, 480);
  r = afm::test::run_afm("plot curve '" + kSample.string() + "' -o '" + (dir / "c.svg").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = slurp(dir / "c.svg");
  for (const char* s : {"piezo position z (nm), toward the sample", "cantilever deflection d (nm)", ">approach<",
                        ">retract<", "approach baseline (fit)", "retract baseline (fit)", "approach baseline window", "retract baseline window",
                        "contact point", "pull-off 13.87 nN"})
    EXPECT_NE(svg.find(s), std::string::npos) << s;
  fs::remove_all(dir);
}

// ---- pull-off distribution -------------------------------------------------------------

TEST(PlotAdhesion, PulloffDistributionOfPcFindsGroupsAB) {
  // data/thesis-campaign PC: 30 + 30 curves standardised to the thesis' groups A (116.33
  // nm, SD 16.24) and B (36.93 nm, SD 3.69), Table 3.4 / appendix A.
  fig::PulloffGroupData g;
  g.key = "PC";
  for (const auto& c : campaign("PC", 60)) {
    const auto r = afm::adhesion::analyze_pulloff(c);
    if (!r.ok()) {
      ++g.rejected;
      continue;
    }
    g.deflection_m.push_back(*r.pulloff_deflection_m);
  }
  ASSERT_EQ(g.deflection_m.size(), 60u);
  const auto d = fig::pulloff_distribution(g);
  EXPECT_FALSE(d.force);  // no forces given
  EXPECT_EQ(std::accumulate(d.counts.begin(), d.counts.end(), std::size_t{0}), 60u);
  EXPECT_EQ(d.counts.size(), 8u);  // max(Sturges 7, ceil(sqrt 60) = 8)
  ASSERT_EQ(d.mixture.components, 2u);
  EXPECT_NEAR(d.mixture.populations[0].summary.mean, 116.33e-9, 2.0e-9);
  EXPECT_NEAR(d.mixture.populations[1].summary.mean, 36.93e-9, 1.0e-9);
  const auto f = fig::pulloff_figure(d);
  EXPECT_EQ(f.x_label, "pull-off deflection delta (nm)");
  EXPECT_EQ(f.y_label, "curves per bin (count)");
  ASSERT_FALSE(f.series.empty());
  // The histogram series holds the counts at the bin centres.
  EXPECT_EQ(f.series[0].y.size(), 8u);
  EXPECT_DOUBLE_EQ(std::accumulate(f.series[0].y.begin(), f.series[0].y.end(), 0.0), 60.0);
  EXPECT_NEAR(f.series[0].x[0], 0.5 * (d.bin_edges[0] + d.bin_edges[1]) * 1e9, 1e-9);
  // Each population's key entry carries its weight and mean +- 95 % (no label floats on the plot).
  ASSERT_NE(series(f, fmt::format("A ({:.2f}): mean {:.2f} ± {:.2f} nm", d.mixture.populations[0].weight,
                                  d.mixture.populations[0].summary.mean * 1e9, d.mixture.populations[0].summary.ci95 * 1e9)),
            nullptr);
  ASSERT_NE(series(f, "B ("), nullptr);
  for (const auto& l : f.lines) EXPECT_EQ(l.label, "");
  ASSERT_EQ(f.lines.size(), 2u);
  EXPECT_NEAR(f.lines[0].value, d.mixture.populations[0].summary.mean * 1e9, 1e-9);
  // A fitted population's curve integrates (sum x bin width) to its weight x n curves.
  const auto* a = series(f, "A (");
  double area = 0;
  for (std::size_t i = 1; i < a->x.size(); ++i) area += 0.5 * (a->y[i] + a->y[i - 1]) * (a->x[i] - a->x[i - 1]);
  const double w_nm = (d.bin_edges.back() - d.bin_edges.front()) / 8 * 1e9;
  EXPECT_NEAR(area / w_nm, d.mixture.populations[0].weight * 60.0, 0.02 * 60.0);
}

TEST(PlotAdhesion, PulloffCommandGroupsAsAfmPulloff) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("plotpulloff");
  const std::string files = "'" + (kData / "thesis-campaign").string() + "'/PC_0*.csv.gz '" +
                            (kData / "thesis-campaign").string() + "'/mica_0[0-2]*.csv.gz";
  auto r = afm::test::run_afm("plot pulloff " + files + " --group-by sample -o '" + (dir / "p.svg").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // PC_001..060 and mica_001..029: per-group n and the mean force (k = 0.485 N/m).
  EXPECT_NE(r.out.find("PC: n = 60, rejected 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mica: n = 29, rejected 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("populations 2"), std::string::npos) << r.out;
  const std::string svg = slurp(dir / "p.svg");
  for (const char* s : {"pull-off force F (nN)", "curves per bin (count)", "pull-off distribution: PC", "n = 60",
                        "pull-off distribution: mica", "n = 29", "A (0.", "B (0."})
    EXPECT_NE(svg.find(s), std::string::npos) << s;
  // The mean printed by `afm plot pulloff` is the one `afm pulloff` prints for the group.
  auto p = afm::test::run_afm("pulloff " + files + " --group-by sample --json");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const auto j = nlohmann::json::parse(p.out);
  for (const auto& g : j["groups"]) {
    const std::string line = fmt::format("{}: n = {}, rejected 0, mean {:.3f} +- {:.3f} nN", g["key"].get<std::string>(),
                                         g["n"].get<int>(), g["mean_force_N"].get<double>() * 1e9,
                                         g["ci95_force_N"].get<double>() * 1e9);
    EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
  }
  // The same figure from the JSON result.
  afm::test::write_file(dir / "r.json", p.out);
  auto q = afm::test::run_afm("plot pulloff '" + (dir / "r.json").string() + "' --width 700 --height 500 -o '" +
                              (dir / "p.png").string() + "'");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  EXPECT_NE(q.out.find("PC: n = 60, rejected 0"), std::string::npos) << q.out;
  expect_png(dir / "p.png", 700, 500);
  fs::remove_all(dir);
}

// ---- Hamaker bar chart -------------------------------------------------------------------

TEST(PlotAdhesion, HamakerBarsAreTheReproducedTable) {
  const auto data = afm::thesis::load(kData / "thesis");
  afm::thesis::ReproduceOptions ro;
  ro.monte_carlo = false;
  const auto rep = afm::thesis::reproduce(data, ro);
  const auto bars = fig::hamaker_bars(data, rep);
  ASSERT_EQ(bars.size(), 14u);  // the 14 rows of Tables 3.6 and 3.7
  // Bar heights: the computed cells (thesis Table 3.6 prints mica 10.76 +- 2.60, PC(A)
  // DMT 24.06 +- 5.95 and JKR 32.08 +- 7.93; literature mica 12.80, Bergstrom).
  EXPECT_EQ(bars[0].label, "mica air A12");
  EXPECT_NEAR(bars[0].dmt, 10.76, 0.005);
  EXPECT_NEAR(bars[0].dmt_u95, 2.60, 0.005);
  ASSERT_TRUE(bars[0].literature);
  EXPECT_DOUBLE_EQ(*bars[0].literature, 12.80);
  EXPECT_NE(bars[0].literature_source.find("Bergstrom"), std::string::npos);
  EXPECT_FALSE(bars[0].jkr);
  EXPECT_EQ(bars[3].label, "PC(A) air A12");
  EXPECT_NEAR(bars[3].dmt, 24.06, 0.005);
  ASSERT_TRUE(bars[3].jkr);
  EXPECT_NEAR(*bars[3].jkr, 32.08, 0.005);
  EXPECT_NEAR(*bars[3].jkr_u95, 7.93, 0.005);
  EXPECT_FALSE(bars[3].literature);
  for (const auto& b : bars) {
    for (const auto& c : rep.cells)
      if (c.row == b.label && c.column == "dmt") {
        EXPECT_DOUBLE_EQ(b.dmt, c.computed) << b.label;
      }
  }
  const auto f = fig::hamaker_figure(bars);
  EXPECT_EQ(f.x_categories.size(), 14u);
  ASSERT_NE(series(f, "DMT"), nullptr);
  EXPECT_EQ(series(f, "DMT")->y[0], bars[0].dmt);
  EXPECT_EQ(series(f, "DMT")->y_err[0], bars[0].dmt_u95);
  ASSERT_NE(series(f, "literature"), nullptr);
  EXPECT_EQ(series(f, "literature")->y.size(), 6u);  // mica, silica, calcite air; silica, calcite, PC(A) water
}

TEST(PlotAdhesion, HamakerCommandWritesTheChart) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("plothamaker");
  auto r = afm::test::run_afm("plot hamaker --width 1000 --height 560 -o '" + (dir / "h.png").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mica air A12: DMT 10.76 +- 2.60 x 1e-20 J; literature 12.80"), std::string::npos) << r.out;
  expect_png(dir / "h.png", 1000, 560);
  r = afm::test::run_afm("plot hamaker -o '" + (dir / "h.svg").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = slurp(dir / "h.svg");
  for (const char* s : {"Hamaker constant A (10⁻²⁰ J)", "DMT (computed, ± 95 %)", "JKR (computed, ± 95 %)",
                        "literature", "PC(A) water A131"})
    EXPECT_NE(svg.find(s), std::string::npos) << s;
  fs::remove_all(dir);
}

// ---- force map ---------------------------------------------------------------------------

TEST(PlotAdhesion, ShippedForceMapCellsArePerCurvePulloffs) {
  fig::ForceMapBuilder map;
  std::size_t n = 0;
  for (std::size_t iy = 0; iy < 8; ++iy)
    for (std::size_t ix = 0; ix < 8; ++ix) {
      const auto c = afm::io::read_all(kMap / fmt::format("map_{}_{}.csv.gz", ix, iy)).at(0);
      ASSERT_TRUE(c.meta.grid);
      EXPECT_EQ(*c.meta.grid->ix, ix);
      EXPECT_EQ(*c.meta.grid->iy, iy);
      map.add(c);
      ++n;
      const auto r = afm::adhesion::analyze_pulloff(c);
      if (r.ok()) {
        EXPECT_DOUBLE_EQ(map.value(ix, iy), *r.pulloff_force_N) << ix << "," << iy;
      } else {
        EXPECT_TRUE(std::isnan(map.value(ix, iy))) << ix << "," << iy;
      }
    }
  EXPECT_EQ(map.nx(), 8u);
  EXPECT_EQ(map.ny(), 8u);
  EXPECT_TRUE(map.force());
  // The generator's pattern: 40 nm inside the disk, 10 nm outside (k = 0.485 N/m, noise
  // 0.1 nm); (7, 0) no adhesion and (0, 7) no retract are failed cells.
  EXPECT_NEAR(map.value(3, 3), 0.485 * 40e-9, 0.485 * 0.5e-9);
  EXPECT_NEAR(map.value(0, 0), 0.485 * 10e-9, 0.485 * 0.5e-9);
  EXPECT_TRUE(std::isnan(map.value(7, 0)));
  EXPECT_TRUE(std::isnan(map.value(0, 7)));
  EXPECT_EQ(map.failed(), 2u);
  EXPECT_EQ(map.missing(), 0u);
  EXPECT_NE(map.note().find("2 of 64 curves failed"), std::string::npos) << map.note();
  const auto h = map.heat_map();
  EXPECT_EQ(h.x_label, "stage position x (µm)");
  EXPECT_EQ(h.colorbar_label, "pull-off force F (nN)");
  EXPECT_DOUBLE_EQ(h.x0, 0.0);
  EXPECT_NEAR(h.dx, 0.5, 1e-9);
  EXPECT_NEAR(h.dy, 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(h.values[3 * 8 + 3], map.value(3, 3) * 1e9);
}

TEST(PlotAdhesion, MapCommandOnShippedMap) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("plotmap");
  auto r = afm::test::run_afm("plot map '" + kMap.string() + "'/*.csv.gz --width 700 --height 640 -o '" +
                              (dir / "m.png").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("8 x 8 map of 64 curves"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("note: 2 of 64 curves failed the analysis"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no_adhesion 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("segment_missing"), std::string::npos) << r.out;
  expect_png(dir / "m.png", 700, 640);
  r = afm::test::run_afm("plot map '" + kMap.string() + "'/*.csv.gz --quantity slope -o '" +
                         (dir / "m.svg").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = slurp(dir / "m.svg");
  for (const char* s : {"stage position x (µm)", "stage position y (µm)", "contact slope dd/dz (-)"})
    EXPECT_NE(svg.find(s), std::string::npos) << s;
  EXPECT_EQ(afm::test::run_afm("plot map '" + kSample.string() + "' -o '" + (dir / "x.svg").string() + "'").exit_code, 2);
  EXPECT_EQ(afm::test::run_afm("plot map '" + kMap.string() + "'/map_0_0.csv.gz --quantity nope -o x.svg").exit_code, 1);
  fs::remove_all(dir);
}

// ---- reports -------------------------------------------------------------------------------

TEST(PlotAdhesion, ThesisReport) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("reportthesis");
  auto r = afm::test::run_afm("report --thesis -o '" + (dir / "r.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = slurp(dir / "r.html");
  for (const char* s : {"Thesis reproduction (Lomboy 2012, chapter 3)", "Table 3.2: pull-off forces",
                        "Table 3.6: Hamaker constants in air", "named inconsistency", "Hamaker constants vs literature",
                        "Hamaker constant A (10⁻²⁰ J)", "Bergstrom", "table_3_6_3_7_hamaker.csv",
                        "every published cell reproduced or a named inconsistency"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  // The mica air DMT cell, computed and published (Table 3.6: 10.76).
  EXPECT_NE(html.find("<td>mica air A12</td><td>dmt</td><td class=\"num\">10.76</td><td class=\"num\">10.76</td><td>equal</td>"),
            std::string::npos);
  EXPECT_EQ(html.find("MISMATCH"), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org"));  // self-contained
  fs::remove_all(dir);
}

TEST(PlotAdhesion, ReportOnShippedMapAndCampaign) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("reportmap");
  auto r = afm::test::run_afm("report '" + kMap.string() + "'/*.csv.gz --max-figures 1 -o '" +
                              (dir / "m.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string html = slurp(dir / "m.html");
  for (const char* s : {"Force map", "8 x 8 cells from 64 curves", "2 of 64 curves failed", "Pull-off statistics",
                        "synthetic map", "stage position x (µm)", "contact point"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  // Group table: 62 analysed, 2 rejected.
  EXPECT_NE(html.find("<td>synthetic map</td><td class=\"num\">62</td><td class=\"num\">2</td>"), std::string::npos);
  r = afm::test::run_afm("report '" + (kData / "thesis-campaign").string() + "'/PC_0[0-5]*.csv.gz --max-figures 2 -o '" +
                         (dir / "p.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  html = slurp(dir / "p.html");
  EXPECT_NE(html.find("<td>PC</td><td class=\"num\">59</td><td class=\"num\">0</td><td>force (nN)</td>"),
            std::string::npos);
  EXPECT_NE(html.find("Pull-off distribution of PC (n = 59)"), std::string::npos);
  EXPECT_EQ(html.find("Force map"), std::string::npos);  // no grid positions
  fs::remove_all(dir);
}

// Issue 21, the HTML report: a JPK-style table of results per curve (grid cell, stage
// position, contact point, pull-off, snap-in, work, flags), files named below the folder
// the inputs share (not the full path on every row), and the map section kept when map
// files are mixed with a single curve. Expected values from data/README.md: cell (3, 4) at
// (1.5, 2) um with a 40 nm pull-off deflection; cell (0, 7) has no retract.
TEST(PlotAdhesion, ReportListsEveryCurveAndKeepsTheMapOfMixedInputs) {
  need_gnuplot();
  auto dir = afm::test::temp_dir("reportmixed");
  auto r = afm::test::run_afm("report '" + kMap.string() + "'/*.csv.gz '" + (kData / "samples/silica-sample.csv").string() +
                              "' --max-figures 1 -o '" + (dir / "m.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = slurp(dir / "m.html");
  EXPECT_NE(html.find("<h2>Results per curve</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Force map</h2>"), std::string::npos);
  EXPECT_NE(html.find("The map holds the 64 curves that carry a grid position; 1 curve without one"), std::string::npos);
  const auto row = html.find("<tr><td>force-map-8x8/map_3_4.csv.gz</td><td class=\"num\">0</td><td class=\"num\">3, 4</td>"
                             "<td class=\"num\">1.5, 2</td>");
  ASSERT_NE(row, std::string::npos) << html.substr(html.find("Results per curve"), 1500);
  // contact z, pull-off (nN), pull-off (nm): the three numbers after the position.
  std::vector<double> nums;
  for (std::size_t at = html.find("1.5, 2", row); nums.size() < 3;) {
    at = html.find("<td class=\"num\">", at + 1);
    nums.push_back(std::stod(html.substr(at + 16)));
  }
  EXPECT_NEAR(nums[2], 40.0, 1.0);                // pull-off deflection, nm
  EXPECT_NEAR(nums[1], 0.485 * nums[2], 0.02);    // force = k d, nN (2 decimals)
  EXPECT_NE(html.find("<td>force-map-8x8/map_0_7.csv.gz</td>"), std::string::npos);
  EXPECT_NE(html.find("segment_missing"), std::string::npos);
  // The full path is written once, in the provenance's list of input files, not on each row.
  const std::string full = (kMap / "map_3_4.csv.gz").string();
  std::size_t times = 0;
  for (auto at = html.find(full); at != std::string::npos; at = html.find(full, at + 1)) ++times;
  EXPECT_EQ(times, 1u);
  fs::remove_all(dir);
}
