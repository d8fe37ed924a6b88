// The library's campaign API on real instrument files (SOURCES.md): an Asylum force-map
// row exported point by point (each point file opens the whole row: 20 curves, not 800),
// and cantilevers of different spring constants in one group (issue 15 items 5 and 8).

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "afm/campaign.hpp"
#include "test_support.hpp"

namespace afm {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> files_in(const fs::path& dir, const std::string& suffix) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string().ends_with(suffix)) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(CampaignReal, AsylumRowExportIsTwentyCurves) {
  const auto files = files_in(test::real_file("ibw-forcemap-export/fdc_data_2/Line0000"), ".ibw");
  ASSERT_EQ(files.size(), 40u);  // 20 points x (Defl, ZSnsr)
  adhesion::CampaignOptions o;
  const auto c = adhesion::analyze_campaign(files, o);
  EXPECT_EQ(c.curves.size(), 20u);
  EXPECT_EQ(c.curves.size() + c.duplicates.size(), 800u);
  std::set<std::size_t> indices;
  for (const auto& rec : c.curves) indices.insert(rec.index);
  EXPECT_EQ(indices.size(), 20u);  // each point of the row once
}

TEST(CampaignReal, MixedCantileversAreSeparated) {
  adhesion::CampaignOptions o;
  const auto c = adhesion::analyze_campaign(files_in(test::real_file("ibw"), ".ibw"), o);
  ASSERT_FALSE(c.groups.empty());
  const auto& g = c.groups.front();
  EXPECT_GE(g.cantilevers.size(), 2u);
  EXPECT_FALSE(g.k_mean.has_value());  // a mean over different cantilevers describes none
  std::size_t n = 0;
  for (const auto& k : g.cantilevers) n += k.n;
  EXPECT_EQ(n, g.members.size());
  o.group_by = {"spring_constant"};
  const auto by_k = adhesion::analyze_campaign(files_in(test::real_file("ibw"), ".ibw"), o);
  for (const auto& gk : by_k.groups) EXPECT_LE(gk.cantilevers.size(), 1u) << gk.key;
}

}  // namespace
}  // namespace afm
