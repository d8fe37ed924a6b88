// From a pull-off campaign (adhesion::Campaign) to Hamaker inputs: the typed bridge that
// `afm hamaker --from-pulloff` takes through the campaign's JSON, for library users.

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "afm/campaign.hpp"
#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "afm/uncertainty.hpp"

namespace afm::contact {

namespace {

using Field = std::optional<double> (*)(const adhesion::CurveResult&);

// A value every curve of the group states and agrees on (to 1e-12 relative); absent when
// one disagrees or none states it.
std::optional<double> common_value(const adhesion::Campaign& c, const std::string& key, Field field) {
  std::optional<double> common;
  for (const auto& rec : c.curves) {
    if (rec.group != key) continue;
    const auto v = field(rec);
    if (!v || !std::isfinite(*v)) continue;
    if (common && std::abs(*common - *v) > 1e-12 * std::abs(*common)) return std::nullopt;
    common = v;
  }
  return common;
}

// The retract-baseline noise of a group's one accepted curve.
std::optional<double> single_curve_noise(const adhesion::Campaign& c, const std::string& key) {
  std::optional<double> noise;
  std::size_t found = 0;
  for (const auto& rec : c.curves) {
    if (rec.group != key || !rec.r.ok()) continue;
    ++found;
    noise = rec.r.retract_baseline.valid ? std::optional<double>(rec.r.retract_baseline.noise_rms) : std::nullopt;
  }
  if (found != 1 || !noise || *noise < 0.0) return std::nullopt;
  return noise;
}

std::optional<ElasticPair> common_moduli(const adhesion::Campaign& c, const std::string& key) {
  const auto e1 = common_value(c, key, [](const adhesion::CurveResult& r) { return r.probe_youngs_modulus_Pa; });
  const auto nu1 = common_value(c, key, [](const adhesion::CurveResult& r) { return r.probe_poisson_ratio; });
  const auto e2 = common_value(c, key, [](const adhesion::CurveResult& r) { return r.youngs_modulus_Pa; });
  const auto nu2 = common_value(c, key, [](const adhesion::CurveResult& r) { return r.poisson_ratio; });
  if (!e1 || !nu1 || !e2 || !nu2) return std::nullopt;
  const ElasticPair e{*e1, *nu1, *e2, *nu2};
  try {
    e.validate();
  } catch (const InvalidArgument&) {
    return std::nullopt;  // e.g. nu = 0.5 is outside the Tabor kernels' range
  }
  return e;
}

std::optional<double> mean_if(const stats::Summary& s) { return s.n > 0 ? std::optional<double>(s.mean) : std::nullopt; }
std::optional<double> ci_if(const stats::Summary& s) { return s.n > 1 ? std::optional<double>(s.ci95) : std::nullopt; }

PulloffGroup group_of(const adhesion::Campaign& c, const adhesion::GroupResult& g) {
  PulloffGroup pg;
  pg.key = g.key;
  pg.n = g.deflection.n;
  pg.single_curve = pg.n == 1;
  pg.mean_deflection_m = g.deflection.mean;
  pg.ci95_deflection_m = pg.single_curve ? 0.0 : g.deflection.ci95;
  if (pg.single_curve) pg.curve_noise_m = single_curve_noise(c, g.key);
  pg.mean_force_N = mean_if(g.force);
  pg.ci95_force_N = ci_if(g.force);
  pg.spring_constant_N_per_m = g.k_mean;
  if (!pg.spring_constant_N_per_m)
    pg.spring_constant_N_per_m =
        common_value(c, g.key, [](const adhesion::CurveResult& r) { return r.r.spring_constant_N_per_m; });
  pg.tip_radius_m = g.r_mean;
  if (!pg.tip_radius_m)
    pg.tip_radius_m = common_value(c, g.key, [](const adhesion::CurveResult& r) { return r.tip_radius_m; });
  pg.elastic = common_moduli(c, g.key);
  for (const auto& p : g.mixture.populations) {
    PulloffGroup::Population pop;
    pop.n = p.summary.n;
    pop.mean_deflection_m = p.summary.mean;
    pop.ci95_deflection_m = p.summary.n > 1 ? p.summary.ci95 : 0.0;  // one curve: 0, not an interval
    pop.label = p.label;
    pg.populations.push_back(pop);
  }
  return pg;
}

}  // namespace

std::vector<PulloffGroup> pulloff_groups(const adhesion::Campaign& campaign) {
  std::vector<PulloffGroup> out;
  for (const auto& g : campaign.groups)
    if (g.deflection.n > 0) out.push_back(group_of(campaign, g));
  return out;
}

HamakerRequest hamaker_request_from(const PulloffGroup& g, HamakerRequest q, const GroupOverrides& overrides,
                                    const std::string& source) {
  q.deflection_m = g.mean_deflection_m;
  q.deflection_u_m = g.ci95_deflection_m;  // 95 % interval of the mean (thesis convention)
  q.stated = uncertainty::Stated::expanded95;
  if (g.single_curve) {
    // One curve: no spread to take an interval of the mean from. What can be given is the
    // curve's own reading noise (its baseline rms, a standard uncertainty, as a 95 %
    // half-width here) when known, else nothing.
    q.deflection_u_m = g.curve_noise_m ? uncertainty::kCoverageFactor95 * *g.curve_noise_m : 0.0;
  }
  q.spring_constant_N_per_m = overrides.spring_constant_N_per_m ? overrides.spring_constant_N_per_m
                                                                : g.spring_constant_N_per_m;
  if (!q.spring_constant_N_per_m) throw MissingMetadata("spring constant", "--spring-constant", source);
  if (!q.elastic && g.elastic) q.elastic = g.elastic;
  const auto radius = overrides.tip_radius_m ? overrides.tip_radius_m : g.tip_radius_m;
  if (!radius) throw MissingMetadata("tip radius", "--tip-radius", source);
  q.radius_m = *radius;
  return q;
}

}  // namespace afm::contact
