// An independent closed-form force-curve generator for the fit tests. It writes its own
// contact laws (not libafm's kernels) and solves the cantilever balance k d = F(z - z_c - d)
// by its own bisection, so a fit that returns its inputs checks the kernels, the
// indentation geometry and the fitter against formulas written separately.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "afm/curve.hpp"

namespace fitgen {

constexpr double kPi = 3.14159265358979323846;

enum class Law { hertz, sphere, cone, pyramid, dmt, jkr, md };

struct Spec {
  Law law = Law::hertz;
  double Estar = 20e3;      // reduced modulus, Pa
  double R = 5e-6;          // radius, m
  double alpha = 0.3;       // half-opening angle, rad
  double W = 0.0;           // work of adhesion, J/m^2
  double k = 0.05;          // N/m
  double zc = 10e-6;        // contact point, m
  double z_before = 3e-6;   // baseline length before contact, m
  double z_after = 1.5e-6;  // piezo travel beyond contact, m
  std::size_t n = 1000;     // samples per segment
  double noise = 0.0;       // deflection noise rms, m
  double lambda = 1.0;      // Maugis parameter (Law::md)
  double thickness = 0.0;   // > 0: Law::hertz on a bonded layer of this thickness (nu = 0.5)
};

// The stiffer adhesive sample the DMT/JKR/MD tests use: E* = 2 MPa, R = 1 um, W = 20 mJ/m^2,
// k = 0.5 N/m, contact at z = 2 um, 0.6 um of baseline and 0.3 um of travel beyond contact.
inline Spec adhesive_spec(Law law) {
  Spec s;
  s.law = law;
  s.Estar = 2e6;
  s.R = 1e-6;
  s.W = 0.02;
  s.k = 0.5;
  s.zc = 2e-6;
  s.z_before = 0.6e-6;
  s.z_after = 0.3e-6;
  return s;
}

// F(delta) of the non-adhesive laws, each written from its paper in its own form.
inline double hertz(const Spec& s, double dl) { return dl <= 0 ? 0 : 4.0 * s.Estar / 3.0 * std::sqrt(s.R * dl * dl * dl); }
inline double cone(const Spec& s, double dl) { return dl <= 0 ? 0 : 2.0 * s.Estar * dl * dl * std::tan(s.alpha) / kPi; }
inline double pyramid(const Spec& s, double dl) { return dl <= 0 ? 0 : 0.7453 * s.Estar * dl * dl * std::tan(s.alpha); }
// Sneddon sphere, parametric in a: delta = a artanh(a/R), F = E* [ (a^2 + R^2) artanh(a/R) - a R ].
inline double sphere(const Spec& s, double dl) {
  if (dl <= 0) return 0;
  double lo = 0, hi = s.R;
  while (hi - lo > 1e-14 * s.R) {
    const double a = 0.5 * (lo + hi);
    (a * std::atanh(a / s.R) < dl ? lo : hi) = a;
  }
  const double a = 0.5 * (lo + hi);
  return s.Estar * ((a * a + s.R * s.R) * std::atanh(a / s.R) - a * s.R);
}

// Dimitriadis et al. 2002 (Biophys. J. 82, 2798) eq. 12 as printed for a bonded layer with
// nu = 0.5: F = F_Hertz (1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 + 0.0975 chi^4),
// chi = sqrt(R delta)/h.
inline double bottom_effect(const Spec& s, double dl) {
  if (s.thickness <= 0 || dl <= 0) return 1.0;
  const double x = std::sqrt(s.R * dl) / s.thickness;
  return 1 + 1.133 * x + 1.283 * x * x + 0.769 * x * x * x + 0.0975 * x * x * x * x;
}

inline double law_force(const Spec& s, double dl) {
  switch (s.law) {
    case Law::cone: return cone(s, dl);
    case Law::pyramid: return pyramid(s, dl);
    case Law::sphere: return sphere(s, dl);
    case Law::dmt: return dl < 0 ? 0 : hertz(s, dl) - 2 * kPi * s.R * s.W;
    default: return hertz(s, dl) * bottom_effect(s, dl);
  }
}

// Deflection d at piezo z: k d = F(z - zc - d), the root of an increasing function of d.
inline double balance(const Spec& s, double z, const std::function<double(double)>& F, double dlo) {
  double lo = dlo, hi = std::max(0.0, z - s.zc) + 1e-15;
  for (int i = 0; i < 200; ++i) {
    const double d = 0.5 * (lo + hi);
    (s.k * d - F(z - s.zc - d) < 0 ? lo : hi) = d;
  }
  return 0.5 * (lo + hi);
}

// JKR in a: delta = a^2/R - sqrt(2 pi W a / E*), F = 4 E* a^3/(3R) - sqrt(8 pi W E* a^3).
inline double jkr_delta(const Spec& s, double a) { return a * a / s.R - std::sqrt(2 * kPi * s.W * a / s.Estar); }
inline double jkr_F(const Spec& s, double a) {
  return 4 * s.Estar * a * a * a / (3 * s.R) - std::sqrt(8 * kPi * s.W * s.Estar * a * a * a);
}
// Piezo position of the JKR contact at radius a: z = zc + delta + F/k. Decreasing a below
// the minimum of z(a) the lever snaps off.
inline double jkr_z(const Spec& s, double a) { return s.zc + jkr_delta(s, a) + jkr_F(s, a) / s.k; }

// Maugis-Dugdale (Maugis 1992; Johnson & Greenwood 1997 eqs. 2.11-2.13), parametric in
// t = ln(m - 1), m = c/a, in long double: A_bar by bisection of the first MD equation
//   (lambda A^2/2)[s + (m^2 - 2) atan s] + (4 lambda^2 A/3)[s atan s - m + 1] = 1,
// then P_bar = A^3 - lambda A^2 [s + m^2 atan s], delta_bar = A^2 - (4/3) lambda A s,
// s = sqrt(m^2 - 1); F = pi W R P_bar, delta = delta_bar (pi^2 W^2 R / K^2)^(1/3), K = 4E*/3.
struct MdPoint {
  double delta, F;
};
inline MdPoint md_point(const Spec& s, double t) {
  using LD = long double;
  const LD mm1 = std::exp(static_cast<LD>(t)), m = 1 + mm1, sq = std::sqrt(mm1 * (m + 1)), at = std::atan(sq);
  const LD l = s.lambda, c1 = l / 2 * (sq + (m * m - 2) * at), c2 = 4 * l * l / 3 * (sq * at - mm1);
  LD lo = -80, hi = 80;  // ln A
  for (int i = 0; i < 72; ++i) {  // 160 / 2^72: below long double's resolution of ln A
    const LD mid = (lo + hi) / 2, A = std::exp(mid);
    (c1 * A * A + c2 * A < 1 ? lo : hi) = mid;
  }
  const LD A = std::exp((lo + hi) / 2);
  const LD P = A * A * A - l * A * A * (sq + m * m * at), D = A * A - 4 * l * A * sq / 3;
  const double K = 4 * s.Estar / 3;
  return {static_cast<double>(D) * std::cbrt(kPi * kPi * s.W * s.W * s.R / (K * K)),
          static_cast<double>(P) * kPi * s.W * s.R};
}
inline double md_z(const Spec& s, double t) {
  const MdPoint p = md_point(s, t);
  return s.zc + p.delta + p.F / s.k;
}

struct Branch {
  std::vector<double> z, d;
};

inline double z_at(const Spec& s, std::size_t i) {
  return s.zc - s.z_before + (s.z_before + s.z_after) * static_cast<double>(i) / static_cast<double>(s.n - 1);
}

// Approach: Hertz-type law without adhesion (the adhesive laws use Hertz on approach).
inline Branch approach(const Spec& s) {
  Spec a = s;
  if (s.law == Law::dmt || s.law == Law::jkr || s.law == Law::md) a.law = Law::hertz;
  Branch b;
  for (std::size_t i = 0; i < s.n; ++i) {
    const double z = z_at(s, i);
    b.z.push_back(z);
    b.d.push_back(z <= s.zc ? 0.0 : balance(a, z, [&](double dl) { return law_force(a, dl); }, 0.0));
  }
  return b;
}

// Retract: from the deepest z out; in contact until the lever snaps off, then free (d = 0).
inline Branch retract(const Spec& s) {
  Branch b;
  double a_stop = 0;
  if (s.law == Law::jkr) {  // minimum of z(a): the cantilever instability
    double best = 1e300;
    for (int i = 1; i <= 20000; ++i) {
      const double a = s.R * 1e-6 * std::pow(1e6, i / 20000.0);
      if (const double z = jkr_z(s, a); z < best) { best = z; a_stop = a; }
    }
  }
  // MD: the lever follows the contact from t = -20 (deep) while z(t) decreases; it snaps
  // off at the first minimum of z(t), or at a -> 0 (t = 40) when z decreases all the way.
  double t_stop = 40;
  if (s.law == Law::md) {
    double prev = md_z(s, -20);
    for (double t = -20 + 1e-2; t <= 40; t += 1e-2) {
      const double z = md_z(s, t);
      if (z > prev) { t_stop = t - 1e-2; break; }
      prev = z;
    }
  }
  bool free = false;
  for (std::size_t j = 0; j < s.n; ++j) {
    const double z = z_at(s, s.n - 1 - j);
    double d = 0.0;
    if (!free && s.law == Law::md) {
      if (z < md_z(s, t_stop)) {
        free = true;
      } else {
        double lo = -20, hi = t_stop;  // z(lo) > z >= z(hi)
        for (int i = 0; i < 64; ++i) (md_z(s, 0.5 * (lo + hi)) > z ? lo : hi) = 0.5 * (lo + hi);
        d = md_point(s, 0.5 * (lo + hi)).F / s.k;
      }
    } else if (!free && s.law == Law::jkr) {
      if (z < jkr_z(s, a_stop)) {
        free = true;
      } else {
        double lo = a_stop, hi = s.R;
        for (int i = 0; i < 200; ++i) (jkr_z(s, 0.5 * (lo + hi)) < z ? lo : hi) = 0.5 * (lo + hi);
        d = jkr_F(s, 0.5 * (lo + hi)) / s.k;
      }
    } else if (!free) {
      const double dmin = -2 * kPi * s.R * s.W / s.k - 1e-9;
      // DMT: the constant adhesion also below delta = 0 keeps the balance monotone in d;
      // the lever is free once delta < 0.
      auto F = [&](double dl) { return s.law == Law::dmt ? hertz(s, dl) - 2 * kPi * s.R * s.W : law_force(s, dl); };
      d = balance(s, z, F, dmin);
      if (z - s.zc - d < 0 && s.law == Law::dmt) { free = true; d = 0; }
      if (s.law != Law::dmt && z <= s.zc) d = 0;
    }
    b.z.push_back(z);
    b.d.push_back(d);
  }
  return b;
}

inline void add_noise(Branch& b, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, sigma);
  if (sigma > 0)
    for (double& d : b.d) d += g(rng);
}

inline afm::ForceCurve curve(const Spec& s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Branch a = approach(s), r = retract(s);
  add_noise(a, s.noise, rng);
  add_noise(r, s.noise, rng);
  afm::ForceCurve c;
  c.meta.spring_constant_N_per_m = s.k;
  c.meta.tip_radius_m = s.R;
  afm::Segment sa, sr;
  sa.kind = afm::SegmentKind::approach;
  sa.z_m = a.z;
  sa.deflection = a.d;
  sr.kind = afm::SegmentKind::retract;
  sr.z_m = r.z;
  sr.deflection = r.d;
  c.segments = {sa, sr};
  return c;
}

}  // namespace fitgen
