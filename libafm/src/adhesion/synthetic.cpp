// Synthetic adhesion curves with a known pull-off (tests, benchmarks, data generator).
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"

namespace afm::adhesion {

void SyntheticCurveSpec::validate() const {
  auto fail = [](const std::string& s) { throw InvalidArgument("SyntheticCurveSpec::" + s); };
  if (points_per_segment < 20 || points_per_segment > 10'000'000)
    fail(fmt::format("points_per_segment = {}. Violated constraint: 20 <= points <= 1e7",
                     points_per_segment));
  if (!(spring_constant_N_per_m > 0.0))
    fail(fmt::format("spring_constant_N_per_m = {}. Violated constraint: > 0", spring_constant_N_per_m));
  if (!(pulloff_deflection_m >= 0.0))
    fail(fmt::format("pulloff_deflection_m = {}. Violated constraint: >= 0", pulloff_deflection_m));
  if (!(snap_in_deflection_m >= 0.0))
    fail(fmt::format("snap_in_deflection_m = {}. Violated constraint: >= 0", snap_in_deflection_m));
  if (!(contact_slope > 0.0 && contact_slope <= 10.0))
    fail(fmt::format("contact_slope = {}. Violated constraint: 0 < contact_slope <= 10", contact_slope));
  if (!(trigger_deflection_m > 0.0))
    fail(fmt::format("trigger_deflection_m = {}. Violated constraint: > 0", trigger_deflection_m));
  if (!(baseline_length_m > 0.0))
    fail(fmt::format("baseline_length_m = {}. Violated constraint: > 0", baseline_length_m));
  if (!(noise_m >= 0.0)) fail(fmt::format("noise_m = {}. Violated constraint: >= 0", noise_m));
  if (!std::isfinite(offset_m) || !std::isfinite(retract_offset_m) || !std::isfinite(tilt) ||
      !std::isfinite(z_start_m))
    fail("offset_m, retract_offset_m, tilt, z_start_m must be finite");
}

namespace {

// Layout of the z grid: n points from z0 to z_turn with one grid point exactly on the
// snap-off position z_off (so the recorded minimum is the pull-off deflection).
struct Layout {
  double z0, dz, z_off, z_c, z_turn;
};

Layout layout(const SyntheticCurveSpec& s) {
  const double L = s.baseline_length_m;
  const double D = (s.pulloff_deflection_m + s.trigger_deflection_m) / s.contact_slope;
  const std::size_t n = s.points_per_segment;
  auto m = static_cast<std::size_t>(std::llround(static_cast<double>(n - 1) * L / (L + D)));
  m = std::min(std::max<std::size_t>(m, 1), n - 2);
  Layout g;
  g.dz = D / static_cast<double>(n - 1 - m);
  g.z0 = s.z_start_m;
  g.z_off = g.z0 + static_cast<double>(m) * g.dz;
  g.z_c = g.z_off + s.pulloff_deflection_m / s.contact_slope;
  g.z_turn = g.z0 + static_cast<double>(n - 1) * g.dz;
  return g;
}

// Standard normal deviates by Box-Muller on mt19937_64 (both fully specified by the
// standard, unlike std::normal_distribution), so a seed gives the same curve everywhere.
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : eng_(seed) {}
  double operator()() {
    if (has_) {
      has_ = false;
      return spare_;
    }
    double u1;
    do {
      u1 = uniform();
    } while (u1 <= 0.0);
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    constexpr double kTwoPi = 6.283185307179586476925;
    spare_ = r * std::sin(kTwoPi * u2);
    has_ = true;
    return r * std::cos(kTwoPi * u2);
  }

 private:
  double uniform() { return static_cast<double>(eng_() >> 11) * 0x1.0p-53; }
  std::mt19937_64 eng_;
  double spare_ = 0.0;
  bool has_ = false;
};

}  // namespace

double synthetic_contact_z(const SyntheticCurveSpec& spec) {
  spec.validate();
  return layout(spec).z_c;
}

ForceCurve synthetic_curve(const SyntheticCurveSpec& s, std::uint64_t seed) {
  s.validate();
  const Layout g = layout(s);
  Normal normal(seed);
  const std::size_t n = s.points_per_segment;
  ForceCurve c;
  c.meta.spring_constant_N_per_m = s.spring_constant_N_per_m;
  c.meta.format = "synthetic";
  const double slope = s.contact_slope;
  // Approach: a short attractive tail (sphere-plane van der Waals shape, ~1/(h0 + x)^2)
  // up to the jump, then the contact line from -snap_in.
  const double z_in = g.z_c - s.snap_in_deflection_m / slope;
  const double tail_amp = 0.2 * s.snap_in_deflection_m, h0 = 3e-9;
  if (s.approach) {
    Segment a;
    a.kind = SegmentKind::approach;
    a.label = "extend";
    a.deflection_unit = DeflectionUnit::metre;
    a.z_m.resize(n);
    a.deflection.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double z = g.z0 + static_cast<double>(i) * g.dz;
      double d;
      if (z >= z_in) {
        d = slope * (z - g.z_c);
      } else {
        const double x = z_in - z;
        d = -tail_amp * (h0 / (h0 + x)) * (h0 / (h0 + x));
      }
      a.z_m[i] = z;
      a.deflection[i] = d + s.offset_m + s.tilt * z + s.noise_m * normal();
    }
    c.segments.push_back(std::move(a));
  }
  if (s.retract) {
    Segment r;
    r.kind = SegmentKind::retract;
    r.label = "retract";
    r.deflection_unit = DeflectionUnit::metre;
    r.z_m.resize(n);
    r.deflection.resize(n);
    // Same grid, reversed; index m_off is exactly z_off.
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t i = n - 1 - j;
      const double z = g.z0 + static_cast<double>(i) * g.dz;
      const bool in_contact = z >= g.z_off - 1e-6 * g.dz;
      const double d = in_contact ? slope * (z - g.z_c) : 0.0;
      r.z_m[j] = z;
      r.deflection[j] =
          d + s.offset_m + s.retract_offset_m + s.tilt * z + s.noise_m * normal();
    }
    c.segments.push_back(std::move(r));
  }
  return c;
}

}  // namespace afm::adhesion
