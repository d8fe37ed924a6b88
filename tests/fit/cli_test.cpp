// afm fit end to end: the JSON contract on curves of the independent generator written as
// native CSV files, groups, and the error rules (exit codes of the README table).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "generator.hpp"
#include "json_support.hpp"
#include "png_check.hpp"
#include "test_support.hpp"

using afm::test::json_of;
using afm::test::run_afm;

namespace {

std::string native_csv(const fitgen::Spec& s, std::uint64_t seed, const std::string& extra_header = {}) {
  const afm::ForceCurve c = fitgen::curve(s, seed);
  std::ostringstream out;
  out << "# afm-curve: 1\n" << fmt::format("# spring_constant: {:.17g} N/m\n", s.k)
      << fmt::format("# tip_radius: {:.17g} nm\n", s.R / 1e-9) << "# sample: gel\n" << extra_header
      << "segment,z_nm,deflection_nm\n";
  for (const auto& seg : c.segments)
    for (std::size_t i = 0; i < seg.z_m.size(); ++i)
      out << (seg.kind == afm::SegmentKind::approach ? "approach" : "retract") << ','
          << fmt::format("{:.12g},{:.12g}\n", seg.z_m[i] / 1e-9, seg.deflection[i] / 1e-9);
  return out.str();
}


fitgen::Spec hertz_spec() {
  fitgen::Spec s;
  s.noise = 0.2e-9;
  return s;
}

TEST(CliFit, HertzJsonContractAndGroup) {
  const auto dir = afm::test::temp_dir("fit_cli_hertz");
  std::string files;
  for (int i = 0; i < 3; ++i) {
    const auto p = dir / fmt::format("hertz{}.csv", i);
    afm::test::write_file(p, native_csv(hertz_spec(), 20 + i));
    files += fmt::format(" {}", p.string());
  }
  const auto r = run_afm(fmt::format("fit{} --json", files));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  ASSERT_EQ(j["curves"].size(), 3u);
  const auto& c = j["curves"][0];
  for (const char* key : {"model", "reduced_modulus_Pa", "reduced_modulus_Pa_u95", "youngs_modulus_Pa",
                          "youngs_modulus_Pa_u95", "work_of_adhesion_J_per_m2", "work_of_adhesion_J_per_m2_u95",
                          "contact_point_z_m", "contact_point_z_m_u95", "tabor_parameter", "regime",
                          "hamaker_from_work_J", "hamaker_from_work_J_u95", "chi2_per_ndf", "residual_rms_N"})
    EXPECT_TRUE(c.contains(key)) << key;
  EXPECT_EQ(c["model"], "hertz");
  EXPECT_NEAR(c["reduced_modulus_Pa"].get<double>() / 20e3, 1.0, 0.01);
  EXPECT_NEAR(c["youngs_modulus_Pa"].get<double>() / 15e3, 1.0, 0.01);  // (1 - 0.5^2) E*
  EXPECT_NEAR(c["contact_point_z_m"].get<double>(), 10e-6, 20e-9);
  EXPECT_TRUE(c["work_of_adhesion_J_per_m2"].is_null());  // Hertz has no W
  EXPECT_TRUE(c["tabor_parameter"].is_null());
  // Generator noise 0.2 nm = the baseline noise: chi^2/ndf about 1.
  EXPECT_NEAR(c["chi2_per_ndf"].get<double>(), 1.0, 0.25);
  ASSERT_EQ(j["groups"].size(), 1u);
  EXPECT_EQ(j["groups"][0]["key"], "gel");
  EXPECT_EQ(j["groups"][0]["n"], 3);
  EXPECT_NEAR(j["groups"][0]["mean_reduced_modulus_Pa"].get<double>() / 20e3, 1.0, 0.01);
  EXPECT_GT(j["groups"][0]["ci95_reduced_modulus_Pa"].get<double>(), 0.0);
  // The group's mean and 95 % interval of the mean from the three curves' E*, by hand:
  // Student t(0.975, 2) = 4.3027 times the sample SD / sqrt(3).
  double m = 0.0, ss = 0.0;
  for (const auto& cv : j["curves"]) m += cv["reduced_modulus_Pa"].get<double>() / 3.0;
  for (const auto& cv : j["curves"]) ss += std::pow(cv["reduced_modulus_Pa"].get<double>() - m, 2);
  const double sd = std::sqrt(ss / 2.0);
  EXPECT_NEAR(j["groups"][0]["mean_reduced_modulus_Pa"].get<double>() / m, 1.0, 1e-12);
  EXPECT_NEAR(j["groups"][0]["std_reduced_modulus_Pa"].get<double>() / sd, 1.0, 1e-9);
  EXPECT_NEAR(j["groups"][0]["ci95_reduced_modulus_Pa"].get<double>() / (4.3027 * sd / std::sqrt(3.0)), 1.0, 1e-4);
}

TEST(CliFit, DmtWorkTaborAndHamaker) {
  fitgen::Spec s = fitgen::adhesive_spec(fitgen::Law::dmt);
  s.noise = 0.02e-9;
  const auto p = afm::test::temp_dir("fit_cli_dmt") / "dmt.csv";
  afm::test::write_file(p, native_csv(s, 5));
  const auto r = run_afm(fmt::format("fit {} --model dmt --json", p.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto c = json_of(r)["curves"][0];
  EXPECT_EQ(c["branch"], "retract");
  EXPECT_NEAR(c["reduced_modulus_Pa"].get<double>() / 2e6, 1.0, 0.01);
  EXPECT_NEAR(c["work_of_adhesion_J_per_m2"].get<double>() / 0.02, 1.0, 0.03);
  // A = 24 pi D0^2 (W/2) = 12 pi (0.165 nm)^2 x 0.02 J/m^2 = 2.053e-20 J.
  EXPECT_NEAR(c["hamaker_from_work_J"].get<double>() / 2.0527e-20, 1.0, 0.03);
  // mu_T = [R (W/2)^2 / (E*^2 D0^3)]^(1/3) = [1e-6 x 1e-4 / (4e12 x 4.492e-30)]^(1/3) = 177.2
  // by hand: a soft, large contact is JKR, so the result says the DMT model asked for is
  // not the one its own E* and W imply.
  EXPECT_NEAR(c["tabor_parameter"].get<double>() / 177.2, 1.0, 0.02);
  EXPECT_EQ(c["regime"], "JKR");
  // The same curve's pull-off, F = 2 pi R W, gives the same A by eq. 3.5.
  EXPECT_NEAR(c["hamaker_from_pulloff_J"].get<double>() / 2.0527e-20, 1.0, 0.03);

  // afm hamaker / afm tabor --from-fit read that result back.
  const auto result = p.parent_path() / "fit.json";
  afm::test::write_file(result, r.out);
  auto h = run_afm(fmt::format("hamaker --from-fit {} --json", result.string()));
  ASSERT_EQ(h.exit_code, 0) << h.err;
  const auto hj = json_of(h)["results"][0];
  EXPECT_NEAR(hj["hamaker_J"].get<double>() / 2.0527e-20, 1.0, 0.03);
  // u95 holds D0's 10 % twice (A ~ D0^2): at least 20 % of A.
  EXPECT_GE(hj["u95_J"].get<double>(), 0.2 * hj["hamaker_J"].get<double>());
  auto t = run_afm(fmt::format("tabor --from-fit {} --json", result.string()));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto tj = json_of(t)["results"][0];
  EXPECT_NEAR(tj["tabor"].get<double>() / 177.2, 1.0, 0.02);
  EXPECT_EQ(tj["regime"], "JKR");
  EXPECT_EQ(tj["convention"], "thesis");
}

// --model md on the generator's own Maugis-Dugdale retract (lambda = 0.5, pull-off
// coefficient 1.718): the keys, lambda as given, and the pull-off Hamaker constant
// with the MD coefficient, which gives back A = 12 pi D0^2 W = 2.053e-20 J.
TEST(CliFit, MaugisDugdaleJson) {
  fitgen::Spec s = fitgen::adhesive_spec(fitgen::Law::md);
  s.lambda = 0.5;
  s.noise = 0.02e-9;
  const auto p = afm::test::temp_dir("fit_cli_md") / "md.csv";
  afm::test::write_file(p, native_csv(s, 8));
  const auto r = run_afm(fmt::format("fit {} --model md --md-lambda 0.5 --json", p.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  const auto c = j["curves"][0];
  EXPECT_EQ(c["model"], "md");
  EXPECT_EQ(c["branch"], "retract");
  EXPECT_NEAR(c["reduced_modulus_Pa"].get<double>() / 2e6, 1.0, 0.01);
  EXPECT_NEAR(c["work_of_adhesion_J_per_m2"].get<double>() / 0.02, 1.0, 0.03);
  EXPECT_GT(c["work_of_adhesion_J_per_m2_u95"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(c["maugis_lambda"].get<double>(), 0.5);
  EXPECT_TRUE(c["regime"].is_string());
  EXPECT_TRUE(c["tabor_parameter"].is_number());
  EXPECT_NEAR(c["hamaker_from_work_J"].get<double>() / 2.0527e-20, 1.0, 0.03);
  EXPECT_NEAR(c["hamaker_from_pulloff_J"].get<double>() / 2.0527e-20, 1.0, 0.03);
  EXPECT_EQ(j["options"]["md_lambda"], "0.5");
  // auto on the retract compares dmt, jkr and md.
  const auto a = run_afm(fmt::format("fit {} --model auto --branch retract --md-lambda 0.5 --json", p.string()));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto ac = json_of(a)["curves"][0];
  ASSERT_EQ(ac["candidates"].size(), 3u);
  EXPECT_EQ(ac["candidates"][2]["model"], "md");
  EXPECT_EQ(ac["model"], "md") << ac["model_reason"];
  // A lambda out of range is a flag error (exit 1) naming the flag.
  const auto bad = run_afm(fmt::format("fit {} --model md --md-lambda 0", p.string()));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--md-lambda"), std::string::npos) << bad.err;
}

// afm plot curve --fit draws the data, the fitted model and the fit range (gnuplot PNG).
TEST(CliFit, PlotCurveFitOverlay) {
  if (afm::test::find_program("gnuplot").empty()) GTEST_SKIP() << "gnuplot not on PATH";
  fitgen::Spec s = fitgen::adhesive_spec(fitgen::Law::md);
  s.lambda = 0.5;
  s.noise = 0.02e-9;
  const auto dir = afm::test::temp_dir("fit_cli_plot");
  afm::test::write_file(dir / "md.csv", native_csv(s, 3));
  const auto png = dir / "fit.png";
  const auto r = run_afm(fmt::format("plot curve {} --fit --model md --md-lambda 0.5 -o {}", (dir / "md.csv").string(),
                                     png.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto img = afm::test::read_png(png);
  EXPECT_GT(img.width, 0u);
  EXPECT_GT(afm::test::ink_fraction(img), 0.01);
}

TEST(CliFit, FromFitNeedsAnAdhesiveFit) {
  const auto dir = afm::test::temp_dir("fit_cli_fromfit");
  const auto p = dir / "hertz.csv";
  afm::test::write_file(p, native_csv(hertz_spec(), 2));
  const auto r = run_afm(fmt::format("fit {} --json", p.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  afm::test::write_file(dir / "fit.json", r.out);
  const auto t = run_afm(fmt::format("tabor --from-fit {}", (dir / "fit.json").string()));
  EXPECT_EQ(t.exit_code, 2);  // the only curve has no W
  EXPECT_NE(t.err.find("work_of_adhesion_J_per_m2"), std::string::npos) << t.err;
  afm::test::write_file(dir / "bad.json", "{\"curves\": [");
  const auto b = run_afm(fmt::format("hamaker --from-fit {}", (dir / "bad.json").string()));
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_NE(b.err.find("bad.json: byte"), std::string::npos) << b.err;
}

TEST(CliFit, ErrorsFollowTheExitCodeTable) {
  const auto dir = afm::test::temp_dir("fit_cli_errors");
  const auto good = dir / "good.csv";
  afm::test::write_file(good, native_csv(hertz_spec(), 1));
  // A missing file beside a good one: partial batch (3), the good result kept.
  auto r = run_afm(fmt::format("fit {} {} --json", good.string(), (dir / "missing.csv").string()));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  auto j = json_of(r);
  EXPECT_EQ(j["curves"].size(), 1u);
  ASSERT_EQ(j["errors"].size(), 1u);
  EXPECT_NE(j["errors"][0]["file"].get<std::string>().find("missing.csv"), std::string::npos);
  // A cone without its angle: every curve fails (2), the message names the flag.
  r = run_afm(fmt::format("fit {} --model cone", good.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--half-angle"), std::string::npos) << r.err;
  // Usage errors (1): unknown model, a fraction out of range, a bad unit.
  EXPECT_EQ(run_afm(fmt::format("fit {} --model nope", good.string())).exit_code, 1);
  r = run_afm(fmt::format("fit {} --force-fraction 2", good.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--force-fraction"), std::string::npos) << r.err;
  EXPECT_EQ(run_afm(fmt::format("fit {} --radius 5kg", good.string())).exit_code, 1);
}

// afm report on an afm fit --json result: the contact-mechanics section holds every
// curve's E*, E and W with the 95 % half-widths and the group means of that JSON (read from
// it, printed as the report prints them: 4 significant digits, +- 2), and a 2 x 2 map.
TEST(CliFit, ReportHasTheFitSectionOfTheJson) {
  const auto dir = afm::test::temp_dir("fit_cli_report");
  fitgen::Spec s = fitgen::adhesive_spec(fitgen::Law::dmt);
  s.noise = 0.05e-9;
  std::string files;
  for (int i = 0; i < 4; ++i) {
    const auto p = dir / fmt::format("cell{}.csv", i);
    afm::test::write_file(p, native_csv(s, 40 + i,
                                        fmt::format("# grid_index: {}\n# grid_ix: {}\n# grid_iy: {}\n# grid_nx: 2\n"
                                                    "# grid_ny: 2\n", i, i % 2, i / 2)));
    files += fmt::format(" {}", p.string());
  }
  const auto r = run_afm(fmt::format("fit{} --model dmt --json", files));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  ASSERT_EQ(j["curves"].size(), 4u);
  EXPECT_EQ(j["curves"][3]["grid"]["ix"], 1);  // the new key carries the map position
  EXPECT_EQ(j["curves"][3]["grid"]["iy"], 1);
  const auto result = dir / "fit.json";
  afm::test::write_file(result, r.out);
  const auto html_path = dir / "report.html";
  const auto rep = run_afm(fmt::format("report {} -o {}", result.string(), html_path.string()));
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  std::ifstream in(html_path);
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(html.find("Contact-mechanics fits (afm fit)"), std::string::npos);
  // The modulus unit the report chose, from its column header.
  const std::string th = "<th>E* (";
  const auto h = html.find(th);
  ASSERT_NE(h, std::string::npos);
  const std::string unit_name = html.substr(h + th.size(), html.find(')', h) - h - th.size());
  const double unit = unit_name == "GPa" ? 1e9 : unit_name == "MPa" ? 1e6 : unit_name == "kPa" ? 1e3 : 1.0;
  auto pm = [](const nlohmann::json& v, const nlohmann::json& u, double scale) {
    return fmt::format("{:.4g} +- {:.2g}", v.get<double>() / scale, u.get<double>() / scale);
  };
  for (const auto& c : j["curves"]) {
    for (const char* key : {"reduced_modulus_Pa", "youngs_modulus_Pa"})
      EXPECT_NE(html.find("<td class=\"num\">" + pm(c[key], c[std::string(key) + "_u95"], unit) + "</td>"),
                std::string::npos)
          << key << " " << pm(c[key], c[std::string(key) + "_u95"], unit);
    const std::string w = pm(c["work_of_adhesion_J_per_m2"], c["work_of_adhesion_J_per_m2_u95"], 1e-3);
    EXPECT_NE(html.find("<td class=\"num\">" + w + "</td>"), std::string::npos) << w;
  }
  EXPECT_NE(html.find("<td>dmt</td>"), std::string::npos);
  const auto& g = j["groups"][0];
  const std::string gmean = pm(g["mean_reduced_modulus_Pa"], g["ci95_reduced_modulus_Pa"], unit);
  EXPECT_NE(html.find(gmean), std::string::npos) << gmean;
  const std::string gw = pm(g["mean_work_of_adhesion_J_per_m2"], g["ci95_work_of_adhesion_J_per_m2"], 1e-3);
  EXPECT_NE(html.find(gw), std::string::npos) << gw;
  // The maps of E and W: 2 x 2 cells from the four curves.
  EXPECT_NE(html.find("Young&#39;s modulus map of"), std::string::npos);
  EXPECT_NE(html.find("Work-of-adhesion map of"), std::string::npos);
  EXPECT_NE(html.find("2 x 2 cells from 4 fitted curves"), std::string::npos);

  // A curve entry that lost a key is an error naming it; the good result is kept (exit 3).
  auto broken = j;
  broken["curves"][1].erase("youngs_modulus_Pa");
  const auto bad = dir / "broken.json";
  afm::test::write_file(bad, broken.dump());
  const auto rb = run_afm(fmt::format("report {} -o {}", bad.string(), (dir / "b.html").string()));
  EXPECT_EQ(rb.exit_code, 3) << rb.err;
  EXPECT_NE(rb.err.find("curves[1].youngs_modulus_Pa"), std::string::npos) << rb.err;
}

// The tip radius is --tip-radius; --radius is its hidden alias: the same E* as
// --tip-radius (and not the file's radius), absent from --help, refused beside it.
TEST(CliFit, RadiusIsAHiddenAliasOfTipRadius) {
  const auto dir = afm::test::temp_dir("fit_cli_radius");
  const auto p = dir / "hertz.csv";
  afm::test::write_file(p, native_csv(hertz_spec(), 3));  // the file says R = 5 um
  auto estar = [&](const std::string& flag) {
    const auto r = run_afm(fmt::format("fit {} {} --json", p.string(), flag));
    EXPECT_EQ(r.exit_code, 0) << flag << r.err;
    return json_of(r)["curves"][0]["reduced_modulus_Pa"].get<double>();
  };
  const double file_r = estar(""), tip = estar("--tip-radius 20um"), alias = estar("--radius 20um");
  EXPECT_EQ(tip, alias);
  // Hertz: E* ~ R^(-1/2), so four times the radius halves E*.
  EXPECT_NEAR(tip / file_r, 0.5, 0.005);
  const auto j = json_of(run_afm(fmt::format("fit {} --radius 20um --json", p.string())));
  EXPECT_EQ(j["options"]["radius"], "20um");
  const auto help = run_afm("fit --help");
  EXPECT_NE(help.out.find("--tip-radius"), std::string::npos);
  EXPECT_EQ(help.out.find("--radius"), std::string::npos) << help.out;
  EXPECT_EQ(run_afm(fmt::format("fit {} --radius 20um --tip-radius 20um", p.string())).exit_code, 1);
}

}  // namespace
