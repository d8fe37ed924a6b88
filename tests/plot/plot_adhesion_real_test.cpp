// Force maps and the report on the real instrument files of ../shared/data/real
// (SOURCES.md): JPK .jpk-force-map, .jpk-qi-data and a Bruker NanoScope force volume.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "afm/adhesion.hpp"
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

// Builds the map from the file and checks every cell against the per-curve analysis.
afm::figures::ForceMapBuilder map_of(const fs::path& file, std::size_t expected_curves) {
  afm::figures::ForceMapBuilder map;
  auto reader = afm::io::open(file);
  std::size_t n = 0;
  std::vector<std::pair<std::pair<std::size_t, std::size_t>, std::optional<double>>> expected;
  while (auto c = reader->next()) {
    map.add(*c);
    ++n;
    const auto& g = *c->meta.grid;
    const std::size_t ix = g.ix ? *g.ix : g.index % *g.nx, iy = g.iy ? *g.iy : g.index / *g.nx;
    std::optional<double> v;
    try {
      const auto r = afm::adhesion::analyze_pulloff(*c);
      if (r.ok()) v = r.pulloff_force_N ? *r.pulloff_force_N : *r.pulloff_deflection_m;
    } catch (const afm::MissingMetadata&) {
    }
    expected.push_back({{ix, iy}, v});
  }
  EXPECT_EQ(n, expected_curves) << file;
  for (const auto& [cell, v] : expected) {
    const double got = map.value(cell.first, cell.second);
    if (v) {
      EXPECT_DOUBLE_EQ(got, *v) << file << " cell " << cell.first << "," << cell.second;
    } else {
      EXPECT_TRUE(std::isnan(got)) << file << " cell " << cell.first << "," << cell.second;
    }
  }
  return map;
}
}  // namespace

TEST(PlotAdhesionReal, JpkForceMap4x4) {
  const auto f = afm::test::real_file("jpk/map-data-2021.11.05-17.37.44.432.jpk-force-map");
  auto map = map_of(f, 16);
  EXPECT_EQ(map.nx(), 4u);
  EXPECT_EQ(map.ny(), 4u);
  const auto h = map.heat_map();
  EXPECT_EQ(h.values.size(), 16u);
  EXPECT_EQ(h.x_label, "stage position x (µm)");
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed";
  auto dir = afm::test::temp_dir("realmap");
  afm::plot::render(h, dir / "m.png", {640, 600});
  auto img = afm::test::read_png(dir / "m.png");
  EXPECT_EQ(img.width, 640u);
  EXPECT_EQ(img.height, 600u);
  EXPECT_GT(afm::test::ink_fraction(img), 0.01);
  fs::remove_all(dir);
}

TEST(PlotAdhesionReal, QiDataAndNanoscopeForceVolume) {
  // QI: 4 curves of a 128 x 128 grid; the other cells are missing (NaN), never a crash.
  auto qi = map_of(afm::test::real_file("jpk/fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data"), 4);
  EXPECT_EQ(qi.missing(), qi.nx() * qi.ny() - 4);
  EXPECT_NE(qi.note().find("grid cells have no curve"), std::string::npos) << qi.note();
  auto fv = map_of(afm::test::real_file("nanoscope/20200903_Egel2.0_00023.spm"), 256);
  EXPECT_EQ(fv.nx(), 16u);
  EXPECT_EQ(fv.ny(), 16u);
  EXPECT_EQ(fv.missing(), 0u);
}

TEST(PlotAdhesionReal, ReportOnJpkForceMap) {
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed";
  auto dir = afm::test::temp_dir("realreport");
  const auto f = afm::test::real_file("jpk/map-data-2021.11.05-17.37.44.432.jpk-force-map");
  auto r = afm::test::run_afm("report '" + f.string() + "' -o '" + (dir / "r.html").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = slurp(dir / "r.html");
  for (const char* s : {"Force map", "4 x 4 cells from 16 curves", "Pull-off statistics", "<svg",
                        "map-data-2021.11.05-17.37.44.432.jpk-force-map"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  auto m = afm::test::run_afm("plot map '" + f.string() + "' -o '" + (dir / "m.svg").string() + "'");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.out.find("4 x 4 map of 16 curves"), std::string::npos) << m.out;
  fs::remove_all(dir);
}
