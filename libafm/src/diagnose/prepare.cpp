// Preparation of a measured curve for the diagnosis: samples, regions, jumps, the noise
// (second differences; far-field scatter and its AR(1) correlation) and the base model of
// everything the metadata says (docs/diagnose.md, "Base model").
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/forces.hpp"
#include "diagnose/internal.hpp"

namespace afm::diagnose::detail {

bool is_liquid(const Metadata& m) {
  if (m.ph || m.ionic_strength_mol_per_m3) return true;
  std::string e;
  for (char c : m.environment) e += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* w : {"water", "liquid", "buffer", "solution", "pbs", "nacl", "kcl", "ph", "saline", "ethanol", "oil"})
    if (e.find(w) != std::string::npos) return true;
  return false;
}

namespace {
// Scatter of the far-field samples about a quadratic in z fitted to each far field
// (approach far field and retract far field, each one contiguous run), pooled; and the
// lag-1 autocorrelation of that scatter (clamped to [0, 0.98]).
struct FarNoise {
  double rms_m = 0.0, phi = 0.0;
  std::size_t n = 0;
};

// One contiguous far-field run [b, e): scatter about a quadratic in z, and its lag-1 sums.
struct RunNoise {
  double ss = 0.0, s01 = 0.0, s00 = 0.0;
  std::size_t n = 0;
};
RunNoise run_noise(const Prepared& p, std::size_t b, std::size_t e) {
  RunNoise out;
  if (e < b + static_cast<std::size_t>(kMinBaselineSamples)) return out;
  // Least squares d = c0 + c1 x + c2 x^2, x = z scaled to [-1, 1] (normal equations).
  const double z0 = p.z[b], z1 = p.z[e - 1];
  const double mid = 0.5 * (z0 + z1), half = std::max(0.5 * std::fabs(z1 - z0), 1e-15);
  double a[3][4] = {};
  for (std::size_t i = b; i < e; ++i) {
    const double x = (p.z[i] - mid) / half, f[3] = {1.0, x, x * x};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a[r][c] += f[r] * f[c];
      a[r][3] += f[r] * p.d[i];
    }
  }
  for (int c = 0; c < 3; ++c)  // Gauss-Jordan, the matrix is positive definite
    for (int r = 0; r < 3; ++r) {
      if (r == c || a[c][c] == 0.0) continue;
      const double q = a[r][c] / a[c][c];
      for (int k = 0; k < 4; ++k) a[r][k] -= q * a[c][k];
    }
  double prev = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    const double x = (p.z[i] - mid) / half;
    double fit = 0.0;
    for (int c = 0; c < 3; ++c) fit += (a[c][c] != 0.0 ? a[c][3] / a[c][c] : 0.0) * (c == 0 ? 1.0 : c == 1 ? x : x * x);
    const double r = p.d[i] - fit;
    out.ss += r * r;
    if (i > b) {
      out.s01 += prev * r;
      out.s00 += prev * prev;
    }
    prev = r;
    ++out.n;
  }
  return out;
}

// The far-field noise: the two runs pooled when their variances agree within a factor 2;
// otherwise the quieter run alone (the other holds a force or a misplaced region border:
// a retract "far field" that begins before the real snap-off; a drag curve in water had
// 11 x the noise there). A factor 2 in variance is beyond the scatter of two estimates of
// one noise at >= 20 effective samples each (F(20, 20) 95 % point: 2.1).
FarNoise far_field_noise(const Prepared& p) {
  std::size_t e = 0;
  while (e < p.n_app && p.region[e] == Region::approach_far) ++e;
  RunNoise ra = run_noise(p, 0, e);
  std::size_t b = p.z.size();
  while (b > p.n_app && p.region[b - 1] == Region::retract_far) --b;
  RunNoise rr = run_noise(p, b, p.z.size());
  if (ra.n > 0 && rr.n > 0) {
    const double va = ra.ss / static_cast<double>(ra.n), vr = rr.ss / static_cast<double>(rr.n);
    if (va > 2.0 * vr) ra = RunNoise{};
    else if (vr > 2.0 * va) rr = RunNoise{};
  }
  FarNoise out;
  out.n = ra.n + rr.n;
  if (out.n > 0) out.rms_m = std::sqrt((ra.ss + rr.ss) / static_cast<double>(out.n));
  const double s00 = ra.s00 + rr.s00;
  if (s00 > 0.0) out.phi = std::clamp((ra.s01 + rr.s01) / s00, 0.0, 0.98);
  return out;
}

// Values the base model assumes when the metadata does not state them.
constexpr double kDefaultPoisson = 0.3;          // most solids 0.2-0.35
constexpr double kDefaultTemperature_K = 298.15;  // 25 C

// The contact law of the base model for the regime the Tabor parameter picks. In the
// Maugis-Dugdale band the simulator has no MD law: the limit whose pull-off coefficient
// (DMT 2, JKR 1.5) is nearer MD's at the Maugis parameter lambda
// (contact::md_pulloff_coefficient, Maugis 1992).
sim::ContactLaw base_contact_law(contact::Regime regime, double maugis_lambda) {
  if (regime == contact::Regime::dmt) return sim::ContactLaw::dmt;
  if (regime == contact::Regime::jkr) return sim::ContactLaw::jkr;
  const double c = contact::md_pulloff_coefficient(maugis_lambda);
  return std::abs(c - 2.0) <= std::abs(c - 1.5) ? sim::ContactLaw::dmt : sim::ContactLaw::jkr;
}

// The base model beyond k, R, A, D0 and the speed (set in prepare): everything else the
// metadata says. The elastic contact of the stated moduli, E* = 1/((1-nu1^2)/E1 +
// (1-nu2^2)/E2) (forces::effective_modulus), with the contact model that the Tabor
// parameter picks (contact::tabor_parameter, contact::regime_thesis_rule: the rule of
// `afm tabor`); the medium, the Debye length of the stated ionic strength, the Kelvin
// radius of the stated humidity, the temperature. Each assumption is listed with its source.
void add_base_model(const ForceCurve& c, const Options& o, Prepared& p) {
  const Metadata& m = c.meta;
  const sim::SimulationParameters& b = p.base;
  auto add = [&](std::string name, std::string value, double number, std::string source) {
    p.assumptions.push_back({std::move(name), std::move(value), number, std::move(source)});
  };
  add("spring_constant", fmt::format("{:.4g} N/m", b.spring_constant_N_per_m), b.spring_constant_N_per_m,
      "metadata spring_constant (or --spring-constant)");
  add("tip_radius", fmt::format("{:.4g} nm", b.tip_radius_m * 1e9), b.tip_radius_m, "metadata tip_radius (or --tip-radius)");
  add("hamaker", fmt::format("{:.4g} J", b.hamaker_J), b.hamaker_J,
      o.fit_hamaker ? (m.hamaker_J ? "flag --fit-hamaker (fitted; metadata hamaker as the start)" : "flag --fit-hamaker (fitted from 1e-20 J)")
                    : "metadata hamaker (or --hamaker)");
  add("cutoff_distance", fmt::format("{:.4g} nm", b.cutoff_distance_m * 1e9), b.cutoff_distance_m,
      m.cutoff_distance_m ? "metadata cutoff_distance" : "default (Israelachvili D0 = 0.165 nm)");
  add("speed", fmt::format("{:.4g} um/s", b.speed_m_per_s * 1e6), b.speed_m_per_s,
      m.velocity_m_per_s ? "metadata velocity" : "default (no piezo speed in the metadata)");
  add("medium", p.liquid ? "liquid" : "air", std::numeric_limits<double>::quiet_NaN(),
      !m.environment.empty() ? "metadata environment" + std::string(m.ph || m.ionic_strength_mol_per_m3 ? " (and ph / ionic_strength)" : "")
      : (m.ph || m.ionic_strength_mol_per_m3) ? "metadata ph / ionic_strength" : "default (no environment in the metadata)");
  double temperature = kDefaultTemperature_K;
  std::string t_source = "default (25 C)";
  if (auto it = m.extra.find("temperature"); it != m.extra.end()) {
    try {
      const double t = std::stod(it->second);
      if (t > 0.0 && std::isfinite(t)) {
        temperature = t < 150.0 ? t + 273.15 : t;  // a number below 150 is read as Celsius
        t_source = "metadata temperature";
      }
    } catch (const std::exception&) {
    }
  }
  add("temperature", fmt::format("{:.5g} K", temperature), temperature, t_source);
  p.temperature_K = temperature;

  // Contact.
  if (o.rigid_contact || !m.youngs_modulus_Pa) {
    add("contact_model", "rigid (hard wall)", std::numeric_limits<double>::quiet_NaN(),
        o.rigid_contact ? "flag --rigid-contact" : "default (no youngs_modulus in the metadata)");
  } else {
    const double nu1 = m.poisson_ratio.value_or(kDefaultPoisson);
    const double inv_sample = (1.0 - nu1 * nu1) / *m.youngs_modulus_Pa;
    double e_star = 1.0 / inv_sample;
    std::string src = m.poisson_ratio ? "metadata youngs_modulus, poisson_ratio" : "metadata youngs_modulus, default poisson_ratio 0.3";
    if (m.probe_youngs_modulus_Pa) {
      const double nu2 = m.probe_poisson_ratio.value_or(kDefaultPoisson);
      e_star = forces::effective_modulus(*m.youngs_modulus_Pa, nu1, *m.probe_youngs_modulus_Pa, nu2);
      src += m.probe_poisson_ratio ? ", probe_youngs_modulus, probe_poisson_ratio" : ", probe_youngs_modulus, default probe_poisson_ratio 0.3";
    } else {
      src += "; probe rigid (no probe_youngs_modulus)";
    }
    add("reduced_modulus", fmt::format("{:.4g} GPa", e_star / 1e9), e_star, src + " (1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2)");
    const double mu = contact::tabor_parameter(b.hamaker_J, b.tip_radius_m, e_star, b.cutoff_distance_m,
                                               contact::TaborConvention::thesis);
    const contact::Regime regime = contact::regime_thesis_rule(mu);
    add("tabor_parameter", fmt::format("{:.3g}", mu), mu, "from hamaker, tip_radius, E*, D0 (thesis convention, as afm tabor)");
    sim::ContactCompliance cc;
    cc.reduced_modulus_Pa = e_star;
    cc.law = base_contact_law(regime, contact::maugis_parameter(b.hamaker_J, b.tip_radius_m, e_star, b.cutoff_distance_m));
    const char* law = cc.law == sim::ContactLaw::jkr ? "JKR (contact::jkr_force; vdW outside the contact)"
                                                     : "DMT (Hertz + vdW outside the contact)";
    const std::string model = regime == contact::Regime::maugis_dugdale
                                  ? fmt::format("{} in place of MD: the limit whose pull-off coefficient is nearer "
                                                "Maugis-Dugdale's at this Maugis parameter (the simulator has no MD law)",
                                                law)
                                  : std::string(law);
    add("contact_model", model, std::numeric_limits<double>::quiet_NaN(),
        fmt::format("Tabor parameter {:.3g}: mu < 1 DMT, > 5 JKR, MD between", mu));
    p.base_effects.push_back(cc);
    p.base_e_star = e_star;
  }
  // Medium.
  if (m.ionic_strength_mol_per_m3 && *m.ionic_strength_mol_per_m3 > 0.0) {
    p.debye_m = forces::debye_length_m(*m.ionic_strength_mol_per_m3 / 1000.0);
    add("debye_length", fmt::format("{:.4g} nm", *p.debye_m * 1e9), *p.debye_m,
        "metadata ionic_strength (0.304 nm / sqrt(I[M]), water; the double_layer candidate's tied form)");
  }
  if (m.humidity && *m.humidity > 0.0 && *m.humidity < 1.0 && !p.liquid) {
    p.kelvin_radius_m = forces::kelvin_radius_m(*m.humidity, temperature);
    add("kelvin_radius", fmt::format("{:.4g} nm", *p.kelvin_radius_m * 1e9), *p.kelvin_radius_m,
        "metadata humidity and temperature (0.54 nm / ln(1/RH) at 20 C; the capillary candidate's Kelvin form)");
  }
  if (p.liquid)
    add("viscosity", "1 mPa s", 1e-3, "default (water; the hydrodynamic_drag candidate)");
}
}  // namespace

Prepared prepare(const ForceCurve& c, const Options& o) {
  Prepared p;
  p.src = &c;
  const std::string& file = c.meta.source_file;
  p.k = c.spring_constant();
  if (!c.meta.tip_radius_m) throw MissingMetadata("tip radius", "--tip-radius", file);
  if (!c.meta.hamaker_J && !o.fit_hamaker)
    throw MissingMetadata("hamaker (the known Hamaker constant; or use --fit-hamaker)", "--hamaker", file);
  const auto ia = c.index_of(SegmentKind::approach);
  const auto ir = c.index_of(SegmentKind::retract);
  if (!ia || !ir) throw InvalidArgument((file.empty() ? "" : file + ": ") + "diagnose needs an approach and a retract segment");
  const auto& sa = c.segments[*ia];
  const auto& sr = c.segments[*ir];
  if (sa.size() < 20 || sr.size() < 20)
    throw InvalidArgument((file.empty() ? "" : file + ": ") + "diagnose needs at least 20 points per segment");
  const auto da = c.deflection_m(*ia);
  const auto dr = c.deflection_m(*ir);
  for (const auto* v : {&da, &dr, &sa.z_m, &sr.z_m})
    for (double x : *v)
      if (!std::isfinite(x)) throw InvalidArgument((file.empty() ? "" : file + ": ") + "diagnose: non-finite sample");

  const adhesion::PulloffResult an = adhesion::analyze_pulloff(c);
  if (!an.contact.found)
    throw InvalidArgument((file.empty() ? "" : file + ": ") + "diagnose: no contact point found on the approach");
  p.z_contact = an.contact.z_m;
  p.sigma = std::max(an.approach_baseline.noise_rms, 1e-13);
  // No measured pull-off (e.g. repulsive double layer): the pull-off error is relative to
  // 3 sigma of the baseline noise, the smallest pull-off the analysis could have seen.
  p.delta_meas = std::max(an.pulloff_deflection_m.value_or(0.0), 3.0 * p.sigma);
  p.liquid = is_liquid(c.meta);

  p.n_app = sa.size();
  p.z = sa.z_m;
  p.z.insert(p.z.end(), sr.z_m.begin(), sr.z_m.end());
  p.d = da;
  p.d.insert(p.d.end(), dr.begin(), dr.end());
  // Time of each sample (the drift is linear in it): the file's time channel when both
  // segments have one and it runs forward over the whole curve, else piezo travel over
  // speed (the simulator's own clock, no dwell). Its origin is immaterial (the offset).
  {
    const double v_app = c.meta.velocity_m_per_s.value_or(kAssumedSpeed_m_per_s);
    const double v_ret = c.meta.retract_velocity_m_per_s.value_or(v_app);
    bool from_file = sa.time_s.size() == sa.size() && sr.time_s.size() == sr.size();
    if (from_file) {
      p.t = sa.time_s;
      p.t.insert(p.t.end(), sr.time_s.begin(), sr.time_s.end());
      for (std::size_t i = 1; i < p.t.size() && from_file; ++i) from_file = std::isfinite(p.t[i]) && p.t[i] >= p.t[i - 1];
    }
    if (!from_file) {
      p.t.assign(p.z.size(), 0.0);
      for (std::size_t i = 1; i < p.z.size(); ++i)
        p.t[i] = p.t[i - 1] + std::fabs(p.z[i] - p.z[i - 1]) / (i < p.n_app ? v_app : v_ret);
    }
  }
  // Regions from the measured curve's own analysis.
  const std::size_t so = an.snap_off_index.value_or(sr.size() / 2);
  p.region.resize(p.z.size());
  for (std::size_t i = 0; i < p.n_app; ++i) {
    const double z = sa.z_m[i];
    p.region[i] = z >= p.z_contact ? Region::contact
                  : z >= p.z_contact - o.near_field_m ? Region::approach_near
                                                      : Region::approach_far;
  }
  for (std::size_t j = 0; j < sr.size(); ++j) {
    Region r;
    if (j + 2 >= so && j <= so + 2) r = Region::pulloff;
    else if (j > so) r = Region::retract_far;
    else if (sr.z_m[j] >= p.z_contact) r = Region::contact;
    else r = Region::retract_adhesive;
    p.region[p.n_app + j] = r;
  }
  p.align_on_retract_far = true;

  // Samples beside a jump of the measured curve: where the jump falls between two samples
  // is below the resolution of either curve, so they carry no shape information (the
  // pull-off error reports the jump itself).
  p.at_jump.assign(p.z.size(), 0);
  for (std::size_t i = 1; i < p.z.size(); ++i) {
    if (i == p.n_app) continue;
    const double dd = std::fabs(p.d[i] - p.d[i - 1]), dz = std::fabs(p.z[i] - p.z[i - 1]);
    if (dd > std::max(8.0 * p.sigma, 3.0 * dz)) p.at_jump[i] = p.at_jump[i - 1] = 1;
  }

  // Noise from the second differences of each segment: d[i+1] - 2 d[i] + d[i-1] has
  // variance 6 sigma^2 for white noise and cancels linear trends (the contact slope);
  // the median (0.6745 sd for a Gaussian) ignores the jumps and curved stretches. Unlike
  // the baseline scatter it holds the noise of the whole curve, so the region where the
  // residual sits above the noise can be told from the largest region at the noise.
  {
    std::vector<double> dd;
    dd.reserve(p.z.size());
    for (std::size_t i = 1; i + 1 < p.z.size(); ++i)
      if (i != p.n_app && i + 1 != p.n_app) dd.push_back(std::fabs(p.d[i + 1] - 2.0 * p.d[i] + p.d[i - 1]));
    std::nth_element(dd.begin(), dd.begin() + static_cast<std::ptrdiff_t>(dd.size() / 2), dd.end());
    p.noise_m = dd.empty() ? p.sigma : dd[dd.size() / 2] / 0.6745 / std::sqrt(6.0);
    p.noise_white_m = p.noise_m;
  }
  // Coloured noise (AR(1)-like, 1/f): the second differences see only its high-frequency
  // part (0.4-0.6 of the RMS at lag-1 correlation 0.6-0.9). Where the far fields hold
  // enough samples, the noise is the scatter about a quadratic fitted to each far field
  // (no surface force there; drift, tilt and drag offsets are smooth), with its lag-1
  // correlation phi for the effective sample count.
  if (const auto far = far_field_noise(p); far.n >= 2 * kMinBaselineSamples) {
    p.noise_m = std::max(far.rms_m, p.noise_white_m);
    p.noise_phi = far.phi;
  }

  // Base model: metadata, and a z range covering the measured one around the contact.
  sim::SimulationParameters& b = p.base;
  b.spring_constant_N_per_m = p.k;
  b.tip_radius_m = *c.meta.tip_radius_m;
  b.hamaker_J = c.meta.hamaker_J.value_or(1e-20);
  b.cutoff_distance_m = c.meta.cutoff_distance_m.value_or(forces::kDefaultCutoff_m);
  b.speed_m_per_s = c.meta.velocity_m_per_s.value_or(kAssumedSpeed_m_per_s);
  if (c.meta.retract_velocity_m_per_s) b.retract_speed_m_per_s = *c.meta.retract_velocity_m_per_s;
  // The model covers the measured z range with a margin at both ends: the fitted piezo
  // shift moves the measured range in the model's frame, by several nm when a soft
  // contact puts the detected contact point past the undeflected one (the indentation at
  // snap-in). Without the margin the deepest contact samples fell beyond the model's
  // range and met a flat model value, which biased the shift, the offset and E*. The
  // drift and the baseline slope are added on the measured grid (Evaluator::Run), so the
  // longer model time axis does not matter.
  const double margin = 5e-9;
  const double z_lo_app = *std::min_element(sa.z_m.begin(), sa.z_m.end());
  const double z_hi = std::max(*std::max_element(sa.z_m.begin(), sa.z_m.end()),
                               *std::max_element(sr.z_m.begin(), sr.z_m.end()));
  const double z_lo_ret = *std::min_element(sr.z_m.begin(), sr.z_m.end());
  b.start_gap_m = std::max(1e-9, p.z_contact - z_lo_app) + margin;
  b.press_travel_m = std::max(1e-9, z_hi - p.z_contact) * 1.25 + 2.0 * margin;
  b.retract_beyond_m.reset();
  p.model_z_min_m = b.start_gap_m - (p.z_contact - z_lo_ret) - margin;
  b.min_retract_beyond_m = std::max(0.0, -p.model_z_min_m);
  b.points = std::clamp<std::size_t>(o.model_points, 200, 20000);
  b.noise_m = 0.0;
  b.environment = c.meta.environment.empty() ? "air" : c.meta.environment;
  // Model z = start_gap at the undeflected contact; measured contact at z_contact.
  p.shift0_m = p.z_contact - b.start_gap_m;
  add_base_model(c, o, p);
  return p;
}

}  // namespace afm::diagnose::detail
