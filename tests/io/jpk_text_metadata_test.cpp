// The metadata JPK has no field for: io::write_jpk_text writes it as `# libafm.<key>: <SI
// value>` lines and the jpk-text reader maps them back onto the typed metadata through
// the table the native format uses (src/io/metadata_keys.hpp). Round trips are exact
// (shortest round-trip digits); a malformed value is a ParseError naming line and key.
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

// Every typed metadata value libafm has, with values whose digits are not round numbers.
afm::ForceCurve full_curve() {
  afm::ForceCurve c;
  auto& m = c.meta;
  m.spring_constant_N_per_m = 0.4851;
  m.deflection_sensitivity_m_per_V = 45.13e-9;
  m.tip_radius_m = 19.73e-9;
  m.velocity_m_per_s = 1.03e-6;
  m.hamaker_J = 1.2345678901234e-19;
  m.cutoff_distance_m = 0.1651e-9;
  m.youngs_modulus_Pa = 70.7e9;
  m.poisson_ratio = 0.17;
  m.probe_youngs_modulus_Pa = 280.5e9;
  m.probe_poisson_ratio = 0.27;
  m.humidity = 0.437;
  m.ph = 6.8;
  m.ionic_strength_mol_per_m3 = 12.5;
  m.sample = "GGBFS";
  m.environment = "pH 7 water";
  m.time = "12:04:16";  // no ISO date: not in a `# date:` line, so libafm.time
  m.grid = afm::GridPosition{};
  m.grid->index = 7;
  m.grid->ix = 3;
  m.grid->iy = 1;
  afm::Segment a, r;
  a.kind = afm::SegmentKind::approach;
  a.label = "extend";
  r.kind = afm::SegmentKind::retract;
  r.label = "retract";
  for (int i = 0; i < 5; ++i) {
    a.z_m.push_back(i * 1e-9);
    a.deflection.push_back(i < 3 ? 0.0 : (i - 2) * 1e-9);
    r.z_m.push_back((4 - i) * 1e-9);
    r.deflection.push_back(i == 3 ? -2e-9 : 0.0);
  }
  c.segments = {a, r};
  return c;
}

afm::ForceCurve read_one(const fs::path& p) {
  auto all = afm::io::read_all(p);
  EXPECT_EQ(all.size(), 1u);
  return all.empty() ? afm::ForceCurve{} : all.front();
}

void expect_same_metadata(const afm::Metadata& b, const afm::Metadata& m, bool exact) {
  const struct {
    std::optional<double> afm::Metadata::*field;
    const char* name;
  } fields[] = {{&afm::Metadata::spring_constant_N_per_m, "spring constant"},
                {&afm::Metadata::deflection_sensitivity_m_per_V, "sensitivity"},
                {&afm::Metadata::tip_radius_m, "tip radius"},
                {&afm::Metadata::hamaker_J, "hamaker"},
                {&afm::Metadata::cutoff_distance_m, "cutoff"},
                {&afm::Metadata::youngs_modulus_Pa, "E"},
                {&afm::Metadata::poisson_ratio, "nu"},
                {&afm::Metadata::probe_youngs_modulus_Pa, "probe E"},
                {&afm::Metadata::probe_poisson_ratio, "probe nu"},
                {&afm::Metadata::humidity, "humidity"},
                {&afm::Metadata::ph, "pH"},
                {&afm::Metadata::ionic_strength_mol_per_m3, "ionic strength"}};
  for (const auto& f : fields) {
    const auto& x = b.*(f.field);
    const auto& y = m.*(f.field);
    ASSERT_TRUE(x.has_value() && y.has_value()) << f.name;
    if (exact)
      EXPECT_EQ(*x, *y) << f.name;
    else
      EXPECT_DOUBLE_EQ(*x, *y) << f.name;
  }
  EXPECT_EQ(b.sample, m.sample);
  EXPECT_EQ(b.environment, m.environment);
  EXPECT_EQ(b.time, m.time);
  ASSERT_TRUE(b.grid.has_value());
  EXPECT_EQ(b.grid->index, 7u);
  EXPECT_EQ(b.grid->ix, std::optional<std::size_t>(3));
  EXPECT_EQ(b.grid->iy, std::optional<std::size_t>(1));
}

// A small JPK text export with one extra header line.
std::string jpk_with(const std::string& header_line) {
  std::string block = "# springConstant: 0.5\n# columns: height vDeflection\n# units: m m\n#\n";
  return "# TEXT EXPORT\n" + header_line + "\n#\n# segmentIndex: 0\n# segment: extend\n" + block +
         "3e-9 0\n2e-9 0\n1e-9 1e-9\n" + header_line + "\n#\n# segmentIndex: 1\n# segment: retract\n" +
         block + "1e-9 1e-9\n2e-9 -1e-9\n3e-9 0\n";
}

afm::ForceCurve read_text(const std::string& name, const std::string& text) {
  const auto dir = afm::test::temp_dir("jpk_text_metadata");
  afm::test::write_file(dir / name, text);
  return read_one(dir / name);
}

}  // namespace

TEST(JpkTextMetadata, EveryKeyComesBackExactly) {
  const auto c = full_curve();
  const auto dir = afm::test::temp_dir("jpk_text_metadata");
  afm::io::write_jpk_text(c, dir / "full.txt");
  const auto b = read_one(dir / "full.txt");
  EXPECT_EQ(b.meta.format, "jpk-text");
  expect_same_metadata(b.meta, c.meta, /*exact=*/true);
  // Nothing of it left behind as an untyped extra key.
  for (const auto& [k, v] : b.meta.extra) EXPECT_NE(k.rfind("libafm.", 0), 0u) << k << " = " << v;
  // The file says it in SI (the value written is the shortest that reads back).
  std::ostringstream os;
  afm::io::write_jpk_text(c, os);
  EXPECT_NE(os.str().find("# libafm.tip_radius: 1.973e-08\n"), std::string::npos);
  EXPECT_NE(os.str().find("# libafm.ionic_strength: 12.5\n"), std::string::npos);  // mol/m^3
  EXPECT_NE(os.str().find("# libafm.time: 12:04:16\n"), std::string::npos);
  fs::remove_all(dir);
}

TEST(JpkTextMetadata, SameValuesAsTheNativeFormat) {
  // The same table serves the native format (display units there): jpk-text -> native ->
  // read gives the values jpk-text gave (to the last bit but for the unit scaling).
  const auto dir = afm::test::temp_dir("jpk_text_metadata");
  afm::io::write_jpk_text(full_curve(), dir / "a.txt");
  const auto from_jpk = read_one(dir / "a.txt");
  afm::io::write_native(from_jpk, dir / "a.csv");
  const auto from_native = read_one(dir / "a.csv");
  EXPECT_EQ(from_native.meta.format, "native");
  expect_same_metadata(from_native.meta, from_jpk.meta, /*exact=*/false);
  fs::remove_all(dir);
}

TEST(JpkTextMetadata, WithoutLibafmLinesNothingIsInvented) {
  const auto c = read_text("plain.txt", jpk_with("# data-description.instrument: JPK00000"));
  EXPECT_EQ(c.meta.instrument, "JPK00000");
  EXPECT_EQ(*c.meta.spring_constant_N_per_m, 0.5);
  EXPECT_FALSE(c.meta.tip_radius_m || c.meta.hamaker_J || c.meta.cutoff_distance_m || c.meta.humidity);
  EXPECT_TRUE(c.meta.sample.empty());
  // An unknown libafm.* key stays an extra key, as any other header key.
  const auto u = read_text("unknown.txt", jpk_with("# libafm.source_format: ibw"));
  EXPECT_EQ(u.meta.extra.at("libafm.source_format"), "ibw");
  const auto t = read_text("typed.txt", jpk_with("# libafm.tip_radius: 2e-08"));
  ASSERT_TRUE(t.meta.tip_radius_m.has_value());
  EXPECT_EQ(*t.meta.tip_radius_m, 2e-8);
}

TEST(JpkTextMetadata, MalformedValuesNameLineKeyAndExpectation) {
  struct Case {
    const char* line;
    const char* expected;
  };
  const Case cases[] = {
      {"# libafm.tip_radius: twenty", "libafm.tip_radius: expected a finite number in m, found 'twenty'"},
      {"# libafm.tip_radius: 20nm", "expected a finite number in m, found '20nm'"},
      {"# libafm.hamaker: nan", "libafm.hamaker: expected a finite number in J, found 'nan'"},
      {"# libafm.youngs_modulus: inf", "expected a finite number in Pa"},
      {"# libafm.tip_radius: -2e-08", "libafm.tip_radius: expected a positive value, found '-2e-08'"},
      {"# libafm.cutoff_distance: 0", "expected a positive value, found '0'"},
      {"# libafm.humidity: 45", "libafm.humidity: expected a relative humidity in 0..1"},
      {"# libafm.ph: ", "libafm.ph: expected a finite number, found ''"},
      {"# libafm.grid_ix: 2.5", "libafm.grid_ix: expected a grid index (integer >= 0), found '2.5'"},
  };
  for (const auto& c : cases) {
    try {
      read_text("bad.txt", jpk_with(c.line));
      ADD_FAILURE() << c.line << ": no error";
    } catch (const afm::ParseError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(c.expected), std::string::npos) << what;
      EXPECT_NE(what.find("bad.txt"), std::string::npos) << what;
      EXPECT_NE(what.find("line 2"), std::string::npos) << what;  // the header line
      EXPECT_NE(what.find("JPK text reader"), std::string::npos) << what;
    }
  }
}
