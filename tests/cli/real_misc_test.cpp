// Issue 15, items 5, 8 and 10 through the CLI on real files (../shared/data/real/,
// SOURCES.md): duplicate curves analysed once, mixed spring constants reported per
// cantilever, and the Nanoscope z channel checked against the ramp metadata.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::real_file;
using afm::test::run_afm;
using nlohmann::json;

namespace {

std::string quoted(const fs::path& p) {
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}

// Concatenation by appends (GCC 12's -Wrestrict misfires on long operator+ chains).
template <class... T>
std::string cat(const T&... parts) {
  std::string s;
  (s += ... += parts);
  return s;
}

std::vector<fs::path> files_in(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// "+22.4 %" as the warning writes it.
std::string fmt_percent(double ratio) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f %%", 100.0 * (ratio - 1.0));
  return buf;
}

std::string args_of(const std::vector<fs::path>& files) {
  std::string a;
  for (const auto& f : files) {
    a += ' ';
    a += quoted(f);
  }
  return a;
}

}  // namespace

// Item 5: the 40 per-point files of row 0 (Defl and ZSnsr of 20 points) each open the whole
// row: 800 curves read, 20 distinct (SOURCES.md: "20 (row 0 of a 20x20 map)").
TEST(PulloffDuplicates, AsylumPointFilesGiveTheRowOnce) {
  const auto files = files_in(real_file("ibw-forcemap-export/fdc_data_2/Line0000"), ".ibw");
  ASSERT_EQ(files.size(), 40u);
  const auto r = run_afm(cat("pulloff --json --quiet", args_of(files)));
  ASSERT_NE(r.exit_code, 1) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["curves"].size(), 20u);
  EXPECT_EQ(j["duplicates"].size(), 780u);
  // The kept curves are the first file's 20 (input order), indices 0..19.
  std::set<std::size_t> idx;
  for (const auto& c : j["curves"]) {
    EXPECT_EQ(c["file"].get<std::string>(), files[0].string());
    idx.insert(c["index"].get<std::size_t>());
  }
  EXPECT_EQ(idx.size(), 20u);
  // One warning per later file, naming it and the first file.
  const std::string second = files[1].string(), first = files[0].string();
  EXPECT_NE(r.err.find(cat("afm: warning: ", second, ": 20 curves are the same curves (same data and calibration) as curves of ",
                           first, "; each analysed once")),
            std::string::npos)
      << r.err;
  std::size_t warnings = 0;
  for (std::size_t p = r.err.find("are the same curves"); p != std::string::npos;
       p = r.err.find("are the same curves", p + 1))
    ++warnings;
  EXPECT_EQ(warnings, 39u);
}

// Item 5, same bytes under two names: one curve, the warning names both paths.
TEST(PulloffDuplicates, CopyOfAFileIsAnalysedOnce) {
  const auto dir = afm::test::temp_dir("pulloff-dup");
  const fs::path src = real_file("ibw/X60_3_x4_0100.ibw");
  const fs::path copy = dir / "copy_of_0100.ibw";
  fs::copy_file(src, copy);
  const auto r = run_afm(cat("pulloff --json --quiet ", quoted(src), " ", quoted(copy)));
  fs::remove_all(dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["curves"].size(), 1u);
  EXPECT_EQ(j["curves"][0]["file"].get<std::string>(), src.string());
  ASSERT_EQ(j["duplicates"].size(), 1u);
  EXPECT_EQ(j["duplicates"][0]["file"].get<std::string>(), copy.string());
  EXPECT_EQ(j["duplicates"][0]["same_as_file"].get<std::string>(), src.string());
  EXPECT_NE(r.err.find(cat(copy.string(), ": curve 0 is the same curve (same data and calibration) as curve 0 of ",
                           src.string(), "; analysed once")),
            std::string::npos)
      << r.err;
  EXPECT_EQ(j["groups"][0]["n"].get<int>() + j["groups"][0]["rejected"].get<int>(), 1);
}

// Item 8: ibw/*.ibw holds cantilevers of 25.36, 0.98415, 1.1841, 0.31451 and 0.018189 N/m
// (SOURCES.md). The default group pools them: a warning, a per-spring-constant split and
// no single "mean spring constant"; --group-by spring_constant separates them.
TEST(PulloffSpringConstants, MixedCantileversAreReportedPerSpringConstant) {
  const auto files = files_in(real_file("ibw"), ".ibw");
  const auto r = run_afm(cat("pulloff --json --quiet", args_of(files)));
  ASSERT_NE(r.exit_code, 1) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["groups"].size(), 1u);
  const json& g = j["groups"][0];
  EXPECT_TRUE(g["mixed_spring_constants"].get<bool>());
  EXPECT_TRUE(g["spring_constant_N_per_m"].is_null());
  const std::set<double> known{25.36, 0.98415, 1.1841, 0.31451, 0.018189};
  std::set<double> seen;
  int n = 0;
  for (const auto& c : g["spring_constants"]) {
    const double k = c["spring_constant_N_per_m"].get<double>();
    EXPECT_EQ(known.count(k), 1u) << k;
    seen.insert(k);
    n += c["n"].get<int>();
    // Each value's mean is the mean of the ok curves with that k.
    double sum = 0.0;
    int m = 0;
    for (const auto& cv : j["curves"]) {
      if (!cv["ok"].get<bool>() || cv["spring_constant_N_per_m"].get<double>() != k) continue;
      sum += cv["pulloff_force_N"].get<double>();
      ++m;
    }
    EXPECT_EQ(m, c["n"].get<int>()) << k;
    EXPECT_NEAR(c["mean_force_N"].get<double>(), sum / m, 1e-12 * std::abs(sum / m)) << k;
  }
  EXPECT_EQ(n, g["n"].get<int>());
  // The two cantilevers the issue names (SiN_FD_plot 1.1841, U3_3 0.31451 N/m).
  EXPECT_EQ(seen.count(1.1841), 1u);
  EXPECT_EQ(seen.count(0.31451), 1u);
  EXPECT_NE(r.err.find(cat(std::string("afm: warning: group 'all curves (no sample in the files)' pools curves of "), std::to_string(seen.size()),
                           " different spring constants")),
            std::string::npos)
      << r.err;

  const auto s = run_afm(cat("pulloff --json --quiet --group-by spring_constant", args_of(files)));
  ASSERT_NE(s.exit_code, 1) << s.err;
  const json k = json::parse(s.out);
  std::set<std::string> keys;
  for (const auto& grp : k["groups"]) {
    keys.insert(grp["key"].get<std::string>());
    EXPECT_FALSE(grp["mixed_spring_constants"].get<bool>()) << grp["key"];
  }
  EXPECT_EQ(keys, (std::set<std::string>{"25.36 N/m", "0.98415 N/m", "1.1841 N/m", "0.31451 N/m", "0.018189 N/m"}));
  EXPECT_EQ(s.err.find("different spring constants"), std::string::npos) << s.err;
}

// ---------------------------------------------------------------------------------------
// Item 10: the Nanoscope z channel against the ramp metadata.

namespace {

const char* kSapphire = "nanoscope/BrukerReader_ForceCurve_Sapphire_TAP525.001";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The Height Sensor's extend travel computed here from the raw bytes (SOURCES.md and the
// header: int16 at byte 43008, 512 extend samples, 0.000375 V/LSB, ZsensSens 960.1708
// nm/V): |slope| (n - 1) of a straight-line fit against the sample index.
double sapphire_sensor_travel_m() {
  const std::string b = slurp(real_file(kSapphire));
  const int n = 512;
  double mk = 0, mz = 0;
  std::vector<double> z(n);
  for (int k = 0; k < n; ++k) {
    const auto lo = static_cast<unsigned char>(b[43008 + 2 * k]), hi = static_cast<unsigned char>(b[43009 + 2 * k]);
    z[k] = static_cast<std::int16_t>(lo | (hi << 8)) * 0.000375 * 960.1708e-9;
    mk += k;
    mz += z[k];
  }
  mk /= n;
  mz /= n;
  double skk = 0, skz = 0;
  for (int k = 0; k < n; ++k) {
    skk += (k - mk) * (k - mk);
    skz += (k - mk) * (z[k] - mz);
  }
  return std::abs(skz / skk) * (n - 1);
}

json inspect(const std::string& args, int want_exit = 0) {
  const auto r = run_afm(cat("inspect --json ", args));
  EXPECT_EQ(r.exit_code, want_exit) << r.err;
  return json::parse(r.out);
}

}  // namespace

// The Sapphire file (Z closed loop off): ramp 16.72241 V x Zsens 35.88 nm/V = 600.0 nm,
// the Height Sensor travels 592.4 nm, -1.3 %, far beyond the sensor's noise (se of the
// travel well under 1 nm) and the 7-digit metadata: a warning; z stays the sensor and
// the speed follows it.
TEST(NanoscopeZChannel, HeightSensorCheckedAgainstRamp) {
  const double R = 16.72241 * 35.88e-9;
  const double S = sapphire_sensor_travel_m();
  EXPECT_NEAR(S, 592.4e-9, 0.1e-9);
  const json j = inspect(quoted(real_file(kSapphire)));
  const json& c = j["files"][0]["curves"][0];
  bool warned = false;
  for (const auto& w : c["warnings"]) {
    const std::string s = w.get<std::string>();
    if (s.rfind("z channel: the Height Sensor travels 0.5924 um over the extend, the ramp metadata say 0.6 um", 0) == 0) {
      warned = true;
      EXPECT_NE(s.find("-1.3 %"), std::string::npos) << s;
      EXPECT_NE(s.find("z is the Height Sensor"), std::string::npos) << s;
    }
  }
  EXPECT_TRUE(warned) << c["warnings"].dump();
  // Speed: \Forward vel. x Zsens from the metadata, scaled to the sensor's travel.
  const json plain = inspect(cat("--z-channel ramp ", quoted(real_file(kSapphire))));
  const json& cr = plain["files"][0]["curves"][0];
  const double v_meta = cr["velocity_m_per_s"].get<double>();
  EXPECT_NEAR(c["velocity_m_per_s"].get<double>(), v_meta * S / R, 1e-9 * v_meta);
  // --z-channel ramp: z from 0 to the ramp, no z-channel warning.
  const json& e = cr["segments"][0];
  EXPECT_DOUBLE_EQ(e["z_min_m"].get<double>(), 0.0);
  EXPECT_NEAR(e["z_max_m"].get<double>(), R, 1e-15);
  for (const auto& w : cr["warnings"]) EXPECT_EQ(w.get<std::string>().find("z channel"), std::string::npos) << w;
}

// The same file with its ramp size edited to 13.48582 V (484 nm): the sensor's 592 nm is
// then +22 % larger, the kind of disagreement issue 15 reports for open-loop scanners.
TEST(NanoscopeZChannel, LargeDisagreementNamesBothSpeeds) {
  std::string b = slurp(real_file(kSapphire));
  std::size_t edits = 0;
  for (std::size_t p = b.find("16.72241 V"); p != std::string::npos; p = b.find("16.72241 V", p + 1)) {
    b.replace(p, 10, "13.48582 V");
    ++edits;
  }
  ASSERT_GE(edits, 1u);
  const auto dir = afm::test::temp_dir("zchannel");
  const fs::path f = dir / "edited.001";
  afm::test::write_file(f, b);
  const json j = inspect(quoted(f));
  const double ratio = sapphire_sensor_travel_m() / (13.48582 * 35.88e-9);
  bool warned = false;
  for (const auto& w : j["files"][0]["curves"][0]["warnings"]) {
    const std::string s = w.get<std::string>();
    if (s.rfind("z channel:", 0) != 0) continue;
    warned = true;
    EXPECT_NE(s.find(fmt_percent(ratio)), std::string::npos) << s << " want " << fmt_percent(ratio);
    EXPECT_NE(s.find("disagrees with the z(t) slope"), std::string::npos) << s;
  }
  EXPECT_TRUE(warned);
  fs::remove_all(dir);
}

TEST(NanoscopeZChannel, OptionErrors) {
  // No Height Sensor in the 2020 single curve (z from the ramp): height-sensor is an input error.
  const auto r = run_afm(cat("inspect --z-channel height-sensor ", quoted(real_file("nanoscope/20200904_Egel4-Z1.0_00025.spm"))));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("20200904_Egel4-Z1.0_00025.spm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--z-channel height-sensor: the file has no usable Height Sensor channel"), std::string::npos) << r.err;
  // A bad value is a usage error before any file is read, in every curve-reading command.
  const auto tmp = afm::test::temp_dir("zchannel-usage");
  const std::string out = (tmp / "x").string();
  for (const std::string& cmd : {std::string("inspect"), std::string("pulloff"), cat("convert -o ", out, ".afm"),
                                std::string("diagnose"), cat("plot curve -o ", out, ".svg"),
                                cat("report -o ", out, ".html")}) {
    const auto u = run_afm(cat(cmd, " --z-channel piezo ", quoted(real_file(kSapphire))));
    EXPECT_EQ(u.exit_code, 1) << cmd << ": " << u.err;
    EXPECT_NE(u.err.find("--z-channel: expected height-sensor or ramp, found 'piezo'"), std::string::npos) << cmd << ": " << u.err;
  }
  fs::remove_all(tmp);
  // pulloff takes it.
  const auto p = run_afm(cat("pulloff --quiet --z-channel ramp ", quoted(real_file(kSapphire))));
  EXPECT_NE(p.exit_code, 1) << p.err;
}

// Item 2 / brief item 3: `afm pulloff` passes the reader's warnings on, as `afm inspect`
// does: on stderr, and per curve in the JSON `warnings` array. X60_3_x4_0146: the note's
// Indexes put the split at 963, ZSnsr turns around at 697 (SOURCES.md).
TEST(PulloffWarnings, ReaderSplitWarningReachesPulloff) {
  const fs::path f = real_file("ibw/X60_3_x4_0146.ibw");
  const auto r = run_afm(cat("pulloff --json --quiet ", quoted(f)));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["curves"].size(), 1u);
  const auto& w = j["curves"][0]["warnings"];
  ASSERT_EQ(w.size(), 1u) << w.dump();
  const std::string msg = w[0].get<std::string>();
  EXPECT_NE(msg.find("963"), std::string::npos) << msg;
  EXPECT_NE(msg.find("697"), std::string::npos) << msg;
  EXPECT_NE(r.err.find(cat("afm: warning: ", f.string(), ": ", msg)), std::string::npos) << r.err;
  // Text output: the same line on stderr.
  const auto t = run_afm(cat("pulloff --quiet ", quoted(f)));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.err.find(msg), std::string::npos) << t.err;
  // A curve without reader warnings has an empty array (the key is always there).
  const auto c = run_afm(cat("pulloff --json --quiet ", quoted(real_file("ibw/X60_3_x4_0100.ibw"))));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_TRUE(json::parse(c.out)["curves"][0]["warnings"].empty());
}

// Brief item 4: `afm plot pulloff` and `afm report` drop duplicates as `afm pulloff` does
// (the same identity, curve_identity.hpp): the 40 point files of the Asylum row give the
// row's 20 curves, not 800, and each later file is named in a warning.
TEST(PulloffDuplicates, PlotAndReportCountTheRowOnce) {
  const auto files = files_in(real_file("ibw-forcemap-export/fdc_data_2/Line0000"), ".ibw");
  ASSERT_EQ(files.size(), 40u);
  const fs::path dir = fs::temp_directory_path() / "afm_real_misc_dedupe";
  fs::create_directories(dir);
  auto count = [](const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
  };
  // Runs `afm COMMAND FILES -o OUT`, checks the warnings and returns OUT's text.
  auto run_to = [&](const std::string& command, const fs::path& out) {
    const auto r = run_afm(cat(command, args_of(files), " -o ", quoted(out)));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(count(r.err, "are the same curves"), 39u) << r.err;
    std::ifstream in(out);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string text = run_to("plot pulloff", dir / "pulloff.svg");
  EXPECT_NE(text.find("n = 20"), std::string::npos);
  EXPECT_EQ(text.find("n = 800"), std::string::npos);
  const std::string page = run_to("report", dir / "report.html");
  EXPECT_NE(page.find("20 curves."), std::string::npos);
  EXPECT_EQ(page.find("800 curves"), std::string::npos);
  EXPECT_EQ(page.find("n = 800"), std::string::npos);
  fs::remove_all(dir);
}
