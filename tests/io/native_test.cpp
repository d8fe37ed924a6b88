#include <gtest/gtest.h>

#include <sstream>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

TEST(NativeReader, ReadsMetadataSegmentsAndUnits) {
  auto dir = afm::test::temp_dir("native");
  auto p = dir / "c.csv";
  afm::test::write_file(p,
                        "# afm-curve: 1\n# spring_constant: 0.485 N/m\n"
                        "# deflection_sensitivity: 45.1 nm/V\n# tip_radius: 19.7 nm\n"
                        "# velocity: 1 um/s\n# probe: Si3N4\n# sample: silica\n"
                        "# environment: air\n# hamaker: 1.2e-19 J\n# custom_key: hello\n"
                        "segment,z_nm,deflection_nm\n"
                        "approach,0.0,0.012\napproach,1.0,0.5\napproach,2.0,1.5\n"
                        "retract,2.0,1.5\nretract,1.0,-3.0\nretract,0.0,0.0\n");
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.485);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 45.1e-9);
  EXPECT_DOUBLE_EQ(*c.meta.tip_radius_m, 19.7e-9);
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 1e-6);
  EXPECT_DOUBLE_EQ(*c.meta.hamaker_J, 1.2e-19);
  EXPECT_EQ(c.meta.probe, "Si3N4");
  EXPECT_EQ(c.meta.extra.at("custom_key"), "hello");
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[1].kind, afm::SegmentKind::retract);
  EXPECT_DOUBLE_EQ(c.segments[1].deflection[1], -3.0e-9);
  EXPECT_DOUBLE_EQ(c.force_N(1)[1], -3.0e-9 * 0.485);
  fs::remove_all(dir);
}

TEST(NativeReader, RoundTripsThroughTheWriter) {
  afm::ForceCurve c;
  c.meta.spring_constant_N_per_m = 0.31;
  c.meta.sample = "PC";
  for (auto kind : {afm::SegmentKind::approach, afm::SegmentKind::dwell, afm::SegmentKind::retract}) {
    afm::Segment s;
    s.kind = kind;
    for (int i = 0; i < 5; ++i) {
      s.z_m.push_back(i * 1.234567e-9);
      s.deflection.push_back(-i * 0.5e-9);
      s.time_s.push_back(i * 0.001);
    }
    c.segments.push_back(s);
  }
  auto dir = afm::test::temp_dir("roundtrip");
  afm::io::write_native(c, dir / "o.csv");
  auto back = afm::io::read_all(dir / "o.csv");
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].segments.size(), 3u);
  EXPECT_EQ(back[0].segments[1].kind, afm::SegmentKind::dwell);
  EXPECT_NEAR(back[0].segments[2].z_m[3], 3 * 1.234567e-9, 1e-18);
  EXPECT_NEAR(back[0].segments[2].deflection[4], -2e-9, 1e-18);
  EXPECT_EQ(back[0].segments[0].time_s.size(), 5u);
  EXPECT_EQ(back[0].meta.sample, "PC");
  fs::remove_all(dir);
}

TEST(NativeReader, ByteOrderMarkTabsCrLfAndColumnOrder) {
  auto dir = afm::test::temp_dir("native-bom");
  auto p = dir / "bom.tsv";
  afm::test::write_file(p,
                        "\xEF\xBB\xBF# afm-curve: 1\r\n# spring_constant: 2 N/m\r\n"
                        "z_um\tforce_pN\tsegment\ttime_ms\r\n"
                        "0\t1\textend\t0\r\n0.5\t+2\textend\t1\r\n1\t3e1\textend\t2\r\n"
                        "\r\n# a comment inside the data\r\n"
                        "1\t4\twithdraw\t3\r\n0.5\t5\twithdraw\t4\r\n0\t-6\twithdraw\t5");
  auto c = afm::io::read_all(p);
  ASSERT_EQ(c.size(), 1u);
  ASSERT_EQ(c[0].segments.size(), 2u);
  EXPECT_EQ(c[0].segments[0].kind, afm::SegmentKind::approach);
  EXPECT_EQ(c[0].segments[1].kind, afm::SegmentKind::retract);
  EXPECT_EQ(c[0].segments[0].deflection_unit, afm::DeflectionUnit::newton);
  EXPECT_DOUBLE_EQ(c[0].segments[0].z_m[1], 0.5e-6);
  EXPECT_DOUBLE_EQ(c[0].segments[0].deflection[1], 2e-12);  // a leading + is accepted
  EXPECT_DOUBLE_EQ(c[0].segments[0].deflection[2], 30e-12);
  EXPECT_DOUBLE_EQ(c[0].segments[1].deflection[2], -6e-12);
  EXPECT_DOUBLE_EQ(c[0].segments[1].time_s[2], 5e-3);
  EXPECT_DOUBLE_EQ(c[0].deflection_m(1)[2], -3e-12);  // F / k
  fs::remove_all(dir);
}
