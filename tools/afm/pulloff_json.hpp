// The JSON of a pull-off campaign, written by `afm pulloff --json` and read back by
// `afm hamaker --from-pulloff`, `afm plot` and `afm report`: the one serializer and parser
// pair of that schema (keys in docs/adhesion.md). The library's types carry no JSON.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "afm/campaign.hpp"
#include "afm/hamaker.hpp"
#include "afm/stats.hpp"

namespace afm::cli {

/// "z = 1.96" or "Student t (n - 1 degrees of freedom)".
std::string coverage_description(stats::Coverage coverage);

/// The campaign as `afm pulloff --json` writes it: curves[], groups[], errors[],
/// duplicates[] and options{}. `group_by_text` and `populations_text` are the options as
/// the user gave them.
nlohmann::json campaign_json(const adhesion::Campaign& campaign, const adhesion::CampaignOptions& o,
                             const std::string& group_by_text, const std::string& populations_text);

/// Reads the groups of a pull-off result JSON. Throws ParseError (file, entry) when the
/// file is not such a result or a group lacks a required key. A group of one curve has a
/// null ci95_deflection_m: an error unless accept_single_curve (then single_curve is set).
std::vector<contact::PulloffGroup> read_pulloff_result(const std::string& path, bool accept_single_curve = false);

}  // namespace afm::cli
