// The binary creep-compliance archive against its JPK DP text export (SOURCES.md: the
// text is the export of jpk/fmt-jpk-cc_pr14-brain-2021.06.30.jpk-force, 8 significant
// digits of float32 values, each column in the slot its `calibrationSlots` line names). The text is parsed
// here, minimally, so this test does not depend on the jpk-text reader.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io/format.hpp"
#include "io/jpk.hpp"
#include "test_support.hpp"

namespace {

struct TextSegment {
  std::string kind;
  std::vector<std::string> columns, slots;
  std::vector<std::vector<double>> data;  // per column
};

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::vector<TextSegment> parse_export(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<TextSegment> segs;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    auto value = [&](const char* key) -> std::optional<std::string> {
      const std::string k = std::string("# ") + key + ":";
      if (line.compare(0, k.size(), k) != 0) return std::nullopt;
      return line.substr(k.size());
    };
    if (value("segmentIndex")) {
      segs.emplace_back();
    } else if (segs.empty()) {
      continue;
    } else if (auto v = value("segment")) {
      segs.back().kind = words(*v).at(0);
    } else if (auto c = value("columns")) {
      segs.back().columns = words(*c);
      segs.back().data.assign(segs.back().columns.size(), {});
    } else if (auto s = value("calibrationSlots")) {
      segs.back().slots = words(*s);
    } else if (line[0] != '#') {
      auto w = words(line);
      EXPECT_EQ(w.size(), segs.back().columns.size()) << line;
      for (std::size_t i = 0; i < w.size() && i < segs.back().data.size(); ++i)
        segs.back().data[i].push_back(std::stod(w[i]));
    }
  }
  return segs;
}

std::size_t column(const TextSegment& s, const std::string& name) {
  for (std::size_t i = 0; i < s.columns.size(); ++i)
    if (s.columns[i] == name) return i;
  return static_cast<std::size_t>(-1);
}

// The export holds float32 values (its numbers are the shortest decimal of a float):
// rounding the decoded doubles to float must give the very same floats.
std::size_t float_mismatches(const std::vector<double>& a, const std::vector<double>& b) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
    if (static_cast<float>(a[i]) != static_cast<float>(b[i])) ++bad;
  return bad;
}

// float32 epsilon: the worst relative difference float rounding can leave (SOURCES.md's
// 1.1e-7 is just below what the file shows: 1.138e-7 at retract vDeflection[1238]).
constexpr double kFloatEps = 1.1920928955078125e-07;

// Worst relative difference of a against b.
double worst_relative(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    const double d = std::abs(a[i] - b[i]);
    worst = std::max(worst, b[i] == 0.0 ? d : d / std::abs(b[i]));
  }
  return worst;
}

}  // namespace

TEST(JpkTextTwin, EveryChannelOfEverySegmentMatchesTheExport) {
  const auto bin = afm::test::real_file("jpk/fmt-jpk-cc_pr14-brain-2021.06.30.jpk-force");
  const auto txt = afm::test::real_file("jpk-txt/force-save-2021.06.30-12.04.16.071.txt");
  auto segs = parse_export(txt);
  ASSERT_EQ(segs.size(), 3u);
  EXPECT_EQ(segs[0].kind, "extend");
  EXPECT_EQ(segs[1].kind, "pause");
  EXPECT_EQ(segs[2].kind, "retract");
  afm::io::detail::jpk::Archive a(afm::io::detail::load_file(bin));
  ASSERT_EQ(a.segment_count(0), 3u);
  const char* const channels[] = {"vDeflection", "height", "measuredHeight", "capacitiveSensorHeight",
                                  "cellhesion-height"};
  std::size_t compared = 0;
  for (std::size_t s = 0; s < 3; ++s) {
    SCOPED_TRACE("segment " + std::to_string(s));
    const auto& ts = segs[s];
    ASSERT_EQ(ts.slots.size(), ts.columns.size());
    for (const char* ch : channels) {
      const std::size_t col = column(ts, ch);
      if (col == static_cast<std::size_t>(-1)) {
        // The pause segment has no capacitiveSensorHeight or cellhesion-height, in the
        // export and in the archive alike.
        EXPECT_EQ(s, 1u) << ch;
        EXPECT_THROW(a.channel(0, s, ch, "nominal"), afm::ParseError) << ch;
        continue;
      }
      SCOPED_TRACE(std::string(ch) + " slot " + ts.slots[col]);
      auto bin_ch = a.channel(0, s, ch, ts.slots[col]);
      ASSERT_EQ(bin_ch.values.size(), 3000u);
      ASSERT_EQ(ts.data[col].size(), 3000u);
      EXPECT_LE(worst_relative(bin_ch.values, ts.data[col]), kFloatEps);
      EXPECT_EQ(float_mismatches(bin_ch.values, ts.data[col]), 0u);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 5u + 3u + 5u);
  EXPECT_NEAR(segs[0].data[column(segs[0], "vDeflection")][0], 1.12304654e-08, 1e-17);
  EXPECT_NEAR(segs[1].data[column(segs[1], "vDeflection")][0], 2.1118243e-08, 1e-16);
  EXPECT_NEAR(segs[2].data[column(segs[2], "vDeflection")][0], 2.1077833e-08, 1e-16);

  // The public curve: force = vDeflection (force slot), height_measured = -measuredHeight,
  // and the export's seriesTime is the centre of each sample, ours its start.
  auto curves = afm::io::read_all(bin);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  for (std::size_t s = 0; s < 3; ++s) {
    SCOPED_TRACE("segment " + std::to_string(s));
    const auto& ts = segs[s];
    EXPECT_LE(worst_relative(c.force_N(s), ts.data[column(ts, "vDeflection")]), kFloatEps);
    std::vector<double> mh;
    for (double h : c.segments[s].height_measured_m) mh.push_back(-h);
    EXPECT_LE(worst_relative(mh, ts.data[column(ts, "measuredHeight")]), kFloatEps);
    const double dt = *c.segments[s].duration_s / 3000.0;
    std::vector<double> centre;
    for (double t : c.segments[s].time_s) centre.push_back(t + dt / 2);
    EXPECT_LE(worst_relative(centre, ts.data[column(ts, "seriesTime")]), kFloatEps);
  }
}
