// Contact mechanics of the adhesive sphere-plane contact: DMT, JKR and Maugis-Dugdale
// pull-off, the Tabor and Maugis parameters, the regime (DMT / MD / JKR), and the inversion
// of a pull-off force for the Hamaker constant. Every kernel is one stateless template,
// usable with double and with ceres::Jet (automatic differentiation); SI units throughout.
// The work of adhesion, surface energy and effective modulus come from afm/forces.hpp.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

#include "afm/error.hpp"
#include "afm/forces.hpp"

namespace afm::contact {

using forces::kPi;

/// Contact model used to relate pull-off force to the work of adhesion.
enum class Model { dmt, jkr, maugis_dugdale };
/// How the Tabor parameter is formed: with gamma = A/(24 pi D0^2) = W/2 (the thesis'
/// Table 3.3) or with the work of adhesion W (Tabor 1977; Johnson & Greenwood 1997).
enum class TaborConvention { thesis, work_of_adhesion };
/// Contact regime.
enum class Regime { dmt, maugis_dugdale, jkr };

std::string_view to_string(Model m);            ///< "dmt", "jkr", "md"
std::string_view to_string(TaborConvention c);  ///< "thesis", "work-of-adhesion"
std::string_view to_string(Regime r);           ///< "DMT", "MD", "JKR"
/// Parses "dmt", "jkr", "md" (also "maugis-dugdale"); InvalidArgument otherwise.
Model parse_model(std::string_view text);
/// Parses "thesis", "work-of-adhesion" (also "textbook", "W"); InvalidArgument otherwise.
TaborConvention parse_tabor_convention(std::string_view text);

namespace detail {
/// The value part of a double or of a ceres::Jet (member `a`), without including Ceres.
template <class T>
double scalar(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(x);
  } else {
    return x.a;
  }
}
}  // namespace detail

/// Pull-off coefficients c in F = c pi R W (thesis eq. 3.2).
inline constexpr double kDmtCoefficient = 2.0;  ///< Derjaguin, Muller & Toporov 1975
inline constexpr double kJkrCoefficient = 1.5;  ///< Johnson, Kendall & Roberts 1971
/// lambda = 1.1570 mu, mu the Tabor parameter formed with the work of adhesion
/// (Johnson & Greenwood 1997, J. Colloid Interface Sci. 192, 326, eq. 2.6 and below).
inline constexpr double kMaugisPerTabor = 1.157;

/// Pull-off force F = c pi R W (thesis eq. 3.2).
template <class T>
T pulloff_force(const T& coefficient, const T& radius_m, const T& work_of_adhesion_J_per_m2) {
  return coefficient * kPi * radius_m * work_of_adhesion_J_per_m2;
}

/// DMT pull-off F = 2 pi R W (Derjaguin, Muller & Toporov 1975; thesis eq. 3.2).
template <class T>
T dmt_pulloff_force(const T& radius_m, const T& work_of_adhesion_J_per_m2) {
  return T(kDmtCoefficient) * kPi * radius_m * work_of_adhesion_J_per_m2;
}

/// JKR pull-off F = (3/2) pi R W (Johnson, Kendall & Roberts 1971; thesis eq. 3.2).
template <class T>
T jkr_pulloff_force(const T& radius_m, const T& work_of_adhesion_J_per_m2) {
  return T(kJkrCoefficient) * kPi * radius_m * work_of_adhesion_J_per_m2;
}

/// Work of adhesion from a pull-off force, W = F / (c pi R): thesis eq. 3.2 solved for W
/// (c = 2 DMT, 1.5 JKR).
template <class T>
T work_of_adhesion_from_pulloff(const T& force_N, const T& radius_m, const T& coefficient) {
  return force_N / (coefficient * kPi * radius_m);
}

/// The elastic constant K = (4/3) E* of the Hertz, DMT and JKR contact-radius laws
/// (Johnson 1985, Contact Mechanics, eq. 4.22; JKR 1971 write it K).
template <class T>
T contact_modulus_K(const T& effective_modulus_Pa) {
  return 4.0 / 3.0 * effective_modulus_Pa;
}

/// DMT contact radius under the applied load L (positive compressive): a^3 = (R / K)
/// (L + 2 pi W R), the Hertz radius under L plus the DMT adhesion (Derjaguin, Muller &
/// Toporov 1975, J. Colloid Interface Sci. 53, 314; Maugis 2000, Contact, Adhesion and
/// Rupture of Elastic Solids). K = (4/3) E*.
template <class T>
T dmt_contact_radius(const T& radius_m, const T& effective_modulus_Pa,
                     const T& work_of_adhesion_J_per_m2, const T& load_N) {
  using std::cbrt;
  return cbrt(radius_m / contact_modulus_K(effective_modulus_Pa) *
              (load_N + dmt_pulloff_force(radius_m, work_of_adhesion_J_per_m2)));
}

/// JKR contact radius under the applied load L: a^3 = (R / K) [L + 3 pi W R +
/// sqrt(6 pi W R L + (3 pi W R)^2)] (Johnson, Kendall & Roberts 1971, Proc. R. Soc. Lond.
/// A 324, 301, eq. 13); 3 pi W R is twice the JKR pull-off force. K = (4/3) E*.
template <class T>
T jkr_contact_radius(const T& radius_m, const T& effective_modulus_Pa,
                     const T& work_of_adhesion_J_per_m2, const T& load_N) {
  using std::cbrt;
  using std::sqrt;
  const T c = 2.0 * jkr_pulloff_force(radius_m, work_of_adhesion_J_per_m2);
  return cbrt(radius_m / contact_modulus_K(effective_modulus_Pa) *
              (load_N + c + sqrt(2.0 * c * load_N + c * c)));
}

/// The Carpick-Ogletree-Salmeron transition form of the contact radius, a / a0 = [(alpha +
/// sqrt(1 + L/Lc)) / (1 + alpha)]^(2/3), Lc > 0 the critical (pull-off) load, alpha from 0
/// (DMT) to 1 (JKR) (Carpick, Ogletree & Salmeron 1999, J. Colloid Interface Sci. 211, 395,
/// eq. 9). alpha = 1 reproduces JKR with Lc = (3/2) pi W R, alpha = 0 DMT with Lc = 2 pi W R.
template <class T>
T cos_contact_radius_ratio(const T& alpha, const T& load_over_Lc) {
  using std::pow;
  using std::sqrt;
  return pow((alpha + sqrt(1.0 + load_over_Lc)) / (1.0 + alpha), 2.0 / 3.0);
}

/// Hamaker constant from a pull-off force, A12 = 12 D0^2 F / (c R): eq. 3.2 with
/// W12 = A12/(12 pi D0^2) (eq. 3.3); with F = k delta this is thesis eq. 3.5.
template <class T>
T hamaker_from_pulloff_force(const T& force_N, const T& radius_m, const T& cutoff_m,
                             const T& coefficient) {
  return 12.0 * cutoff_m * cutoff_m * force_N / (coefficient * radius_m);
}

/// Tabor parameter mu = [R g^2 / (E*^2 D0^3)]^(1/3) (Tabor 1977, J. Colloid Interface
/// Sci. 58, 2). g = gamma = A/(24 pi D0^2) in the thesis convention (Table 3.3; the
/// printed eq. 3.4 drops the square on E*, a typo: only E*^2 is dimensionless), g = W =
/// A/(12 pi D0^2) in the work-of-adhesion (textbook) convention.
template <class T>
T tabor_parameter(const T& hamaker_J, const T& radius_m, const T& effective_modulus_Pa,
                  const T& cutoff_m, TaborConvention convention) {
  using std::cbrt;
  const T g = convention == TaborConvention::thesis ? forces::surface_energy(hamaker_J, cutoff_m)
                                                    : forces::work_of_adhesion(hamaker_J, cutoff_m);
  return cbrt(radius_m * g * g /
              (effective_modulus_Pa * effective_modulus_Pa * cutoff_m * cutoff_m * cutoff_m));
}

/// Maugis parameter lambda = 1.157 mu(W) (Johnson & Greenwood 1997), always formed with
/// the work of adhesion whatever convention the Tabor parameter is printed in.
template <class T>
T maugis_parameter(const T& hamaker_J, const T& radius_m, const T& effective_modulus_Pa,
                   const T& cutoff_m) {
  return kMaugisPerTabor * tabor_parameter(hamaker_J, radius_m, effective_modulus_Pa, cutoff_m,
                                           TaborConvention::work_of_adhesion);
}

/// Regime by the thesis rule on the Tabor parameter: mu < 1 DMT, mu > 5 JKR, else MD.
inline Regime regime_thesis_rule(double tabor) {
  if (tabor < 1.0) return Regime::dmt;
  if (tabor > 5.0) return Regime::jkr;
  return Regime::maugis_dugdale;
}

/// Regime by the Johnson-Greenwood adhesion map (1997, Fig. 1) on the Maugis parameter:
/// lambda < 0.1 DMT, lambda > 5 JKR, Maugis-Dugdale between.
inline Regime regime_johnson_greenwood(double maugis_lambda) {
  if (maugis_lambda < 0.1) return Regime::dmt;
  if (maugis_lambda > 5.0) return Regime::jkr;
  return Regime::maugis_dugdale;
}

/// Dimensionless load P_bar = P/(pi W R) of the Maugis-Dugdale contact at m = c/a (ratio
/// of the cohesive-zone radius to the contact radius), with the contact radius A_bar from
/// the first MD equation (Maugis 1992, J. Colloid Interface Sci. 150, 243, eqs. 6.15 and
/// 6.17; Johnson & Greenwood 1997 eqs. 2.11, 2.12):
///   (lambda A^2/2)[s + (m^2-2) atan s] + (4 lambda^2 A/3)[s atan s - m + 1] = 1,
///   P_bar = A^3 - lambda A^2 [s + m^2 atan s],  s = sqrt(m^2 - 1).
/// `m_minus_1` = m - 1 > 0 (passed separately so that m -> 1 keeps its precision).
template <class T>
T md_dimensionless_load(double m_minus_1, const T& lambda);

/// The dimensionless contact radius A_bar = a (K/(pi W R^2))^(1/3) of the Maugis-Dugdale
/// contact at m = c/a: the positive root of the first MD equation quoted above (Maugis 1992
/// eq. 6.17; Johnson & Greenwood 1997 eq. 2.11).
template <class T>
T md_dimensionless_radius(double m_minus_1, const T& lambda) {
  using std::sqrt;
  const double m = 1.0 + m_minus_1;
  const double s = std::sqrt(m_minus_1 * (m + 1.0));
  const double at = std::atan(s);
  // s atan s - (m - 1): both terms ~ 2(m-1) as m -> 1; the series keeps the digits.
  double q;
  if (s < 1e-3) {
    q = s * s - s * s * s * s / 3.0 - m_minus_1;
  } else {
    q = s * at - m_minus_1;
  }
  const T qa = 0.5 * lambda * (s + (m * m - 2.0) * at);
  const T qb = (4.0 / 3.0) * lambda * lambda * q;
  // Positive root of qa A^2 + qb A - 1 = 0, in the form without cancellation.
  return 2.0 / (qb + sqrt(qb * qb + 4.0 * qa));
}

template <class T>
T md_dimensionless_load(double m_minus_1, const T& lambda) {
  const double m = 1.0 + m_minus_1;
  const double s = std::sqrt(m_minus_1 * (m + 1.0));
  const T a_bar = md_dimensionless_radius(m_minus_1, lambda);
  return a_bar * a_bar * a_bar - lambda * a_bar * a_bar * (s + m * m * std::atan(s));
}

/// Dimensionless indentation of the Maugis-Dugdale contact at m = c/a,
///   delta_bar = A_bar^2 - (4/3) lambda A_bar sqrt(m^2 - 1),
/// delta_bar = delta (K^2/(pi^2 W^2 R))^(1/3), K = 4E*/3 (Maugis 1992, J. Colloid Interface
/// Sci. 150, 243, eq. 6.18; Johnson & Greenwood 1997 eq. 2.13). lambda -> infinity gives
/// JKR's a^2/R - sqrt(2 pi W a/E*), lambda -> 0 Hertz's a^2/R.
template <class T>
T md_dimensionless_depth(double m_minus_1, const T& lambda) {
  const double s = std::sqrt(m_minus_1 * (m_minus_1 + 2.0));
  const T a_bar = md_dimensionless_radius(m_minus_1, lambda);
  return a_bar * a_bar - (4.0 / 3.0) * lambda * a_bar * s;
}

/// The m - 1 at which the MD load is least (the pull-off under load control), found by a
/// scan of log(m - 1) and a golden-section refinement. lambda > 0.
inline double md_pulloff_m_minus_1(double lambda) {
  if (!(lambda > 0.0) || !std::isfinite(lambda)) {
    throw InvalidArgument("Maugis-Dugdale: lambda = " + std::to_string(lambda) +
                          ". Violated constraint: 0 < lambda < infinity");
  }
  auto f = [lambda](double t) { return md_dimensionless_load(std::exp(t), lambda); };
  constexpr double t_lo = -18.0, t_hi = 40.0, step = 0.25;
  double best_t = t_lo, best = f(t_lo);
  for (double t = t_lo + step; t <= t_hi; t += step) {
    const double v = f(t);
    if (v < best) {
      best = v;
      best_t = t;
    }
  }
  double a = best_t - step, b = best_t + step;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = f(x1), f2 = f(x2);
  while (b - a > 1e-10) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    }
  }
  return std::exp(0.5 * (a + b));
}

/// Exact Maugis-Dugdale pull-off coefficient c(lambda) = -min P_bar, F = c pi R W, from
/// 2 (DMT, lambda -> 0) to 1.5 (JKR, lambda -> infinity). The minimising m is found in
/// double; the value is then evaluated in T at that m, which by the envelope theorem
/// (dP/dm = 0 there) carries the exact first derivative in lambda for ceres::Jet.
template <class T>
T md_pulloff_coefficient(const T& lambda) {
  const double mm1 = md_pulloff_m_minus_1(detail::scalar(lambda));
  return -md_dimensionless_load(mm1, lambda);
}

/// The same coefficient from a table built once from the exact solver (cubic Hermite in
/// log lambda on 1e-4..1e3, relative error below 1e-8; the exact solver outside). Fast
/// enough for Monte Carlo and fixed-point loops. Thread-safe. `dc_dlambda` receives the
/// derivative when not null.
double md_pulloff_coefficient_tabulated(double lambda, double* dc_dlambda = nullptr);

/// The tabulated coefficient for double or ceres::Jet (first order through the derivative).
template <class T>
T md_pulloff_coefficient_fast(const T& lambda) {
  const double l0 = detail::scalar(lambda);
  double d = 0.0;
  const double c = md_pulloff_coefficient_tabulated(l0, &d);
  if constexpr (std::is_arithmetic_v<T>) {
    return c;
  } else {
    return T(c) + d * (lambda - T(l0));
  }
}

/// Carpick-Ogletree-Salmeron approximation of c(lambda) (Carpick, Ogletree & Salmeron
/// 1999, J. Colloid Interface Sci. 211, 395; the form of methods.md section 2):
/// c = 7/4 - (1/4)(4.04 lambda^1.4 - 1)/(4.04 lambda^1.4 + 1). Within 1.7 % of the exact
/// value.
template <class T>
T cos_pulloff_coefficient(const T& lambda) {
  using std::pow;
  const T p = 4.04 * pow(lambda, 1.4);
  return 1.75 - 0.25 * (p - 1.0) / (p + 1.0);
}

/// Hamaker constant from a pull-off force with the Maugis-Dugdale coefficient. Since
/// lambda depends on A (through W), A = 12 D0^2 F / (c(lambda(A)) R) is a fixed point,
/// solved by iteration from the DMT value (a contraction: |dA_next/dA| = (2/3) lambda
/// |c'|/c < 0.2). The iteration runs in T, so a ceres::Jet carries the derivatives of the
/// converged value. `iterations` receives the count when not null.
template <class T>
T hamaker_maugis_dugdale(const T& force_N, const T& radius_m, const T& cutoff_m,
                         const T& effective_modulus_Pa, int* iterations = nullptr) {
  using std::abs;
  T a = hamaker_from_pulloff_force(force_N, radius_m, cutoff_m, T(kDmtCoefficient));
  int extra = 0;
  for (int it = 1; it <= 200; ++it) {
    const T lambda = maugis_parameter(a, radius_m, effective_modulus_Pa, cutoff_m);
    const T next = hamaker_from_pulloff_force(force_N, radius_m, cutoff_m,
                                              md_pulloff_coefficient_fast(lambda));
    const double change = std::abs(detail::scalar(next) - detail::scalar(a));
    a = next;
    // A few more steps after the value converged let the derivatives converge too.
    if (change <= 1e-14 * std::abs(detail::scalar(a)) && ++extra >= 4) {
      if (iterations) *iterations = it;
      return a;
    }
  }
  throw InvalidArgument("Maugis-Dugdale Hamaker inversion did not converge in 200 iterations");
}


// ----------------------------------------------------------------------------------------
// Indentation: force F against indentation depth delta of a rigid probe on an elastic
// half-space of reduced modulus E* (for a rigid probe E* = E/(1 - nu^2)), delta > 0 in
// contact. Laws whose depth is a function of the contact radius a are solved for a in
// double; a ceres::Jet then gets the exact first derivative by one Newton step in T at that
// root (implicit function theorem), as md_pulloff_coefficient does with the envelope theorem.

namespace detail {
/// a = a0 - g(a0)/g'(a0) with g(a) = depth(a; parameters) - delta evaluated in T at the
/// double root a0: the value stays a0, the derivatives become those of the exact root.
template <class T>
T lift_root(double a0, const T& depth_at_a0_minus_delta, double ddepth_da) {
  return T(a0) - depth_at_a0_minus_delta / ddepth_da;
}
/// Root of an increasing f on (lo, hi) by bisection to 1e-15 relative (f(lo) < 0 < f(hi)).
template <class F>
double bisect_increasing(F f, double lo, double hi) {
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace detail

/// Sneddon's cone, F = (2/pi) E* tan(alpha) delta^2, alpha the half-opening angle (Sneddon
/// 1965, Int. J. Eng. Sci. 3, 47, eq. 6.5). 0 out of contact.
template <class T>
T sneddon_cone_force(const T& reduced_modulus_Pa, const T& half_angle_rad, const T& depth_m) {
  using std::tan;
  if (depth_m <= T(0.0)) return T(0.0);
  return 2.0 / kPi * reduced_modulus_Pa * tan(half_angle_rad) * depth_m * depth_m;
}

/// Four-sided regular pyramid, F = 0.7453 E* tan(alpha) delta^2, alpha the half-angle to the
/// face (Bilodeau 1992, J. Appl. Mech. 59, 519). 0 out of contact.
template <class T>
T bilodeau_pyramid_force(const T& reduced_modulus_Pa, const T& face_angle_rad, const T& depth_m) {
  using std::tan;
  if (depth_m <= T(0.0)) return T(0.0);
  return 0.7453 * reduced_modulus_Pa * tan(face_angle_rad) * depth_m * depth_m;
}

/// Sneddon's exact sphere: delta(a) = (a/2) ln((R + a)/(R - a)) (Sneddon 1965, eq. 6.13).
template <class T>
T sneddon_sphere_depth(const T& radius_m, const T& a_m) {
  using std::log;
  return 0.5 * a_m * log((radius_m + a_m) / (radius_m - a_m));
}

/// Sneddon's exact sphere at contact radius a: F = (E*/2)[(a^2 + R^2) ln((R + a)/(R - a))
/// - 2 a R] (Sneddon 1965, eq. 6.14 with E* = E/(1 - nu^2)); (4/3) E* a^3/R for a << R.
template <class T>
T sneddon_sphere_force_at_radius(const T& reduced_modulus_Pa, const T& radius_m, const T& a_m) {
  using std::log;
  return 0.5 * reduced_modulus_Pa *
         ((a_m * a_m + radius_m * radius_m) * log((radius_m + a_m) / (radius_m - a_m)) -
          2.0 * a_m * radius_m);
}

/// Contact radius of Sneddon's sphere at depth delta > 0 (0 < a < R; bisection in double).
inline double sneddon_sphere_contact_radius(double radius_m, double depth_m) {
  if (!(depth_m > 0.0)) return 0.0;
  return detail::bisect_increasing(
      [&](double a) { return sneddon_sphere_depth(radius_m, a) - depth_m; }, 0.0,
      radius_m * (1.0 - 1e-15));
}

/// Force of Sneddon's exact sphere at depth delta (0 out of contact).
template <class T>
T sneddon_sphere_force(const T& reduced_modulus_Pa, const T& radius_m, const T& depth_m) {
  using std::log;
  if (depth_m <= T(0.0)) return T(0.0);
  const double R = detail::scalar(radius_m);
  const double a0 = sneddon_sphere_contact_radius(R, detail::scalar(depth_m));
  const double slope = 0.5 * std::log((R + a0) / (R - a0)) + a0 * R / (R * R - a0 * a0);
  const T a = detail::lift_root(a0, sneddon_sphere_depth(radius_m, T(a0)) - depth_m, slope);
  return sneddon_sphere_force_at_radius(reduced_modulus_Pa, radius_m, a);
}

/// Briscoe's blunted cone: a spherical cap of radius R blending tangentially into a cone of
/// half-angle alpha at the radius b = R cos(alpha) (Briscoe, Sebastian & Adams 1994,
/// J. Phys. D 27, 1156; Rico et al. 2005, Phys. Rev. E 72, 021914, eqs. 6 and 7). For a <= b
/// the Hertz cap, delta = a^2/R; for a > b
///   delta = (a / tan alpha)(pi/2 - asin(b/a)) - (a/R)(sqrt(a^2 - b^2) - a).
template <class T>
T briscoe_blunted_cone_depth(const T& radius_m, const T& half_angle_rad, const T& a_m) {
  using std::asin;
  using std::cos;
  using std::sqrt;
  using std::tan;
  const T b = radius_m * cos(half_angle_rad);
  if (a_m <= b) return a_m * a_m / radius_m;
  return a_m / tan(half_angle_rad) * (0.5 * kPi - asin(b / a_m)) -
         a_m / radius_m * (sqrt(a_m * a_m - b * b) - a_m);
}

/// Briscoe's blunted cone at contact radius a: for a <= b Hertz, (4/3) E* a^3/R; for a > b
///   F = 2 E* [a delta - a^2/(2 tan alpha)(pi/2 - asin(b/a)) - a^3/(3R)
///             + sqrt(a^2 - b^2)(b/(2 tan alpha) + (a^2 - b^2)/(3R))]
/// (same sources); it tends to Sneddon's cone for a >> b and equals Hertz at a = b.
template <class T>
T briscoe_blunted_cone_force_at_radius(const T& reduced_modulus_Pa, const T& radius_m,
                                       const T& half_angle_rad, const T& a_m) {
  using std::asin;
  using std::cos;
  using std::sqrt;
  using std::tan;
  const T b = radius_m * cos(half_angle_rad);
  if (a_m <= b) return 4.0 / 3.0 * reduced_modulus_Pa * a_m * a_m * a_m / radius_m;
  const T t = tan(half_angle_rad);
  const T s = sqrt(a_m * a_m - b * b);
  const T depth = briscoe_blunted_cone_depth(radius_m, half_angle_rad, a_m);
  return 2.0 * reduced_modulus_Pa *
         (a_m * depth - a_m * a_m / (2.0 * t) * (0.5 * kPi - asin(b / a_m)) -
          a_m * a_m * a_m / (3.0 * radius_m) + s * (b / (2.0 * t) + s * s / (3.0 * radius_m)));
}

/// Force of Briscoe's blunted cone at depth delta (0 out of contact).
template <class T>
T briscoe_blunted_cone_force(const T& reduced_modulus_Pa, const T& radius_m,
                             const T& half_angle_rad, const T& depth_m) {
  if (depth_m <= T(0.0)) return T(0.0);
  const double R = detail::scalar(radius_m), al = detail::scalar(half_angle_rad);
  const double d = detail::scalar(depth_m);
  auto g = [&](double a) { return briscoe_blunted_cone_depth(R, al, a) - d; };
  double hi = std::sqrt(R * d) + d * std::tan(al) + R;
  while (g(hi) < 0.0) hi *= 2.0;
  const double a0 = detail::bisect_increasing(g, 0.0, hi);
  const double h = 1e-7 * a0;
  const double slope = (g(a0 + h) - g(a0 - h)) / (2.0 * h);
  const T a = detail::lift_root(
      a0, briscoe_blunted_cone_depth(radius_m, half_angle_rad, T(a0)) - depth_m, slope);
  return briscoe_blunted_cone_force_at_radius(reduced_modulus_Pa, radius_m, half_angle_rad, a);
}

/// JKR indentation depth at contact radius a: delta = a^2/R - sqrt(2 pi W a / E*)
/// (Johnson, Kendall & Roberts 1971; Johnson 1985 eq. 5.68 with K = 4E*/3:
/// (2/3) sqrt(6 pi W a / K) = sqrt(2 pi W a / E*)).
template <class T>
T jkr_depth(const T& reduced_modulus_Pa, const T& radius_m, const T& work_of_adhesion_J_per_m2,
            const T& a_m) {
  using std::sqrt;
  return a_m * a_m / radius_m -
         sqrt(2.0 * kPi * work_of_adhesion_J_per_m2 * a_m / reduced_modulus_Pa);
}

/// JKR load at contact radius a: F = K a^3/R - sqrt(6 pi W K a^3), K = 4E*/3 (JKR 1971,
/// eq. 13 solved for the load).
template <class T>
T jkr_force_at_radius(const T& reduced_modulus_Pa, const T& radius_m,
                      const T& work_of_adhesion_J_per_m2, const T& a_m) {
  using std::sqrt;
  const T K = contact_modulus_K(reduced_modulus_Pa);
  return K * a_m * a_m * a_m / radius_m -
         sqrt(6.0 * kPi * work_of_adhesion_J_per_m2 * K * a_m * a_m * a_m);
}

/// The contact radius at which the JKR depth is least (the end of the stable branch under
/// depth control): a_m^(3/2) = (R/4) sqrt(2 pi W / E*).
inline double jkr_min_depth_radius(double reduced_modulus_Pa, double radius_m, double work_J_per_m2) {
  return std::cbrt(std::pow(0.25 * radius_m * std::sqrt(2.0 * kPi * work_J_per_m2 / reduced_modulus_Pa), 2.0));
}

/// JKR force at depth delta on the stable branch (a above the depth minimum); a depth below
/// the least JKR depth gives the force at that minimum (the contact cannot stay there).
/// W = 0 is Hertz.
template <class T>
T jkr_force(const T& reduced_modulus_Pa, const T& radius_m, const T& work_of_adhesion_J_per_m2,
            const T& depth_m) {
  const double E = detail::scalar(reduced_modulus_Pa), R = detail::scalar(radius_m);
  const double W = detail::scalar(work_of_adhesion_J_per_m2), d = detail::scalar(depth_m);
  if (!(W > 0.0)) return forces::hertz_force(reduced_modulus_Pa, radius_m, depth_m);
  auto g = [&](double a) { return jkr_depth(E, R, W, a) - d; };
  const double am = jkr_min_depth_radius(E, R, W);
  if (g(am) >= 0.0) return jkr_force_at_radius(reduced_modulus_Pa, radius_m, work_of_adhesion_J_per_m2, T(am));
  double hi = 2.0 * am + std::sqrt(R * std::fabs(d));
  while (g(hi) < 0.0) hi *= 2.0;
  const double a0 = detail::bisect_increasing(g, am, hi);
  const double slope = 2.0 * a0 / R - 0.5 * std::sqrt(2.0 * kPi * W / (E * a0));
  const T a = detail::lift_root(
      a0, jkr_depth(reduced_modulus_Pa, radius_m, work_of_adhesion_J_per_m2, T(a0)) - depth_m, slope);
  return jkr_force_at_radius(reduced_modulus_Pa, radius_m, work_of_adhesion_J_per_m2, a);
}

namespace detail {
/// The end of the MD branch that is stable under depth control, in t = ln(m - 1): the first
/// minimum of delta_bar(t) from large contacts (t = -18) on, or a -> 0 (t = 40, the range of
/// md_pulloff_m_minus_1) when delta_bar decreases all the way. A scan by 0.25, then a golden
/// section. Kept for the last lambda per thread (a fit evaluates many depths at one lambda).
struct MdBranchEnd {
  double lambda = -1.0, t = 0.0, depth_bar = 0.0;
};
inline MdBranchEnd md_branch_end(double lambda) {
  thread_local MdBranchEnd last;
  if (last.lambda == lambda) return last;
  auto g = [lambda](double t) { return md_dimensionless_depth(std::exp(t), lambda); };
  constexpr double t_lo = -18.0, t_hi = 40.0, step = 0.25;
  MdBranchEnd end{lambda, t_hi, g(t_hi)};
  double g_prev = g(t_lo);
  for (double t = t_lo + step; t <= t_hi; t += step) {
    const double v = g(t);
    if (v > g_prev) {  // the least depth lies in (t - 2 step, t)
      double a = t - 2.0 * step, b = t;
      const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
      double x1 = b - gr * (b - a), x2 = a + gr * (b - a), f1 = g(x1), f2 = g(x2);
      for (int i = 0; i < 80 && b - a > 1e-12; ++i) {
        if (f1 < f2) {
          b = x2, x2 = x1, f2 = f1, x1 = b - gr * (b - a), f1 = g(x1);
        } else {
          a = x1, x1 = x2, f1 = f2, x2 = a + gr * (b - a), f2 = g(x2);
        }
      }
      end.t = 0.5 * (a + b);
      end.depth_bar = g(end.t);
      break;
    }
    g_prev = v;
  }
  last = end;
  return end;
}

/// The MD state t = ln(m - 1) at dimensionless depth delta_bar on that stable branch (where
/// delta_bar decreases in t): bisection on (-18, t_end). A depth below the branch's least
/// gives its end (the contact cannot stay there).
inline double md_branch_t(double lambda, double depth_bar) {
  const MdBranchEnd end = md_branch_end(lambda);
  if (depth_bar <= end.depth_bar) return end.t;
  double lo = -18.0, hi = end.t;
  if (md_dimensionless_depth(std::exp(lo), lambda) <= depth_bar) return lo;
  for (int i = 0; i < 64 && hi - lo > 1e-13; ++i) {
    const double mid = 0.5 * (lo + hi);
    (md_dimensionless_depth(std::exp(mid), lambda) > depth_bar ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace detail

/// Maugis-Dugdale force at indentation delta for E*, W and the Maugis parameter lambda
/// (Maugis 1992; Johnson & Greenwood 1997): delta_bar(m) and P_bar(m) above, solved for m
/// on the stable branch under depth control, F = pi W R P_bar. lambda -> 0 is DMT
/// (Hertz - 2 pi R W), lambda -> infinity JKR. The root is found in double; a ceres::Jet gets
/// the first derivative by one Newton step in T at that root (implicit function theorem),
/// with d/dt by central differences in t = ln(m - 1).
template <class T>
T md_force(const T& reduced_modulus_Pa, const T& radius_m, const T& work_of_adhesion_J_per_m2,
           const T& lambda, const T& depth_m) {
  using std::cbrt;
  if (!(detail::scalar(work_of_adhesion_J_per_m2) > 0.0) || !(detail::scalar(lambda) > 0.0))
    return forces::hertz_force(reduced_modulus_Pa, radius_m, depth_m);  // no adhesion
  const T K = contact_modulus_K(reduced_modulus_Pa);
  const T piW = kPi * work_of_adhesion_J_per_m2;
  const T depth_scale = cbrt(piW * piW * radius_m / (K * K));
  const T depth_bar = depth_m / depth_scale;
  const double l0 = detail::scalar(lambda);
  const double t0 = detail::md_branch_t(l0, detail::scalar(depth_bar));
  const double h = 1e-5;
  auto dd = [&](double t) { return md_dimensionless_depth(std::exp(t), l0); };
  auto pp = [&](double t) { return md_dimensionless_load(std::exp(t), l0); };
  const double ddt = (dd(t0 + h) - dd(t0 - h)) / (2.0 * h);
  const double dpt = (pp(t0 + h) - pp(t0 - h)) / (2.0 * h);
  const double mm1 = std::exp(t0);
  // On the branch (not clamped at its end): t moves with the target depth and lambda.
  const bool interior = std::fabs(md_dimensionless_depth(mm1, l0) - detail::scalar(depth_bar)) <=
                        1e-9 * (1.0 + std::fabs(detail::scalar(depth_bar)));
  T p_bar = md_dimensionless_load(mm1, lambda);
  if (interior && ddt != 0.0) {
    const T dt = -(md_dimensionless_depth(mm1, lambda) - depth_bar) / ddt;
    p_bar = p_bar + dpt * dt;
  }
  return piW * radius_m * p_bar;
}

/// JKR two-point method (Sun, Akhremitchev & Walker 2004, Langmuir 20, 5837): from the
/// adhesion (minimum) force F_ad = -(3/2) pi R W and the depth difference between the
/// zero-force and the minimum-force points, Delta = delta_0 - delta_ad, the closed-form JKR
/// relations give a0^2 = R Delta / c, c = (1 + 16^(1/3)) / (3 4^(2/3)), and
/// E* = 3 |F_ad| R / a0^3, W = 2 |F_ad| / (3 pi R).
struct JkrTwoPoint {
  double reduced_modulus_Pa = 0.0;
  double work_of_adhesion_J_per_m2 = 0.0;
};
inline JkrTwoPoint jkr_two_point(double adhesion_force_magnitude_N, double depth_difference_m,
                                 double radius_m) {
  if (!(adhesion_force_magnitude_N > 0.0) || !(depth_difference_m > 0.0) || !(radius_m > 0.0)) {
    throw InvalidArgument("JKR two-point method: need |F_ad| > 0, delta_0 - delta_ad > 0 and R > 0");
  }
  const double c = (1.0 + std::cbrt(16.0)) / (3.0 * std::cbrt(16.0));
  const double a0 = std::sqrt(radius_m * depth_difference_m / c);
  return {3.0 * adhesion_force_magnitude_N * radius_m / (a0 * a0 * a0),
          2.0 * adhesion_force_magnitude_N / (3.0 * kPi * radius_m)};
}

/// Dimitriadis finite-thickness correction of the Hertz sphere on a layer of thickness h:
/// F = F_Hertz [1 - (2 a0/pi) chi + (4 a0^2/pi^2) chi^2 - (8/pi^3)(a0^3 + (4 pi^2/15) b0)
/// chi^3 + (16 a0/pi^4)(a0^3 + (3 pi^2/5) b0) chi^4], chi = sqrt(R delta)/h, with
/// a0 = -(1.2876 - 1.4678 nu + 1.3442 nu^2)/(1 - nu), b0 = (0.6387 - 1.0277 nu + 1.5164
/// nu^2)/(1 - nu) for a layer bonded to its substrate and a0 = -0.347 (3 - 2 nu)/(1 - nu),
/// b0 = 0.056 (5 - 2 nu)/(1 - nu) for one that slides (Dimitriadis et al. 2002, Biophys.
/// J. 82, 2798, eqs. 11-14). nu = 0.5 bonded: 1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 +
/// 0.0975 chi^4. Valid for chi up to about 1.
template <class T>
T dimitriadis_factor(const T& radius_m, const T& depth_m, double thickness_m, double nu, bool bonded) {
  using std::sqrt;
  if (depth_m <= T(0.0)) return T(1.0);
  const double a0 = bonded ? -(1.2876 - 1.4678 * nu + 1.3442 * nu * nu) / (1.0 - nu)
                           : -0.347 * (3.0 - 2.0 * nu) / (1.0 - nu);
  const double b0 = bonded ? (0.6387 - 1.0277 * nu + 1.5164 * nu * nu) / (1.0 - nu)
                           : 0.056 * (5.0 - 2.0 * nu) / (1.0 - nu);
  const double p = kPi;
  const T chi = sqrt(radius_m * depth_m) / thickness_m;
  return 1.0 - 2.0 * a0 / p * chi + 4.0 * a0 * a0 / (p * p) * chi * chi -
         8.0 / (p * p * p) * (a0 * a0 * a0 + 4.0 * p * p / 15.0 * b0) * chi * chi * chi +
         16.0 * a0 / (p * p * p * p) * (a0 * a0 * a0 + 3.0 * p * p / 5.0 * b0) * chi * chi * chi * chi;
}

}  // namespace afm::contact
