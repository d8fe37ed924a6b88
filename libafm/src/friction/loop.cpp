// Lateral friction loops (trace / retrace) and the wedge calibration, with their
// uncertainties: the mean over a scan line with its autocorrelation considered, the mean
// over lines, and the first-order (GUM) propagation of the loops' standard errors and the
// facet angle to the wedge calibration, with exact derivatives (ceres::Jet).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <ceres/jet.h>
#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/uncertainty.hpp"
#include "afm/units.hpp"
#include "friction/stats.hpp"
#include "friction/table_io.hpp"
#include "core/text.hpp"

namespace afm::friction {

namespace {
using text::LineCursor;
using text::number_cell;
using text::parse_double;
using text::split_cells;
using text::trim;
}  // namespace

LineScan parse_line_scan(std::string_view text, const std::string& file) {
  text::require_text(text, file, "friction line-scan reader");
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    throw ParseError(file, {}, "friction line-scan reader: empty file (expected [position,] trace, retrace columns)");
  }
  LineScan s;
  s.source = file;
  LineCursor cur(text);
  std::string_view line;
  std::vector<std::string_view> cells;
  char delim = ',';
  std::size_t width = 0;
  std::size_t ip = static_cast<std::size_t>(-1), it = 0, ir = 1;
  double fp = 1.0, fs = 1.0;
  bool layout = false;
  std::vector<std::string> names{"trace", "retrace"};
  while (cur.next(line)) {
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    FileLocation where;
    where.line = cur.line_number();
    if (!layout) {
      delim = detail::detect_delimiter(t);
      split_cells(t, delim, cells);
      width = cells.size();
      double dummy = 0.0;
      const bool header = !parse_double(cells[0], dummy);
      if (width != 2 && width != 3) {
        throw ParseError(file, where,
                         fmt::format("friction line-scan reader: expected 2 columns (trace, retrace) or 3 "
                                     "(position, trace, retrace), found {}", width));
      }
      layout = true;
      if (width == 3) ip = 0, it = 1, ir = 2;
      if (header) {
        std::string sig_unit;
        for (std::size_t c = 0; c < width; ++c) {
          where.column = c + 1;
          const std::string name(cells[c]);
          auto unit_of = [&](std::string_view prefix, const units::Dimension* allowed, std::size_t n_allowed) {
            units::Unit u;
            try {
              u = units::parse_unit(std::string_view(name).substr(prefix.size()));
            } catch (const InvalidArgument& e) {
              throw ParseError(file, where, "column '" + name + "': " + e.what());
            }
            for (std::size_t a = 0; a < n_allowed; ++a)
              if (u.dimension == allowed[a]) return u;
            throw ParseError(file, where, "column '" + name + "': unit is " + u.dimension.a_name() +
                                              " unit; expected " + allowed[0].name() +
                                              (n_allowed > 1 ? " or " + allowed[1].name() : std::string()));
          };
          const units::Dimension len[] = {units::dim::length};
          const units::Dimension sig[] = {units::dim::voltage, units::dim::force};
          if (name.starts_with("position_") && width == 3 && c == 0) {
            fp = unit_of("position_", len, 1).factor;
          } else if (name.starts_with("trace_") || name.starts_with("retrace_")) {
            const bool tr = name.starts_with("trace_");
            const auto u = unit_of(tr ? "trace_" : "retrace_", sig, 2);
            const std::string ut = u.dimension == units::dim::voltage ? "V" : "N";
            if (!sig_unit.empty() && sig_unit != ut) {
              throw ParseError(file, where, "trace and retrace must have the same kind of unit (V or N)");
            }
            sig_unit = ut;
            fs = u.factor;
            (tr ? it : ir) = c;
            names[tr ? 0 : 1] = name;
          } else {
            throw ParseError(file, where,
                             "friction line-scan reader: unknown column '" + name +
                                 "' (expected [position_<unit>,] trace_<unit>, retrace_<unit>)");
          }
        }
        if (it == ir) throw ParseError(file, where, "friction line-scan reader: need both trace_ and retrace_ columns");
        s.unit = sig_unit;
        continue;
      }
    }
    split_cells(t, delim, cells);
    if (cells.size() != width) {
      throw text::cell_count_error(file, where, "friction line-scan reader", width, "cells", cells.size(),
                                         cur.at_end());
    }
    const std::size_t ln = cur.line_number();
    s.position_m.push_back(ip == static_cast<std::size_t>(-1)
                               ? static_cast<double>(s.trace.size())
                               : number_cell(cells[ip], file, ln, ip + 1, "position") * fp);
    s.trace.push_back(number_cell(cells[it], file, ln, it + 1, names[0]) * fs);
    s.retrace.push_back(number_cell(cells[ir], file, ln, ir + 1, names[1]) * fs);
  }
  if (s.trace.size() < 3) {
    throw ParseError(file, {}, fmt::format("friction line-scan reader: need at least 3 points, found {}",
                                           s.trace.size()));
  }
  return s;
}

LineScan read_line_scan(const std::filesystem::path& path) {
  return parse_line_scan(text::load_text(path.string(), "friction line-scan reader"), path.string());
}

void LoopOptions::validate() const {
  if (!(edge_fraction >= 0.0 && edge_fraction < 0.5)) {
    throw InvalidArgument(fmt::format(
        "LoopOptions::edge_fraction = {:g}. Violated constraint: 0 <= edge_fraction < 0.5", edge_fraction));
  }
  if (calibration_N_per_V && !(*calibration_N_per_V > 0.0)) {
    throw InvalidArgument(fmt::format("--calibration = {:g} N/V. Violated constraint: calibration > 0",
                                      *calibration_N_per_V));
  }
  if (!(calibration_u95_N_per_V >= 0.0) || !std::isfinite(calibration_u95_N_per_V)) {
    throw InvalidArgument(fmt::format(
        "--calibration-u95 = {:g} N/V. Violated constraint: 0 <= calibration u95 < infinity",
        calibration_u95_N_per_V));
  }
}

CorrelatedMean correlated_mean(const std::vector<double>& v) {
  const std::size_t n = v.size();
  if (n < 2) throw InvalidArgument(fmt::format("mean of a scan line: need at least 2 points, found {}", n));
  const double dn = static_cast<double>(n);
  CorrelatedMean r;
  for (double x : v) r.mean += x;
  r.mean /= dn;
  double c0 = 0.0;
  for (double x : v) c0 += (x - r.mean) * (x - r.mean);
  r.sd = std::sqrt(c0 / (dn - 1.0));
  c0 /= dn;
  // Autocovariance at lag k (divisor n: the positive-definite estimator).
  auto acf = [&](std::size_t k) {
    double c = 0.0;
    for (std::size_t i = 0; i + k < n; ++i) c += (v[i] - r.mean) * (v[i + k] - r.mean);
    return c / dn / c0;
  };
  // tau = 1 + 2 sum_k rho_k = -1 + 2 sum_m (rho_2m + rho_2m+1), over the initial positive
  // sequence of the pair sums (Geyer 1992).
  double tau = 1.0;
  if (c0 > 0.0) {
    tau = -1.0;
    for (std::size_t m = 0; 2 * m + 1 < n; ++m) {
      const double g = (m == 0 ? 1.0 : acf(2 * m)) + acf(2 * m + 1);
      if (!(g > 0.0)) break;
      tau += 2.0 * g;
    }
  }
  // Capped at n (a negative correlation would claim more points than there are) and
  // floored at 2 (one degree of freedom).
  r.effective_points = std::clamp(dn / std::max(tau, 1e-300), std::min(2.0, dn), dn);
  r.standard_error = r.sd / std::sqrt(r.effective_points);
  r.dof = r.effective_points - 1.0;
  r.u95 = detail::t_quantile(0.95, r.dof) * r.standard_error;
  return r;
}

LoopResult analyze_loop(const LineScan& scan, const LoopOptions& o) {
  o.validate();
  const std::size_t n = scan.trace.size();
  if (n != scan.retrace.size() || n < 3) {
    throw InvalidArgument(fmt::format("friction loop: trace ({}) and retrace ({}) need the same length >= 3",
                                      n, scan.retrace.size()));
  }
  const auto cut = static_cast<std::size_t>(std::floor(o.edge_fraction * static_cast<double>(n)));
  const std::size_t b = cut, e = n - cut;
  if (e - b < 2) throw InvalidArgument("friction loop: edge_fraction leaves fewer than 2 points");
  // Half the loop width is the friction, the loop centre the offset (e.g. Carpick & Salmeron
  // 1997, Chem. Rev. 97, 1163): W = (T - R)/2, Delta = (T + R)/2 at each position.
  double sw = 0.0, so = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    sw += 0.5 * (scan.trace[i] - scan.retrace[i]);
    so += 0.5 * (scan.trace[i] + scan.retrace[i]);
  }
  const double m = static_cast<double>(e - b);
  LoopResult r;
  r.half_width = sw / m;
  r.offset = so / m;
  double vw = 0.0, vo = 0.0, cwo = 0.0;
  std::vector<double> wv, dv;
  wv.reserve(e - b);
  dv.reserve(e - b);
  for (std::size_t i = b; i < e; ++i) {
    const double wi = 0.5 * (scan.trace[i] - scan.retrace[i]), di = 0.5 * (scan.trace[i] + scan.retrace[i]);
    if (!std::isfinite(wi) || !std::isfinite(di)) {
      throw InvalidArgument(fmt::format("friction loop: {}: trace or retrace is not finite at point {}",
                                        scan.source.empty() ? "line scan" : scan.source, i + 1));
    }
    wv.push_back(wi);
    dv.push_back(di);
    const double w = wi - r.half_width, d = di - r.offset;
    vw += w * w;
    vo += d * d;
    cwo += w * d;
  }
  r.half_width_sd = std::sqrt(vw / (m - 1.0));
  r.offset_sd = std::sqrt(vo / (m - 1.0));
  r.half_width_offset_correlation = vw > 0.0 && vo > 0.0 ? std::clamp(cwo / std::sqrt(vw * vo), -1.0, 1.0) : 0.0;
  const CorrelatedMean cw = correlated_mean(wv), cd = correlated_mean(dv);
  r.half_width_se = cw.standard_error;
  r.half_width_u95 = cw.u95;
  r.half_width_dof = cw.dof;
  r.half_width_effective_points = cw.effective_points;
  r.offset_se = cd.standard_error;
  r.offset_u95 = cd.u95;
  r.offset_dof = cd.dof;
  r.offset_effective_points = cd.effective_points;
  r.points_used = e - b;
  r.unit = scan.unit;
  if (scan.unit == "N") {
    r.friction_N = r.half_width;
    r.offset_N = r.offset;
    r.friction_u95_N = r.half_width_u95;
    r.offset_u95_N = r.offset_u95;
  } else if (o.calibration_N_per_V) {
    const double a = *o.calibration_N_per_V, ua = o.calibration_u95_N_per_V / uncertainty::kCoverageFactor95;
    r.friction_N = r.half_width * a;
    r.offset_N = r.offset * a;
    // F = alpha X: u_F^2 = (alpha u_X)^2 + (X u_alpha)^2, nu_eff by Welch-Satterthwaite with
    // the stated (95 %, normal) alpha taken as infinitely many degrees of freedom.
    auto product_u95 = [&](double x, double se, double dof) {
      const double c1 = a * se, c2 = x * ua;
      const double uc = std::hypot(c1, c2);
      if (!(uc > 0.0)) return 0.0;
      const double nu = c1 > 0.0 ? std::pow(uc, 4) / (std::pow(c1, 4) / dof)
                                 : std::numeric_limits<double>::infinity();
      return detail::t_quantile(0.95, nu) * uc;
    };
    r.friction_u95_N = product_u95(r.half_width, r.half_width_se, r.half_width_dof);
    r.offset_u95_N = product_u95(r.offset, r.offset_se, r.offset_dof);
  }
  return r;
}

LinesSummary summarize_lines(const std::vector<LoopResult>& lines) {
  if (lines.size() < 2) {
    throw InvalidArgument(fmt::format("friction loop: a mean over lines needs at least 2 lines, found {}",
                                      lines.size()));
  }
  LinesSummary s;
  s.lines = lines.size();
  s.unit = lines.front().unit;
  std::vector<double> w, d, f;
  for (const auto& l : lines) {
    if (l.unit != s.unit) {
      throw InvalidArgument("friction loop: the lines mix units (" + s.unit + " and " + l.unit +
                            "); give all in V or all in N");
    }
    w.push_back(l.half_width);
    d.push_back(l.offset);
    if (l.friction_N) f.push_back(*l.friction_N);
  }
  const double m = static_cast<double>(lines.size()), t = detail::t_quantile(0.95, m - 1.0);
  auto mean_sd = [&](const std::vector<double>& v, double& mean, double& sd) {
    mean = 0.0;
    for (double x : v) mean += x;
    mean /= m;
    double ss = 0.0;
    for (double x : v) ss += (x - mean) * (x - mean);
    sd = std::sqrt(ss / (m - 1.0));
    return t * sd / std::sqrt(m);
  };
  s.half_width_u95 = mean_sd(w, s.half_width, s.half_width_sd);
  s.offset_u95 = mean_sd(d, s.offset, s.offset_sd);
  if (f.size() == lines.size()) {
    double mean = 0.0, sd = 0.0;
    const double u = mean_sd(f, mean, sd);
    s.friction_N = mean;
    s.friction_u95_N = u;
  }
  return s;
}

namespace {

using contact::detail::scalar;

/// mu on the facet, alpha and mu on the flat from the loops (Ogletree et al. 1996; Varenberg
/// et al. 2003), in T (double or ceres::Jet) for the exact first derivatives. The physical
/// root is chosen on the values. `roots` receives both roots' values.
template <class T>
std::array<T, 3> wedge_solve(const T& Ws, const T& Ds, const T& Df, const T& Wf, const T& th, const T& L,
                             const T& A, std::vector<double>& roots, std::string& note) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  // Offset on the slope with the flat's offset removed (Varenberg et al. 2003, sec. II).
  const T D = Ds - Df;
  const T s = sin(th), c = cos(th);
  // Force balance on the facet (Ogletree et al. 1996): with T_u, T_d the lateral forces
  // going up and down the slope, W = (T_u - T_d)/2 = mu (L + A c) / (c^2 - mu^2 s^2),
  // Delta = (T_u + T_d)/2 = (L s c + mu^2 s (L c + A)) / (c^2 - mu^2 s^2). Their ratio gives
  // Varenberg's quadratic: s (L c + A) mu^2 - (Delta/W) (L + A c) mu + L s c = 0.
  const T qa = s * (L * c + A), qb = -(D / Ws) * (L + A * c), qc = L * s * c;
  const T disc = qb * qb - 4.0 * qa * qc;
  if (scalar(disc) < 0.0) {
    throw InvalidArgument(fmt::format(
        "friction wedge: no real friction coefficient (Delta/W = {:.4g} too small for the facet angle); "
        "check the facet angle and that the offset difference is slope minus flat", scalar(D / Ws)));
  }
  const T sq = sqrt(disc);
  const T q = -0.5 * (qb + (scalar(qb) < 0 ? -sq : sq));
  T r1 = q / qa, r2 = qc / q;
  if (scalar(r1) > scalar(r2)) std::swap(r1, r2);
  roots = {scalar(r1), scalar(r2)};
  // Physical root: mu > 0 and mu tan(theta) < 1 (the tip can still slide up the facet).
  auto physical = [&](const T& m) { return scalar(m) > 0.0 && scalar(m) * scalar(s) / scalar(c) < 1.0; };
  const bool ok1 = physical(r1), ok2 = physical(r2);
  if (!ok1 && !ok2) {
    throw InvalidArgument(fmt::format("friction wedge: neither root ({:.4g}, {:.4g}) is a physical friction "
                                      "coefficient (0 < mu < 1/tan(theta))", roots[0], roots[1]));
  }
  const T mu = ok1 ? r1 : r2;
  note = ok1 && ok2 ? "both roots are physical; the smaller is taken" : "";
  const T W_force = mu * (L + A * c) / (c * c - mu * mu * s * s);
  const T alpha = W_force / Ws;
  return {mu, alpha, alpha * Wf / (L + A)};
}

}  // namespace

WedgeResult wedge_calibration(const WedgeInput& in) {
  const double th = in.facet_angle_rad;
  if (!(th > 0.0 && th < 0.5 * 3.14159265358979323846)) {
    throw InvalidArgument(fmt::format("friction wedge: facet angle {:g} deg; expected 0 < theta < 90 deg",
                                      th / units::deg));
  }
  if (!(in.load_N > 0.0)) throw InvalidArgument("friction wedge: the applied load must be > 0");
  if (!(in.adhesion_N >= 0.0)) throw InvalidArgument("friction wedge: the adhesion force must be >= 0");
  for (double u : {in.facet_angle_u95_rad, in.load_u95_N, in.adhesion_u95_N}) {
    if (!(u >= 0.0) || !std::isfinite(u)) {
      throw InvalidArgument("friction wedge: the u95 of the angle, the load and the adhesion must be >= 0");
    }
  }
  if (in.flat.unit != "V" || in.slope.unit != "V") {
    throw InvalidArgument("friction wedge: the loops must be raw signals in volts");
  }
  if (!(in.slope.half_width > 0.0)) {
    throw InvalidArgument("friction wedge: the loop half-width on the facet must be > 0 (trace above retrace)");
  }
  WedgeResult r;
  // Inputs in the order of the Jet's derivative slots.
  constexpr int kN = 7;
  using J = ceres::Jet<double, kN>;
  const double x[kN] = {in.slope.half_width, in.slope.offset, in.flat.offset, in.flat.half_width,
                        th, in.load_N, in.adhesion_N};
  J xj[kN];
  for (int i = 0; i < kN; ++i) xj[i] = J(x[i], i);
  const auto out = wedge_solve(xj[0], xj[1], xj[2], xj[3], xj[4], xj[5], xj[6], r.roots, r.note);
  r.mu = out[0].a;
  r.calibration_N_per_V = out[1].a;
  r.mu_flat = out[2].a;

  // Standard uncertainties and degrees of freedom of the inputs: the loops' standard errors
  // (autocorrelation considered, finite dof), the stated 95 % half-widths / 1.96 (infinite).
  const double inf = std::numeric_limits<double>::infinity();
  const double k95 = uncertainty::kCoverageFactor95;
  const std::vector<uncertainty::Input> inputs = {
      {"W_slope", x[0], in.slope.half_width_se, "V"},
      {"Delta_slope", x[1], in.slope.offset_se, "V"},
      {"Delta_flat", x[2], in.flat.offset_se, "V"},
      {"W_flat", x[3], in.flat.half_width_se, "V"},
      {"theta", x[4], in.facet_angle_u95_rad / k95, "rad"},
      {"L", x[5], in.load_u95_N / k95, "N"},
      {"A", x[6], in.adhesion_u95_N / k95, "N"}};
  const double dof[kN] = {in.slope.half_width_dof, in.slope.offset_dof, in.flat.offset_dof,
                          in.flat.half_width_dof, inf, inf, inf};
  const auto corr = uncertainty::correlation_matrix(
      inputs, {{"W_slope", "Delta_slope", in.slope.half_width_offset_correlation},
               {"W_flat", "Delta_flat", in.flat.half_width_offset_correlation}});
  auto propagate = [&](const J& y) {
    std::array<double, kN> g{};
    double ws = 0.0;  // Welch-Satterthwaite denominator, sum (c_i u_i)^4 / nu_i
    for (int i = 0; i < kN; ++i) {
      g[static_cast<std::size_t>(i)] = y.v[i];
      const double cu = y.v[i] * inputs[static_cast<std::size_t>(i)].standard_uncertainty;
      if (cu != 0.0 && std::isfinite(dof[i])) ws += std::pow(cu, 4) / std::max(dof[i], 1.0);
    }
    const auto gum0 = uncertainty::propagate_gum(y.a, g, inputs, corr, 1.0);
    WedgeUncertainty u;
    u.standard_uncertainty = gum0.standard_uncertainty;
    u.effective_dof = ws > 0.0 ? std::pow(u.standard_uncertainty, 4) / ws : inf;
    u.coverage_factor = detail::t_quantile(0.95, u.effective_dof);
    u.u95 = u.coverage_factor * u.standard_uncertainty;
    for (const auto& b : gum0.budget) {
      const auto i = static_cast<std::size_t>(&b - gum0.budget.data());
      u.budget.push_back({b.input, b.sensitivity, inputs[i].standard_uncertainty, b.share});
    }
    return u;
  };
  r.mu_u = propagate(out[0]);
  r.calibration_u = propagate(out[1]);
  r.mu_flat_u = propagate(out[2]);
  return r;
}

}  // namespace afm::friction
