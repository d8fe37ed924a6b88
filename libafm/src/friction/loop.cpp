// Lateral friction loops (trace / retrace) and the wedge calibration.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "friction/table_io.hpp"
#include "io/text.hpp"

namespace afm::friction {

namespace {
using io::detail::LineCursor;
using io::detail::number_cell;
using io::detail::parse_double;
using io::detail::split_cells;
using io::detail::starts_with;
using io::detail::trim;
}  // namespace

LineScan parse_line_scan(std::string_view text, const std::string& file) {
  io::detail::require_text(text, file, "friction line-scan reader");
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
            throw ParseError(file, where, "column '" + name + "': unit is a " + u.dimension.name() +
                                              " unit; expected " + allowed[0].name() +
                                              (n_allowed > 1 ? " or " + allowed[1].name() : std::string()));
          };
          const units::Dimension len[] = {units::dim::length};
          const units::Dimension sig[] = {units::dim::voltage, units::dim::force};
          if (starts_with(name, "position_") && width == 3 && c == 0) {
            fp = unit_of("position_", len, 1).factor;
          } else if (starts_with(name, "trace_") || starts_with(name, "retrace_")) {
            const bool tr = starts_with(name, "trace_");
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
      throw ParseError(file, where, fmt::format("friction line-scan reader: expected {} cells, found {}",
                                                width, cells.size()));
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
  return parse_line_scan(detail::load_text(path.string(), "friction line-scan reader"), path.string());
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
  double vw = 0.0, vo = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    const double w = 0.5 * (scan.trace[i] - scan.retrace[i]) - r.half_width;
    const double d = 0.5 * (scan.trace[i] + scan.retrace[i]) - r.offset;
    vw += w * w;
    vo += d * d;
  }
  r.half_width_sd = std::sqrt(vw / (m - 1.0));
  r.offset_sd = std::sqrt(vo / (m - 1.0));
  r.points_used = e - b;
  r.unit = scan.unit;
  if (scan.unit == "N") {
    r.friction_N = r.half_width;
    r.offset_N = r.offset;
  } else if (o.calibration_N_per_V) {
    r.friction_N = r.half_width * *o.calibration_N_per_V;
    r.offset_N = r.offset * *o.calibration_N_per_V;
  }
  return r;
}

WedgeResult wedge_calibration(const WedgeInput& in) {
  const double th = in.facet_angle_rad;
  if (!(th > 0.0 && th < 0.5 * 3.14159265358979323846)) {
    throw InvalidArgument(fmt::format("friction wedge: facet angle {:g} deg; expected 0 < theta < 90 deg",
                                      th / units::deg));
  }
  if (!(in.load_N > 0.0)) throw InvalidArgument("friction wedge: the applied load must be > 0");
  if (!(in.adhesion_N >= 0.0)) throw InvalidArgument("friction wedge: the adhesion force must be >= 0");
  if (in.flat.unit != "V" || in.slope.unit != "V") {
    throw InvalidArgument("friction wedge: the loops must be raw signals in volts");
  }
  const double W = in.slope.half_width;
  if (!(W > 0.0)) {
    throw InvalidArgument("friction wedge: the loop half-width on the facet must be > 0 (trace above retrace)");
  }
  // Offset on the slope with the flat's offset removed (Varenberg et al. 2003, sec. II).
  const double D = in.slope.offset - in.flat.offset;
  const double s = std::sin(th), c = std::cos(th), L = in.load_N, A = in.adhesion_N;
  // Force balance on the facet (Ogletree et al. 1996): with T_u, T_d the lateral forces
  // going up and down the slope, W = (T_u - T_d)/2 = mu (L + A c) / (c^2 - mu^2 s^2),
  // Delta = (T_u + T_d)/2 = (L s c + mu^2 s (L c + A)) / (c^2 - mu^2 s^2). Their ratio gives
  // Varenberg's quadratic: s (L c + A) mu^2 - (Delta/W) (L + A c) mu + L s c = 0.
  const double qa = s * (L * c + A), qb = -(D / W) * (L + A * c), qc = L * s * c;
  const double disc = qb * qb - 4.0 * qa * qc;
  WedgeResult r;
  if (disc < 0.0) {
    throw InvalidArgument(fmt::format(
        "friction wedge: no real friction coefficient (Delta/W = {:.4g} too small for the facet angle); "
        "check the facet angle and that the offset difference is slope minus flat", D / W));
  }
  const double sq = std::sqrt(disc);
  const double q = -0.5 * (qb + (qb < 0 ? -sq : sq));
  double r1 = q / qa, r2 = qc / q;
  if (r1 > r2) std::swap(r1, r2);
  r.roots = {r1, r2};
  // Physical root: mu > 0 and mu tan(theta) < 1 (the tip can still slide up the facet).
  std::vector<double> ok;
  for (double m : r.roots)
    if (m > 0.0 && m * s / c < 1.0) ok.push_back(m);
  if (ok.empty()) {
    throw InvalidArgument(fmt::format("friction wedge: neither root ({:.4g}, {:.4g}) is a physical friction "
                                      "coefficient (0 < mu < 1/tan(theta))", r1, r2));
  }
  r.mu = ok.front();
  if (ok.size() == 2) r.note = "both roots are physical; the smaller is taken";
  const double W_force = r.mu * (L + A * c) / (c * c - r.mu * r.mu * s * s);
  r.calibration_N_per_V = W_force / W;
  r.mu_flat = r.calibration_N_per_V * in.flat.half_width / (L + A);
  return r;
}

}  // namespace afm::friction
