// The JPK archive reader against the oracles of shared/data/real/SOURCES.md (JPK section).
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <set>

#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io/format.hpp"
#include "io/jpk.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::SegmentKind;
using afm::io::detail::jpk::Archive;

namespace {

fs::path jpk_file(const std::string& name) { return afm::test::real_file("jpk/" + name); }

Archive open_archive(const std::string& name) {
  return Archive(afm::io::detail::load_file(jpk_file(name)));
}

afm::ForceCurve only_curve(const std::string& name, const afm::io::ReadOptions& o = {}) {
  auto curves = afm::io::read_all(jpk_file(name), o);
  EXPECT_EQ(curves.size(), 1u) << name;
  return curves.at(0);
}

#define EXPECT_REL(actual, expected, rtol)                                          \
  EXPECT_NEAR((actual), (expected), std::abs(static_cast<double>(expected)) * (rtol)) \
      << "relative tolerance " << (rtol)

bool any_warning_has(const afm::ForceCurve& c, const std::string& text) {
  for (const auto& w : c.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

double mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

std::string missing_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const afm::MissingMetadata& e) {
    return e.what();
  }
  return "<no MissingMetadata thrown>";
}

const char* const kAllJpk[] = {
    "fmt-jpk-cc_pr14-brain-2021.06.30.jpk-force",
    "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force",
    "fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294.jpk-force",
    "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data",
    "fmt-jpk-fd_flipsign_2015.05.22-15.31.49.352.jpk-force",
    "fmt-jpk-fd_map-data-reference-points.jpk-force-map",
    "fmt-jpk-fd_map0d_extracted.jpk-force-map",
    "fmt-jpk-fd_map2x2_extracted.jpk-force-map",
    "fmt-jpk-fd_qi-data-2021.04.13.jpk-qi-series",
    "fmt-jpk-fd_single-modified_2023.jpk-force",
    "fmt-jpk-fd_single_bad_GWAT_2017-10-17.jpk-force",
    "fmt-jpk-fd_single_bad_bead7_2017-04-27.jpk-force",
    "fmt-jpk-fd_single_tilted-baseline-drift-mitotic_2021-01-29.jpk-force",
    "fmt-jpk-fd_single_tilted-baseline-shift-adyp_2023-06-26.jpk-force",
    "fmt-jpk-fd_spot3-0192.jpk-force",
    "fmt-jpk-sr_cell1-0008.jpk-force",
    "map-data-2021.11.05-17.37.44.432.jpk-force-map",
    "sample.jpk-force",
};

}  // namespace

TEST(JpkReader, EveryRealFileIsDetectedByContentAndLoads) {
  for (const char* name : kAllJpk) {
    SCOPED_TRACE(name);
    EXPECT_EQ(afm::io::detect_format(jpk_file(name)), "jpk");
    auto curves = afm::io::read_all(jpk_file(name));
    ASSERT_FALSE(curves.empty());
    for (const auto& c : curves) {
      EXPECT_EQ(c.meta.format, "jpk");
      ASSERT_GE(c.segments.size(), 1u);
      for (const auto& s : c.segments) {
        EXPECT_EQ(s.deflection.size(), s.z_m.size());
        EXPECT_EQ(s.deflection_unit, afm::DeflectionUnit::volt);
        for (double z : s.z_m) ASSERT_TRUE(std::isfinite(z));
      }
    }
  }
}

TEST(JpkReader, Spot3ForceHeightsTimeAndCalibration) {
  const std::string name = "fmt-jpk-fd_spot3-0192.jpk-force";
  auto c = only_curve(name);
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.total_points(), 4000u);
  EXPECT_EQ(c.segments[0].size(), 2000u);
  EXPECT_EQ(c.segments[1].size(), 2000u);
  EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
  EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
  EXPECT_EQ(c.segments[0].label, "extend");
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.043493666407368466);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 7.000143623002982e-08);
  EXPECT_DOUBLE_EQ(c.force_N(0)[0], -5.145579192349918e-10);
  // z = -(height, calibrated slot); the measured height is strainGaugeHeight (nominal).
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[0], -2.8783223430683289e-05);
  EXPECT_DOUBLE_EQ(c.segments[0].height_measured_m[0], -2.2815672438768612e-05);
  // Approach z increases toward the sample.
  EXPECT_GT(c.segments[0].z_m.back(), c.segments[0].z_m.front());
  EXPECT_LT(c.segments[1].z_m.back(), c.segments[1].z_m.front());
  // afmformats' z range (of height (piezo)) over the curve.
  double lo = 1e9, hi = -1e9;
  for (const auto& s : c.segments)
    for (double z : s.z_m) lo = std::min(lo, z), hi = std::max(hi, z);
  EXPECT_REL(hi - lo, 4.280850000996709e-06, 1e-12);
  // nanite: tip position = height (measured) + F/k, in JPK's sign.
  EXPECT_REL(-c.segments[0].height_measured_m[0] + c.force_N(0)[0] / c.spring_constant(),
             2.2803841798545836e-05, 1e-13);
  // Time: 2000 points over 0.9999999999999998 s; segment 1 starts at segment 0's duration.
  EXPECT_DOUBLE_EQ(c.segments[0].time_s[0], 0.0);
  EXPECT_DOUBLE_EQ(c.segments[0].time_s[100], 0.05);
  EXPECT_NEAR(c.segments[1].time_s[0], 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(*c.segments[1].duration_s, 0.9999999999999998);
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 5e-6);
  EXPECT_EQ(c.meta.instrument, "A0042-CellHesion");
  EXPECT_EQ(c.meta.software, "4.0.43");
  EXPECT_EQ(c.meta.date, "2016-03-31");
  EXPECT_EQ(c.meta.time, "17:51:14.543");  // written 17\:51\:14.543
  EXPECT_EQ(c.meta.extra.at("user"), "katrin");
  EXPECT_TRUE(any_warning_has(c, "force-segments.count=3"));
  ASSERT_TRUE(c.meta.grid);
  EXPECT_DOUBLE_EQ(*c.meta.grid->x_m, -1.6666666666666667e-5);
  EXPECT_FALSE(c.meta.grid->ix);
}

TEST(JpkReader, Spot3ChannelsInJpkSlots) {
  auto a = open_archive("fmt-jpk-fd_spot3-0192.jpk-force");
  EXPECT_EQ(a.type(), "force-scan-series");
  EXPECT_EQ(a.curve_count(), 1u);
  EXPECT_EQ(a.segment_count(0), 2u);
  EXPECT_EQ(a.channel_names(0, 0), (std::vector<std::string>{"height", "vDeflection", "strainGaugeHeight"}));
  auto volts = a.channel(0, 0, "height", "volts");
  EXPECT_DOUBLE_EQ(volts.values[0], 50.425720226584403);
  EXPECT_EQ(volts.unit, "V");
  EXPECT_DOUBLE_EQ(a.channel(0, 0, "height", "nominal").values[0], 4.9574279773415606e-05);
  auto cal = a.channel(0, 0, "height", "calibrated");
  EXPECT_DOUBLE_EQ(cal.values[0], 2.8783223430683289e-05);
  EXPECT_EQ(cal.unit, "m");
  EXPECT_EQ(a.channel(0, 0, "height").slot, "calibrated");  // the default slot
  // strainGaugeHeight: volts -> absolute -> nominal (not the conversions.list order).
  EXPECT_DOUBLE_EQ(a.channel(0, 0, "strainGaugeHeight", "nominal").values[0], 2.2815672438768612e-05);
  auto force = a.channel(0, 0, "vDeflection", "force");
  EXPECT_DOUBLE_EQ(force.values[0], -5.145579192349918e-10);
  EXPECT_EQ(force.unit, "N");
  EXPECT_EQ(force.entry, "segments/0/channels/vDeflection.dat");
  EXPECT_EQ(a.channel(0, 1, "vDeflection", "raw").values[0], 3762.0);
  EXPECT_THROW(a.channel(0, 0, "height", "distance"), afm::ParseError);
  EXPECT_THROW(a.channel(0, 0, "strainGaugeHeight", "calibrated"), afm::ParseError);  // defined=false
  EXPECT_THROW(a.channel(0, 0, "hDeflection"), afm::ParseError);
}

TEST(JpkReader, Map2x2GridPositionsAndCurve2) {
  const auto path = jpk_file("fmt-jpk-fd_map2x2_extracted.jpk-force-map");
  auto reader = afm::io::open(path);
  EXPECT_EQ(reader->format(), "jpk");
  EXPECT_EQ(*reader->size_hint(), 4u);
  std::vector<afm::ForceCurve> curves;
  while (auto c = reader->next()) curves.push_back(std::move(*c));
  ASSERT_EQ(curves.size(), 4u);
  const std::size_t ix[] = {0, 9, 9, 0}, iy[] = {0, 0, 9, 9};
  const double x_um[] = {31.972656250000004, 571.8359375000001, 571.8359375000001, 31.855468750000004};
  const double y_um[] = {-753.5351562500001, -753.90625, -213.73046875000003, -213.73046875000003};
  const std::size_t n_ext[] = {12030, 12030, 1627, 4141}, n_ret[] = {12030, 12030, 1599, 4069};
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    const auto& c = curves[i];
    ASSERT_TRUE(c.meta.grid);
    EXPECT_EQ(c.meta.grid->index, i);
    EXPECT_EQ(*c.meta.grid->ix, ix[i]);
    EXPECT_EQ(*c.meta.grid->iy, iy[i]);
    EXPECT_EQ(*c.meta.grid->nx, 10u);
    EXPECT_EQ(*c.meta.grid->ny, 10u);
    EXPECT_REL(*c.meta.grid->x_m, x_um[i] * 1e-6, 1e-14);
    EXPECT_REL(*c.meta.grid->y_m, y_um[i] * 1e-6, 1e-14);
    ASSERT_EQ(c.segments.size(), 2u);
    EXPECT_EQ(c.segments[0].size(), n_ext[i]);
    EXPECT_EQ(c.segments[1].size(), n_ret[i]);
    // No style in the segment header: it comes from shared force-segment-header-info.
    EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
    EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
    EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.015481694150356324);
    EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 6.425794778156255e-08);
  }
  const auto& c2 = curves[2];
  EXPECT_DOUBLE_EQ(c2.force_N(0)[0], -5.8540192943834714e-10);
  EXPECT_DOUBLE_EQ(-c2.segments[0].height_measured_m[0], 1.001727719556085e-04);
  EXPECT_REL(*c2.segments[0].duration_s + *c2.segments[1].duration_s, 1.6089775561097257, 1e-12);
}

TEST(JpkReader, ForceScalesWithAnOverriddenSpringConstant) {
  const auto path = jpk_file("fmt-jpk-fd_map2x2_extracted.jpk-force-map");
  afm::io::ReadOptions o;
  o.overrides.spring_constant_N_per_m = 0.02;
  auto plain = afm::io::read_all(path);
  auto over = afm::io::read_all(path, o);
  ASSERT_EQ(over.size(), 4u);
  EXPECT_REL(over[2].force_N(0)[0], -5.8540192943834714e-10 * 0.02 / 0.015481694150356324, 1e-13);
  EXPECT_REL(over[3].force_N(1)[100], plain[3].force_N(1)[100] * 0.02 / 0.015481694150356324, 1e-13);
}

TEST(JpkReader, Map0d) {
  auto c = only_curve("fmt-jpk-fd_map0d_extracted.jpk-force-map");
  EXPECT_EQ(c.segments[0].size(), 12030u);
  EXPECT_EQ(c.segments[1].size(), 12030u);
  EXPECT_DOUBLE_EQ(c.force_N(0)[0], -4.7426862623854873e-10);
  EXPECT_DOUBLE_EQ(-c.segments[0].height_measured_m[0], 7.0554296897149161e-05);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.015481694150356324);
}

TEST(JpkReader, MapWithNonContiguousIndices) {
  auto curves = afm::io::read_all(jpk_file("fmt-jpk-fd_map-data-reference-points.jpk-force-map"));
  ASSERT_EQ(curves.size(), 3u);
  const std::size_t index[] = {109, 129, 416};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const auto& g = *curves[i].meta.grid;
    EXPECT_EQ(g.index, index[i]);
    EXPECT_EQ(*g.nx, 25u);
    EXPECT_EQ(*g.ny, 25u);
    EXPECT_EQ(curves[i].segments[0].size(), 10000u);
    EXPECT_EQ(curves[i].segments[1].size(), 4000u);
    EXPECT_DOUBLE_EQ(*curves[i].segments[0].duration_s, 5.0);
    EXPECT_DOUBLE_EQ(*curves[i].segments[1].duration_s, 2.0);
    EXPECT_DOUBLE_EQ(*curves[i].meta.spring_constant_N_per_m, 0.010950848060582613);
    EXPECT_DOUBLE_EQ(*curves[i].meta.deflection_sensitivity_m_per_V, 8.467083788380108e-08);
  }
  // Row 4 runs left to right, row 5 (back-and-forth) right to left.
  EXPECT_EQ(*curves[0].meta.grid->iy, 109u / 25u);
  EXPECT_EQ(*curves[0].meta.grid->ix, 109u % 25u);
  EXPECT_EQ(*curves[1].meta.grid->iy, 5u);
  EXPECT_EQ(*curves[1].meta.grid->ix, 24u - 129u % 25u);
}

TEST(JpkReader, QiDataMap) {
  auto curves = afm::io::read_all(jpk_file("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data"));
  ASSERT_EQ(curves.size(), 4u);
  EXPECT_DOUBLE_EQ(curves[0].force_N(0)[0], -1.269014596090597e-10);
  EXPECT_DOUBLE_EQ(-curves[0].segments[0].height_measured_m[0], 4.716154783699957e-06);
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    const auto& c = curves[i];
    EXPECT_EQ(*c.meta.grid->ix, i);
    EXPECT_EQ(*c.meta.grid->iy, 0u);
    EXPECT_EQ(*c.meta.grid->nx, 128u);
    EXPECT_EQ(c.meta.instrument, "JPK01496-H-18-0132");
    EXPECT_EQ(c.meta.software, "6.1.157");
    EXPECT_EQ(c.meta.extra.at("jpk_type"), "quantitative-imaging-map");
    EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.03011408349962541);
    EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 2.4459525780419943e-08);
    EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
    EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
    EXPECT_EQ(c.segments[1].size(), 300u);
  }
  EXPECT_EQ(curves[2].segments[0].size(), 297u);  // cut short by the instrument
  EXPECT_DOUBLE_EQ(*curves[0].segments[0].duration_s, 0.028);
}

TEST(JpkReader, QiSeriesSingleCurveWithDifferentRates) {
  auto c = only_curve("fmt-jpk-fd_qi-data-2021.04.13.jpk-qi-series");
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].size(), 1000u);
  EXPECT_EQ(c.segments[1].size(), 1000u);
  EXPECT_DOUBLE_EQ(*c.segments[0].duration_s, 0.2);
  EXPECT_DOUBLE_EQ(*c.segments[1].duration_s, 0.02);
  EXPECT_NEAR(c.segments[0].time_s[1] - c.segments[0].time_s[0], 0.2 / 1000, 1e-15);
  EXPECT_NEAR(c.segments[1].time_s[1] - c.segments[1].time_s[0], 0.02 / 1000, 1e-15);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 35.028);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 9.76e-09);
  EXPECT_EQ(c.meta.extra.at("jpk_type"), "quantitative-imaging-series");
}

TEST(JpkReader, JpkaySampleWithLyingPointCountAndMissingChannels) {
  const std::string name = "sample.jpk-force";
  auto c = only_curve(name);
  ASSERT_EQ(c.segments.size(), 1u);
  EXPECT_EQ(c.segments[0].size(), 1000u);
  EXPECT_EQ(c.segments[0].kind, SegmentKind::retract);
  EXPECT_REL(c.force_N(0)[0], -2.98158446715e-11, 1e-11);
  EXPECT_TRUE(any_warning_has(c, "header says 78635"));
  EXPECT_TRUE(any_warning_has(c, "hDeflection is listed but has no data"));
  EXPECT_TRUE(any_warning_has(c, "capacitiveSensorHeight is listed but has no data"));
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.01529211140472191);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 7.730641603896163e-08);
  EXPECT_EQ(c.meta.time, "18:19:01.194");
  // The time step comes from the header's point count: 15.727 s / 78635 points.
  EXPECT_REL(c.segments[0].time_s[1], 15.726999999999999 / 78635, 1e-12);
  auto a = open_archive(name);
  auto v = a.channel(0, 0, "vDeflection", "raw");
  EXPECT_EQ(v.values.size(), 1000u);
  EXPECT_EQ(v.declared_points, 78635u);
  EXPECT_EQ(v.values[0], -4454604.0);
  EXPECT_EQ(a.channel(0, 0, "height", "raw").values[0], 468876141.0);
  EXPECT_REL(a.channel(0, 0, "height", "nominal").values[0], 3.90831266155e-05, 1e-11);
}

TEST(JpkReader, StressRelaxationFourSegments) {
  auto c = only_curve("fmt-jpk-sr_cell1-0008.jpk-force");
  ASSERT_EQ(c.segments.size(), 4u);
  const SegmentKind kinds[] = {SegmentKind::dwell, SegmentKind::approach, SegmentKind::dwell,
                               SegmentKind::retract};
  const std::size_t sizes[] = {256, 2048, 7680, 1951};
  const double mean_force[] = {-1.1667527118459774e-07, 1.2185861117864535e-08,
                               2.3613889957445826e-08, -1.4864363676098427e-07};
  const double mean_time[] = {0.498046875, 1.499755859375, 16.998046875, 32.47607421875};
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(c.segments[i].kind, kinds[i]);
    EXPECT_EQ(c.segments[i].size(), sizes[i]);
    EXPECT_REL(mean(c.force_N(i)), mean_force[i], 1e-12);
    EXPECT_REL(mean(c.segments[i].time_s), mean_time[i], 1e-12);
  }
  EXPECT_REL(c.segments[3].time_s[20], 32.009765625, 1e-12);
  EXPECT_REL(c.force_N(1)[1], -1.1663463779185065e-07, 1e-12);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 1.0677);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 1.1028e-07);
}

TEST(JpkReader, CreepComplianceThreeSegments) {
  for (const char* name : {"fmt-jpk-cc_pr14-brain-2021.06.30.jpk-force",
                           "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force"}) {
    SCOPED_TRACE(name);
    auto c = only_curve(name);
    ASSERT_EQ(c.segments.size(), 3u);
    EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
    EXPECT_EQ(c.segments[1].kind, SegmentKind::dwell);
    EXPECT_EQ(c.segments[2].kind, SegmentKind::retract);
    for (const auto& s : c.segments) {
      EXPECT_EQ(s.size(), 3000u);
      EXPECT_REL(*s.duration_s, 3.0, 1e-12);
      // measuredHeight is the one height sensor present in all three segments.
      EXPECT_EQ(s.height_measured_m.size(), 3000u);
    }
    EXPECT_REL(*c.meta.spring_constant_N_per_m, 0.061, 1e-15);
    EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 6.086e-08);
    EXPECT_EQ(c.meta.extra.at("jpk_height_measured_channel"), "-measuredHeight (nominal)");
    EXPECT_DOUBLE_EQ(c.segments[2].time_s[0], 6.0);
  }
}

TEST(JpkReader, NineSegmentMapWithModulation) {
  const auto path = jpk_file("map-data-2021.11.05-17.37.44.432.jpk-force-map");
  auto reader = afm::io::open(path);
  EXPECT_EQ(*reader->size_hint(), 16u);
  const SegmentKind kinds[] = {SegmentKind::approach,   SegmentKind::dwell,      SegmentKind::modulation,
                               SegmentKind::modulation, SegmentKind::modulation, SegmentKind::modulation,
                               SegmentKind::modulation, SegmentKind::modulation, SegmentKind::retract};
  const std::size_t sizes[] = {1200, 1024, 2000, 2000, 4000, 4000, 1000, 4000, 1200};
  const double durations[] = {0.6000000000000001, 0.5, 0.06666666666666667, 3.3333333333333335,
                              0.2, 0.6666666666666666, 5.0, 2.0, 0.6000000000000001};
  std::set<std::pair<std::size_t, std::size_t>> cells;
  std::size_t n = 0;
  while (auto c = reader->next()) {
    SCOPED_TRACE(n);
    ASSERT_EQ(c->segments.size(), 9u);
    for (std::size_t s = 0; s < 9; ++s) {
      EXPECT_EQ(c->segments[s].kind, kinds[s]);
      if (s > 0) {
        EXPECT_EQ(c->segments[s].size(), sizes[s]);  // extends may stop at the setpoint
      }
    }
    if (n == 0) {
      EXPECT_EQ(c->segments[0].size(), 1200u);
      for (std::size_t s = 0; s < 9; ++s) EXPECT_DOUBLE_EQ(*c->segments[s].duration_s, durations[s]);
      EXPECT_DOUBLE_EQ(c->segments[2].time_s[0], 0.6000000000000001 + 0.5);
    }
    EXPECT_EQ(*c->meta.grid->nx, 4u);
    cells.insert({*c->meta.grid->ix, *c->meta.grid->iy});
    EXPECT_DOUBLE_EQ(*c->meta.spring_constant_N_per_m, 0.009727186009888375);
    EXPECT_DOUBLE_EQ(*c->meta.deflection_sensitivity_m_per_V, 3.8481407868505814e-08);
    ++n;
  }
  EXPECT_EQ(n, 16u);
  EXPECT_EQ(cells.size(), 16u);  // every cell of the 4x4 grid exactly once
}

TEST(JpkReader, DegenerateShortSegmentsLoadWithWarnings) {
  auto bead = only_curve("fmt-jpk-fd_single_bad_bead7_2017-04-27.jpk-force");
  ASSERT_EQ(bead.segments.size(), 2u);
  EXPECT_EQ(bead.segments[0].size(), 3u);
  EXPECT_EQ(bead.segments[1].size(), 1u);
  EXPECT_TRUE(any_warning_has(bead, "only 3 points"));
  EXPECT_TRUE(any_warning_has(bead, "only 1 point"));
  EXPECT_EQ(bead.force_N(1).size(), 1u);
  EXPECT_DOUBLE_EQ(*bead.meta.spring_constant_N_per_m, 0.03414201260064773);
  EXPECT_DOUBLE_EQ(*bead.meta.deflection_sensitivity_m_per_V, 8.284783223943816e-08);
  auto gwat = only_curve("fmt-jpk-fd_single_bad_GWAT_2017-10-17.jpk-force");
  EXPECT_EQ(gwat.segments[0].size(), 1u);
  EXPECT_EQ(gwat.segments[1].size(), 12500u);
  EXPECT_DOUBLE_EQ(*gwat.meta.spring_constant_N_per_m, 0.03360288327451574);
}

TEST(JpkReader, OtherSinglesCarryTheirCalibration) {
  auto flip = only_curve("fmt-jpk-fd_flipsign_2015.05.22-15.31.49.352.jpk-force");
  EXPECT_EQ(flip.segments[0].size(), 10000u);
  EXPECT_EQ(flip.segments[1].size(), 4000u);
  EXPECT_DOUBLE_EQ(*flip.meta.spring_constant_N_per_m, 0.01868898956509838);
  EXPECT_DOUBLE_EQ(*flip.meta.deflection_sensitivity_m_per_V, 6.467548816068359e-08);
  auto drift = only_curve("fmt-jpk-fd_single_tilted-baseline-drift-mitotic_2021-01-29.jpk-force");
  EXPECT_EQ(drift.segments[0].size(), 16644u);
  EXPECT_EQ(drift.segments[1].size(), 16292u);
  EXPECT_DOUBLE_EQ(*drift.meta.spring_constant_N_per_m, 0.04708512347154938);
  EXPECT_DOUBLE_EQ(*drift.meta.deflection_sensitivity_m_per_V, 2.6502687587493763e-08);
  auto shift = only_curve("fmt-jpk-fd_single_tilted-baseline-shift-adyp_2023-06-26.jpk-force");
  EXPECT_EQ(shift.segments[0].size(), 4096u);
  EXPECT_DOUBLE_EQ(*shift.meta.spring_constant_N_per_m, 0.08806028859181485);
  EXPECT_DOUBLE_EQ(*shift.meta.deflection_sensitivity_m_per_V, 2.1943503797394135e-08);
}

TEST(JpkReader, CalibrationCurveHasNoSensitivity) {
  auto c = only_curve("fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294.jpk-force");
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].size(), 2048u);
  EXPECT_FALSE(c.meta.deflection_sensitivity_m_per_V);
  EXPECT_FALSE(c.meta.spring_constant_N_per_m);
  EXPECT_NE(missing_message([&] { c.deflection_m(0); }).find("missing metadata: sensitivity"),
            std::string::npos);
  // Force needs both; with k given it is the sensitivity that is missing.
  EXPECT_THROW(c.force_N(0), afm::MissingMetadata);
  afm::io::ReadOptions o;
  o.overrides.spring_constant_N_per_m = 0.05;
  auto ck = only_curve("fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294.jpk-force", o);
  EXPECT_NE(missing_message([&] { ck.force_N(0); }).find("missing metadata: sensitivity"),
            std::string::npos);
}

TEST(JpkReader, ModifiedFileWithoutSpringConstantAndOverrides) {
  const std::string name = "fmt-jpk-fd_single-modified_2023.jpk-force";
  auto c = only_curve(name);
  EXPECT_EQ(c.segments[0].size(), 10000u);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 8.932268680909602e-08);
  EXPECT_NE(missing_message([&] { c.force_N(0); }).find("missing metadata: spring constant"),
            std::string::npos);
  afm::io::ReadOptions k12;
  k12.overrides.spring_constant_N_per_m = 12.0;
  EXPECT_NEAR(only_curve(name, k12).force_N(0)[0], -5.261711536426128e-07, 1e-12);
  afm::io::ReadOptions both;
  both.overrides.spring_constant_N_per_m = 10.0;
  both.overrides.deflection_sensitivity_m_per_V = 0.05;
  EXPECT_REL(only_curve(name, both).force_N(0)[0], -0.2454449015321114, 1e-12);
}

TEST(JpkReader, InspectPrintsGridSegmentsAndCalibration) {
  const auto map = jpk_file("fmt-jpk-fd_map2x2_extracted.jpk-force-map");
  auto r = afm::test::run_afm("inspect --json '" + map.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  const auto& f = j["files"][0];
  EXPECT_EQ(f["format"], "jpk");
  ASSERT_EQ(f["curves"].size(), 4u);
  EXPECT_EQ(f["curves"][1]["grid"]["ix"], 9);
  EXPECT_EQ(f["curves"][2]["grid"]["iy"], 9);
  EXPECT_EQ(f["curves"][2]["segments"][0]["points"], 1627);
  EXPECT_EQ(f["curves"][2]["segments"][1]["kind"], "retract");
  EXPECT_DOUBLE_EQ(f["curves"][0]["spring_constant_N_per_m"].get<double>(), 0.015481694150356324);
  auto t = afm::test::run_afm("inspect '" + jpk_file("fmt-jpk-sr_cell1-0008.jpk-force").string() + "'");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("format: jpk"), std::string::npos);
  EXPECT_NE(t.out.find("segment 3 retract (retract): 1951 points"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("spring constant 1.0677 N/m"), std::string::npos) << t.out;
}
