// Evaluation of a model against the measured curves: one simulation per evaluation, the
// alignment (piezo shift, deflection offset), the prewhitened residuals, and the gaps per
// region (docs/diagnose.md, "Compare").
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "diagnose/internal.hpp"

namespace afm::diagnose::detail {

std::vector<sim::Effect> effects_of(const Model& m, const Prepared& p) {
  std::vector<sim::Effect> e;
  for (const auto& t : m.terms) {
    std::vector<double> v(t.u.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = to_physical(t.def->params[i], t.u[i]);
    e.push_back(t.def->make(v, p));
  }
  return e;
}

// Every effect of one simulation of curve p: the base model's (the stated elastic contact;
// replaced by a fitted contact_compliance term) and the model's terms.
std::vector<sim::Effect> all_effects_of(const Model& m, const Prepared& p) {
  std::vector<sim::Effect> e = effects_of(m, p);
  const bool fitted_contact = std::any_of(e.begin(), e.end(), [](const sim::Effect& x) {
    return std::holds_alternative<sim::ContactCompliance>(x);
  });
  std::vector<sim::Effect> out;
  for (const auto& b : p.base_effects)
    if (!(fitted_contact && std::holds_alternative<sim::ContactCompliance>(b))) out.push_back(b);
  out.insert(out.end(), e.begin(), e.end());
  return out;
}

Evaluator::Run Evaluator::simulate(const Model& m, std::size_t c) const {
  if (simulator) {  // a stand-in curve (dem_check.cpp) carries its artefacts already
    Run stand_in;
    static_cast<sim::SimulationResult&>(stand_in) = simulator(m, c);
    return stand_in;
  }
  const Prepared& p = (*curves)[c];
  sim::SimulationParameters sp = p.base;
  if (m.fit_hamaker) sp.hamaker_J = std::pow(10.0, m.log10_hamaker);
  Run run;
  std::vector<sim::Effect> physical;
  for (const auto& e : all_effects_of(m, p)) {
    if (const auto* v = std::get_if<sim::VirtualDeflection>(&e)) {
      run.slope += v->slope;
      if (v->amplitude_m != 0.0) {
        run.ripple_m = v->amplitude_m;
        run.ripple_period_m = v->period_m;
        run.ripple_phase_rad = v->phase_rad;
      }
    } else if (const auto* t = std::get_if<sim::ThermalDrift>(&e); t != nullptr && t->gap_rate_m_per_s == 0.0) {
      run.rate_m_per_s += t->deflection_rate_m_per_s;
      if (t->settling_amplitude_m != 0.0) {
        run.settling_m = t->settling_amplitude_m;
        run.settling_time_s = t->settling_time_s;
      }
    } else {
      physical.push_back(e);
    }
  }
  // The key of the physical part: the Hamaker constant and the terms that are simulated.
  std::vector<std::pair<const CandidateDef*, std::vector<double>>> key;
  for (const auto& term : m.terms)
    if (term.def->name != "virtual_deflection" && term.def->name != "thermal_drift") key.emplace_back(term.def, term.u);
  const double log10_hamaker = m.fit_hamaker ? m.log10_hamaker : 0.0;
  if (cache.size() != curves->size()) cache.assign(curves->size(), Cached{});
  Cached& hit = cache[c];
  if (hit.valid && hit.log10_hamaker == log10_hamaker && hit.terms == key) {
    static_cast<sim::SimulationResult&>(run) = hit.result;
    return run;
  }
  // The simulator picks a retract long enough for its own pull-off (so a model that
  // adheres longer than the measurement still separates); it goes at least as far back
  // as the measurement (base.min_retract_beyond_m), in one simulation.
  ++*simulations;
  hit.valid = false;
  hit.result = sim::simulate(sp, physical);
  hit.valid = true;
  hit.log10_hamaker = log10_hamaker;
  hit.terms = std::move(key);
  static_cast<sim::SimulationResult&>(run) = hit.result;
  return run;
}

// Model deflection and slope at measured z (model frame z - shift).
// `hint` (optional): the index found for the previous, neighbouring sample. The measured
// samples run along the model's z, so the partition point is mostly the hint or the one
// after it; only otherwise is it searched (the same index as the search: it is unique).
void Evaluator::sample(const Segment& s, double z, bool ascending, double& value, double& slope, std::size_t* hint) {
  const auto& zs = s.z_m;
  const std::size_t n = zs.size();
  // The first j with zs[j] past z (upper bound in the segment's direction).
  auto past = [&](std::size_t j) { return ascending ? zs[j] > z : z > zs[j]; };
  auto is_partition = [&](std::size_t j) { return j <= n && (j == 0 || !past(j - 1)) && (j == n || past(j)); };
  std::size_t j;
  if (hint != nullptr && is_partition(*hint)) {
    j = *hint;
  } else if (hint != nullptr && is_partition(*hint + 1)) {
    j = *hint + 1;
  } else if (ascending) {
    j = static_cast<std::size_t>(std::upper_bound(zs.begin(), zs.end(), z) - zs.begin());
  } else {
    j = static_cast<std::size_t>(std::upper_bound(zs.begin(), zs.end(), z, std::greater<double>()) - zs.begin());
  }
  if (hint != nullptr) *hint = j;
  if (j == 0 || j >= n) {
    value = j == 0 ? s.deflection.front() : s.deflection.back();
    slope = 0.0;
    return;
  }
  const double dz = zs[j] - zs[j - 1];
  slope = (s.deflection[j] - s.deflection[j - 1]) / dz;
  value = s.deflection[j - 1] + slope * (z - zs[j - 1]);
}

// Aligns the model to curve c: piezo shift and deflection offset by Gauss-Newton on the
// approach far field and the contact region (the samples whose model slope is not a
// jump), so that "baselines and contact points" coincide. Needs no new simulation.
std::array<double, 2> Evaluator::align(std::size_t c, const Run& r) const {
  const Prepared& p = (*curves)[c];
  const Segment* app = r.curve.find(SegmentKind::approach);
  const Segment* ret = r.curve.find(SegmentKind::retract);
  double shift = p.shift0_m, offset = 0.0;
  std::vector<double> art(p.z.size());  // the artefacts do not depend on the shift
  for (std::size_t i = 0; i < p.z.size(); ++i) art[i] = r.artefact(p, i);
  for (int it = 0; it < 8; ++it) {
    double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
    std::size_t hint_app = 0, hint_ret = 0;
    for (std::size_t i = 0; i < p.z.size(); ++i) {
      const Region reg = p.region[i];
      if (reg != Region::approach_far && reg != Region::contact &&
          !(p.align_on_retract_far && reg == Region::retract_far))
        continue;
      const bool approach = i < p.n_app;
      double v, g;
      sample(approach ? *app : *ret, p.z[i] - shift, approach, v, g, approach ? &hint_app : &hint_ret);
      if (std::fabs(g) > 3.0) continue;  // a jump of the model: not a slope
      const double res = p.d[i] - (v + offset + art[i]);
      // d res / d shift = g, d res / d offset = -1
      a11 += g * g;
      a12 += -g;
      a22 += 1.0;
      b1 += -g * res;
      b2 += res;
    }
    const double det = a11 * a22 - a12 * a12;
    if (!(a22 > 0.0)) break;
    double ds, doff;
    if (det > 1e-12 * a22 * a22) {
      ds = (a22 * b1 - a12 * b2) / det;
      doff = (a11 * b2 - a12 * b1) / det;
    } else {  // no slope information: offset only
      ds = 0.0;
      doff = b2 / a22;
    }
    ds = std::clamp(ds, -10e-9, 10e-9);
    shift += ds;
    offset += doff;
    if (std::fabs(ds) < 1e-13 && std::fabs(doff) < 1e-14) break;
  }
  return {shift, offset};
}

// Model deflection at the measured samples (metres), aligned.
std::vector<double> Evaluator::model_on_grid(std::size_t c, const Run& r, std::array<double, 2>* alignment,
                                             std::vector<char>* usable, const Model* explicit_alignment) const {
  const Prepared& p = (*curves)[c];
  std::array<double, 2> al;
  if (explicit_alignment != nullptr && !explicit_alignment->alignment.empty())
    al = {explicit_alignment->alignment[c][0] * 1e-9, explicit_alignment->alignment[c][1] * 1e-9};
  else
    al = align(c, r);
  if (alignment != nullptr) *alignment = al;
  const Segment* app = r.curve.find(SegmentKind::approach);
  const Segment* ret = r.curve.find(SegmentKind::retract);
  std::vector<double> out(p.z.size());
  if (usable != nullptr) usable->assign(p.z.size(), 1);
  std::size_t hint_app = 0, hint_ret = 0;
  const auto jumps_app = jump_intervals(*app), jumps_ret = jump_intervals(*ret);
  for (std::size_t i = 0; i < p.z.size(); ++i) {
    const bool approach = i < p.n_app;
    double v, g;
    sample(approach ? *app : *ret, p.z[i] - al[0], approach, v, g, approach ? &hint_app : &hint_ret);
    out[i] = v + al[1] + r.artefact(p, i);
    // Beside a jump of the model (within one measured spacing) or of the data.
    if (usable != nullptr &&
        (p.at_jump[i] || near_jump(approach ? jumps_app : jumps_ret, p.z[i] - al[0], spacing_at(p, i))))
      (*usable)[i] = 0;
  }
  return out;
}

// The z intervals (model frame) of segment s where the model is steeper than any stable
// branch away from a jump: |dd/dz| = |F'| / (k - F') is below 1 on every contact branch
// (F' < 0) and exceeds 1 only where F' > k/2, on the way into the saddle-node where the
// branch ends (the snap-in, the snap-off, a JKR neck's end). Consecutive steep intervals
// are merged.
std::vector<std::pair<double, double>> jump_intervals(const Segment& s) {
  std::vector<std::pair<double, double>> out;
  for (std::size_t j = 1; j < s.z_m.size(); ++j) {
    const double dz = std::fabs(s.z_m[j] - s.z_m[j - 1]);
    if (!(std::fabs(s.deflection[j] - s.deflection[j - 1]) > dz)) continue;
    const double lo = std::min(s.z_m[j], s.z_m[j - 1]), hi = std::max(s.z_m[j], s.z_m[j - 1]);
    if (!out.empty() && lo <= out.back().second + 1e-15) out.back().second = std::max(out.back().second, hi);
    else out.emplace_back(lo, hi);
  }
  return out;
}

bool near_jump(const std::vector<std::pair<double, double>>& jumps, double z, double h) {
  return std::any_of(jumps.begin(), jumps.end(),
                     [&](const auto& j) { return z + h >= j.first && z - h <= j.second; });
}

// The larger spacing of measured sample i to its neighbours in its segment.
double spacing_at(const Prepared& p, std::size_t i) {
  const std::size_t b = i < p.n_app ? 0 : p.n_app, e = i < p.n_app ? p.n_app : p.z.size();
  double h = 0.0;
  if (i > b) h = std::fabs(p.z[i] - p.z[i - 1]);
  if (i + 1 < e) h = std::max(h, std::fabs(p.z[i + 1] - p.z[i]));
  return h;
}

// Normalised residuals (measured - model) / sigma of curve c.
void Evaluator::residuals(const Model& m, std::size_t c, double* r) const {
  const auto sr = simulate(m, c);
  std::vector<char> use;
  const auto md = model_on_grid(c, sr, nullptr, &use, &m);
  const Prepared& p = (*curves)[c];
  for (std::size_t i = 0; i < p.z.size(); ++i) r[i] = use[i] ? (p.d[i] - md[i]) / p.sigma : 0.0;
  // Prewhitening for AR(1) noise of lag-1 correlation phi (Cochrane & Orcutt 1949;
  // Prais & Winsten 1954): w_i = (r_i - phi r_(i-1)) / sqrt(1 - phi^2) within each
  // segment, so the least squares, the BIC and the intervals see independent samples.
  // A coloured residual otherwise counts its slow wander as many independent
  // disagreements and BIC names effects that are only noise.
  if (ar1_phi > 0.0) {
    const double scale = 1.0 / std::sqrt(1.0 - ar1_phi * ar1_phi);
    for (std::size_t i = p.z.size() - 1; i > 0; --i)
      if (i != p.n_app) r[i] = (r[i] - ar1_phi * r[i - 1]) * scale;
  }
}

double Evaluator::rss(const Model& m) const {
  double s = 0.0;
  for (std::size_t c = 0; c < curves->size(); ++c) {
    std::vector<double> r((*curves)[c].z.size());
    residuals(m, c, r.data());
    for (double x : r) s += x * x;
  }
  return s;
}

Evaluator::ResidualStats Evaluator::residual_stats(const Model& m, const Model* other) const {
  double s01 = 0.0, s00 = 0.0, s11 = 0.0;
  ResidualStats out;
  for (std::size_t c = 0; c < curves->size(); ++c) {
    const Prepared& p = (*curves)[c];
    std::vector<double> r(p.z.size()), ro(other != nullptr ? p.z.size() : 0);
    residuals(m, c, r.data());
    std::vector<char> use, use_other;
    (void)model_on_grid(c, simulate(m, c), nullptr, &use, &m);
    if (other != nullptr) {
      residuals(*other, c, ro.data());
      (void)model_on_grid(c, simulate(*other, c), nullptr, &use_other, other);
      for (std::size_t i = 0; i < use.size(); ++i) use[i] = static_cast<char>(use[i] && use_other[i]);
    }
    for (std::size_t i = 0; i < p.z.size(); ++i) {
      if (!use[i]) continue;
      ++out.used;
      out.rss += r[i] * r[i];
      if (other != nullptr) out.rss_other += ro[i] * ro[i];
      if (i == 0 || i == p.n_app || !use[i - 1]) continue;
      s01 += r[i] * r[i - 1];
      s00 += r[i - 1] * r[i - 1];
      s11 += r[i] * r[i];
    }
  }
  out.lag1 = s00 > 0.0 && s11 > 0.0 ? s01 / std::sqrt(s00 * s11) : 0.0;
  return out;
}

std::size_t total_points(const std::vector<Prepared>& curves) {
  std::size_t n = 0;
  for (const auto& p : curves) n += p.z.size();
  return n;
}

// ---------------------------------------------------------------- gaps
std::vector<Segment> segments_on_grid(const Prepared& p, const std::vector<double>& deflection) {
  Segment a, r;
  a.kind = SegmentKind::approach;
  r.kind = SegmentKind::retract;
  for (std::size_t i = 0; i < p.z.size(); ++i) {
    Segment& s = i < p.n_app ? a : r;
    s.z_m.push_back(p.z[i]);
    s.deflection.push_back(deflection[i]);
  }
  return {a, r};
}

Gap gap_of(const Evaluator& ev, const Model& m, std::vector<ForceCurve>* model_curves) {
  Gap g;
  std::array<double, kRegionCount> ss{};
  double total = 0.0, pulloff_err = 0.0;
  std::size_t n = 0;
  for (std::size_t c = 0; c < ev.curves->size(); ++c) {
    const Prepared& p = (*ev.curves)[c];
    const auto sr = ev.simulate(m, c);
    std::vector<char> use;
    const auto md = ev.model_on_grid(c, sr, nullptr, &use);
    for (std::size_t i = 0; i < p.z.size(); ++i) {
      if (!use[i]) continue;
      const double rf = (p.d[i] - md[i]) * p.k * 1e9;  // nN
      const auto r = static_cast<std::size_t>(p.region[i]);
      ss[r] += rf * rf;
      ++g.region_points[r];
      total += rf * rf;
      ++n;
    }
    const double delta_model = sim::simple_pulloff(sr.curve).pulloff_deflection_m;
    pulloff_err += 100.0 * (delta_model - p.delta_meas) / p.delta_meas;
    if (model_curves != nullptr && c == 0) {
      ForceCurve mc;
      mc.meta = p.src->meta;
      mc.meta.source_file = "model";
      mc.segments = segments_on_grid(p, md);
      model_curves->push_back(std::move(mc));
    }
  }
  g.rms_nN = n ? std::sqrt(total / static_cast<double>(n)) : 0.0;
  for (std::size_t r = 0; r < kRegionCount; ++r)
    g.region_rms_nN[r] = g.region_points[r] ? std::sqrt(ss[r] / static_cast<double>(g.region_points[r])) : 0.0;
  g.pulloff_error_pct = pulloff_err / static_cast<double>(ev.curves->size());
  return g;
}

// Region whose squared residual in excess of the noise (noise_nN rms per sample)
// contributes most: where the residual sits above the noise, not merely the region with
// the most samples when the whole curve is near the noise floor.
Region worst_region(const Gap& g, double noise_nN) {
  std::size_t best = 0;
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < kRegionCount; ++r) {
    if (g.region_points[r] == 0) continue;
    const double contrib = (g.region_rms_nN[r] * g.region_rms_nN[r] - noise_nN * noise_nN) *
                           static_cast<double>(g.region_points[r]);
    if (contrib > worst) {
      worst = contrib;
      best = r;
    }
  }
  return static_cast<Region>(best);
}

// Mean signed residual in a region (nN): positive = measured above the model.
double mean_residual(const Evaluator& ev, const Model& m, Region region) {
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t c = 0; c < ev.curves->size(); ++c) {
    const Prepared& p = (*ev.curves)[c];
    std::vector<char> use;
    const auto md = ev.model_on_grid(c, ev.simulate(m, c), nullptr, &use);
    for (std::size_t i = 0; i < p.z.size(); ++i)
      if (use[i] && p.region[i] == region) {
        s += (p.d[i] - md[i]) * p.k * 1e9;
        ++n;
      }
  }
  return n ? s / static_cast<double>(n) : 0.0;
}

}  // namespace afm::diagnose::detail
