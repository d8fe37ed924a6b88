#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "test_support.hpp"

namespace fr = afm::friction;

// SBS-PMMA.nid (shared/data/real/nanosurf-nid, SOURCES.md): 256 x 256 lateral-force image,
// "Friction force" in V (Dim2Min -10, Dim2Range 20, 32-bit). Expected values computed
// independently (Python struct.unpack of frames 2 and 6 after the '#!' at byte 18350):
// line 100 starts trace 0.726211090, retrace 0.861208923 V; without 25 points at each end,
// mean (T - R)/2 = -0.0616634 V and mean (T + R)/2 = 0.7923081 V.
TEST(NidLateral, LineOfSbsPmmaImage) {
  const auto p = afm::test::real_file("nanosurf-nid/SBS-PMMA.nid");
  const auto s = fr::read_nid_lateral_line(p, 100);
  ASSERT_EQ(s.trace.size(), 256u);
  EXPECT_EQ(s.unit, "V");
  EXPECT_NEAR(s.trace[0], 0.7262110896408558, 1e-9);
  EXPECT_NEAR(s.retrace[0], 0.8612089231610298, 1e-9);
  EXPECT_NEAR(s.position_m[255], 25e-6 * 255 / 256, 1e-15);
  const auto r = fr::analyze_loop(s);
  EXPECT_EQ(r.points_used, 206u);
  EXPECT_NEAR(r.half_width, -0.06166335199823947, 1e-9);
  EXPECT_NEAR(r.offset, 0.7923081190352446, 1e-9);
  EXPECT_THROW(fr::read_nid_lateral_line(p, 256), afm::InvalidArgument);
  EXPECT_THROW(fr::read_nid_lateral_line(p, 0, "Lateral nonsense"), afm::ParseError);
}

TEST(NidLateral, TruncatedFileIsAnError) {
  auto dir = afm::test::temp_dir("nid");
  std::ifstream in(afm::test::real_file("nanosurf-nid/SBS-PMMA.nid"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  afm::test::write_file(dir / "t.nid", bytes.substr(0, 400000));
  try {
    fr::read_nid_lateral_line(dir / "t.nid", 0);
    FAIL();
  } catch (const afm::ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("the header describes 2097152 bytes of data, the file holds 381648"),
              std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
