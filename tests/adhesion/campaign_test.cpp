// The library's campaign API (afm/campaign.hpp) on the shipped thesis campaign: each
// curve's pull-off against the value its generator wrote in the file's note, the group
// means against the thesis' Table 3.4, the PC populations against the group each file
// states, thread-count independence, a bad file in the batch, and the typed bridge to
// Hamaker inputs (contact::pulloff_groups, hamaker_request_from) against hand-computed
// values and against what `afm pulloff --json` writes.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "afm/campaign.hpp"
#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "afm/io.hpp"
#include "afm/uncertainty.hpp"
#include "json_support.hpp"
#include "test_support.hpp"

namespace afm {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> campaign_files() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(test::source_dir() / "data" / "thesis-campaign"))
    files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

adhesion::CampaignOptions options(unsigned threads) {
  adhesion::CampaignOptions o;
  o.group_by = {"sample"};
  o.threads = threads;
  return o;
}

// The generator's value in the file's note: "... generated pull-off deflection 124.0377 nm".
double generated_deflection_m(const std::string& file, std::string* group) {
  auto reader = io::open(file);
  auto c = reader->next();
  EXPECT_TRUE(c.has_value());
  const std::string& note = c->meta.extra.at("note");
  const std::string tag = "generated pull-off deflection ";
  const auto at = note.find(tag);
  EXPECT_NE(at, std::string::npos) << note;
  if (auto g = c->meta.extra.find("group"); g != c->meta.extra.end()) *group = g->second;
  return std::stod(note.substr(at + tag.size())) * 1e-9;
}

class ThesisCampaign : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { campaign_ = new adhesion::Campaign(adhesion::analyze_campaign(campaign_files(), options(2))); }
  static void TearDownTestSuite() { delete campaign_; }
  static const adhesion::Campaign& campaign() { return *campaign_; }

 private:
  static inline adhesion::Campaign* campaign_ = nullptr;
};

TEST_F(ThesisCampaign, EveryCurveMatchesItsGeneratedPulloff) {
  const auto& c = campaign();
  ASSERT_EQ(c.curves.size(), 325u);
  EXPECT_TRUE(c.errors.empty());
  EXPECT_TRUE(c.duplicates.empty());
  for (const auto& rec : c.curves) {
    std::string group;
    const double truth = generated_deflection_m(rec.file, &group);
    ASSERT_TRUE(rec.r.ok()) << rec.file;
    // The recorded minimum is the generated deflection plus one sample's noise
    // (0.08..0.14 nm rms) and the baseline fit's error: 1 nm is over 7 sigma.
    EXPECT_NEAR(*rec.r.pulloff_deflection_m, truth, 1e-9) << rec.file;
    EXPECT_DOUBLE_EQ(*rec.r.pulloff_force_N, *rec.r.spring_constant_N_per_m * *rec.r.pulloff_deflection_m) << rec.file;  // eq. 3.1
  }
}

TEST_F(ThesisCampaign, GroupMeansAreTheThesisTable) {
  // Table 3.4 (air): the generator standardises each set to these means exactly, so the
  // analysed mean differs only by the analysis' per-curve error (< 0.1 nm on average).
  const std::map<std::string, double> mean_nm = {
      {"mica", 104.54}, {"silica", 30.23}, {"calcite", 21.02}, {"GGBFS", 20.29}};
  std::map<std::string, const adhesion::GroupResult*> by_key;
  for (const auto& g : campaign().groups) by_key[g.key] = &g;
  ASSERT_EQ(by_key.size(), 5u);
  for (const auto& [key, m] : mean_nm) {
    ASSERT_TRUE(by_key.count(key)) << key;
    const auto& g = *by_key.at(key);
    EXPECT_NEAR(g.deflection.mean, m * 1e-9, 0.1e-9) << key;
    EXPECT_EQ(g.cantilevers.size(), 1u) << key;
    EXPECT_EQ(g.mixture.components, 1u) << key;
  }
  EXPECT_NEAR(*by_key.at("GGBFS")->k_mean, 0.200, 1e-12);
  EXPECT_NEAR(*by_key.at("mica")->r_mean, 76.98e-9, 1e-12);
}

TEST_F(ThesisCampaign, PortlandCementPopulationsAreTheFilesGroups) {
  const adhesion::GroupResult* pc = nullptr;
  for (const auto& g : campaign().groups)
    if (g.key == "PC") pc = &g;
  ASSERT_NE(pc, nullptr);
  ASSERT_EQ(pc->mixture.components, 2u);
  // Population A has the larger mean (116.33 nm), B the smaller (36.93 nm).
  EXPECT_NEAR(pc->mixture.populations[0].summary.mean, 116.33e-9, 0.1e-9);
  EXPECT_NEAR(pc->mixture.populations[1].summary.mean, 36.93e-9, 0.1e-9);
  std::size_t agree = 0;
  for (std::size_t i : pc->members) {
    std::string group;
    generated_deflection_m(campaign().curves[i].file, &group);
    agree += campaign().curves[i].population == group ? 1 : 0;
  }
  EXPECT_EQ(agree, pc->members.size());
}

TEST_F(ThesisCampaign, OneThreadGivesTheSameResults) {
  const auto one = adhesion::analyze_campaign(campaign_files(), options(1));
  ASSERT_EQ(one.curves.size(), campaign().curves.size());
  for (std::size_t i = 0; i < one.curves.size(); ++i) {
    EXPECT_EQ(one.curves[i].file, campaign().curves[i].file);
    EXPECT_EQ(*one.curves[i].r.pulloff_deflection_m, *campaign().curves[i].r.pulloff_deflection_m);
  }
  ASSERT_EQ(one.groups.size(), campaign().groups.size());
  for (std::size_t i = 0; i < one.groups.size(); ++i) {
    EXPECT_EQ(one.groups[i].key, campaign().groups[i].key);
    EXPECT_EQ(one.groups[i].deflection.mean, campaign().groups[i].deflection.mean);
    EXPECT_EQ(one.groups[i].deflection.ci95, campaign().groups[i].deflection.ci95);
  }
}

TEST(Campaign, ABadFileCostsOnlyItself) {
  const fs::path dir = test::temp_dir("campaign_bad_file");
  test::write_file(dir / "bad.csv", "# afm-curve: 1\n# spring_constant: 0.485 N/m\nsegment,z_nm,deflection_nm\napproach,1,x\n");
  auto files = campaign_files();
  files.resize(3);  // GGBFS_001..003
  files.insert(files.begin() + 1, (dir / "bad.csv").string());
  const auto c = adhesion::analyze_campaign(files, options(2));
  EXPECT_EQ(c.curves.size(), 3u);
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0].file, (dir / "bad.csv").string());
  EXPECT_NE(c.errors[0].message.find("bad.csv"), std::string::npos) << c.errors[0].message;
  ASSERT_EQ(c.groups.size(), 1u);
  EXPECT_EQ(c.groups[0].deflection.n, 3u);
}

TEST(Campaign, TheSameFileTwiceIsAnalysedOnce) {
  auto files = campaign_files();
  files.resize(2);
  files.push_back(files[0]);
  const auto c = adhesion::analyze_campaign(files, options(2));
  EXPECT_EQ(c.curves.size(), 2u);
  ASSERT_EQ(c.duplicates.size(), 1u);
  EXPECT_EQ(c.duplicates[0].file, files[0]);
  EXPECT_EQ(c.duplicates[0].same_as_file, files[0]);
}

TEST(Campaign, BadOptionsAreRefused) {
  auto o = options(1);
  o.group_by = {};
  EXPECT_THROW(adhesion::analyze_campaign(campaign_files(), o), InvalidArgument);
  o.group_by = {"sample", ""};
  EXPECT_THROW(adhesion::analyze_campaign(campaign_files(), o), InvalidArgument);
}

// The typed bridge gives the groups `afm hamaker --from-pulloff` reads from the JSON.
TEST_F(ThesisCampaign, PulloffGroupsAreWhatTheCliWrites) {
  const auto typed = contact::pulloff_groups(campaign());
  const auto r = test::run_afm("pulloff " + (test::source_dir() / "data" / "thesis-campaign").string() +
                               "/* --group-by sample --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = test::json_of(r);
  ASSERT_EQ(typed.size(), j["groups"].size());
  for (std::size_t i = 0; i < typed.size(); ++i) {
    const auto& g = j["groups"][i];
    EXPECT_EQ(typed[i].key, g["key"].get<std::string>());
    EXPECT_EQ(typed[i].n, g["n"].get<std::size_t>());
    EXPECT_EQ(typed[i].mean_deflection_m, g["mean_deflection_m"].get<double>());
    EXPECT_EQ(typed[i].ci95_deflection_m, g["ci95_deflection_m"].get<double>());
    EXPECT_EQ(*typed[i].spring_constant_N_per_m, g["spring_constant_N_per_m"].get<double>());
    EXPECT_EQ(*typed[i].tip_radius_m, g["tip_radius_m"].get<double>());
    ASSERT_EQ(typed[i].populations.size(), g["populations"].size());
    for (std::size_t p = 0; p < typed[i].populations.size(); ++p) {
      EXPECT_EQ(typed[i].populations[p].label, g["populations"][p]["label"].get<std::string>());
      EXPECT_EQ(typed[i].populations[p].mean_deflection_m, g["populations"][p]["mean_deflection_m"].get<double>());
    }
    // The moduli every curve of the group states (the JSON's curves[]).
    for (const auto& c : j["curves"]) {
      if (c["group"] != g["key"]) continue;
      const bool all = !c["probe_youngs_modulus_Pa"].is_null() && !c["probe_poisson_ratio"].is_null() &&
                       !c["youngs_modulus_Pa"].is_null() && !c["poisson_ratio"].is_null();
      ASSERT_EQ(typed[i].elastic.has_value(), all) << typed[i].key;
      if (!all) continue;
      EXPECT_EQ(typed[i].elastic->E1_Pa, c["probe_youngs_modulus_Pa"].get<double>());
      EXPECT_EQ(typed[i].elastic->nu1, c["probe_poisson_ratio"].get<double>());
      EXPECT_EQ(typed[i].elastic->E2_Pa, c["youngs_modulus_Pa"].get<double>());
      EXPECT_EQ(typed[i].elastic->nu2, c["poisson_ratio"].get<double>());
    }
  }
}

TEST(HamakerRequestFrom, TakesTheGroupAndItsOverrides) {
  contact::PulloffGroup g;
  g.key = "mica";
  g.n = 30;
  g.mean_deflection_m = 104.54e-9;
  g.ci95_deflection_m = 1.40e-9;
  g.spring_constant_N_per_m = 0.485;
  g.tip_radius_m = 76.98e-9;
  contact::HamakerRequest base;
  base.stated = uncertainty::Stated::standard;
  auto q = contact::hamaker_request_from(g, base, {}, "campaign.json");
  EXPECT_EQ(q.deflection_m, 104.54e-9);
  EXPECT_EQ(q.deflection_u_m, 1.40e-9);
  EXPECT_EQ(q.stated, uncertainty::Stated::expanded95);  // an interval of the mean is a 95 % half-width
  EXPECT_EQ(*q.spring_constant_N_per_m, 0.485);
  EXPECT_EQ(q.radius_m, 76.98e-9);
  q = contact::hamaker_request_from(g, base, {0.5, 20e-9}, "campaign.json");
  EXPECT_EQ(*q.spring_constant_N_per_m, 0.5);
  EXPECT_EQ(q.radius_m, 20e-9);
}

TEST(HamakerRequestFrom, OneCurveTakesItsBaselineNoise) {
  contact::PulloffGroup g;
  g.n = 1;
  g.single_curve = true;
  g.mean_deflection_m = 10e-9;
  g.curve_noise_m = 0.2e-9;
  g.spring_constant_N_per_m = 1.0;
  g.tip_radius_m = 10e-9;
  EXPECT_NEAR(contact::hamaker_request_from(g, {}, {}, "f").deflection_u_m, uncertainty::kCoverageFactor95 * 0.2e-9, 1e-24);
  g.curve_noise_m.reset();
  EXPECT_EQ(contact::hamaker_request_from(g, {}, {}, "f").deflection_u_m, 0.0);
}

TEST(HamakerRequestFrom, MissingCalibrationNamesTheFlag) {
  contact::PulloffGroup g;
  g.n = 3;
  g.mean_deflection_m = 10e-9;
  g.spring_constant_N_per_m = 1.0;
  try {
    contact::hamaker_request_from(g, {}, {}, "campaign.json");
    FAIL() << "no tip radius was accepted";
  } catch (const MissingMetadata& e) {
    EXPECT_NE(std::string(e.what()).find("--tip-radius"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("campaign.json"), std::string::npos) << e.what();
  }
  g.spring_constant_N_per_m.reset();
  EXPECT_THROW(contact::hamaker_request_from(g, {}, {}, "campaign.json"), MissingMetadata);
}

}  // namespace
}  // namespace afm
