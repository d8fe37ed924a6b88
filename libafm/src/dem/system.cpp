// The DEM solver (afm/dem.hpp): contact slots resolved to flat numbers once, a Verlet
// neighbour list built from a cell list, velocity-Verlet integration.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"

namespace afm::dem {

namespace {

template <class... Ts>
struct overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
overloaded(Ts...) -> overloaded<Ts...>;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Below this many particles build() pairs them by brute force instead of a cell list.
constexpr std::size_t kBruteForceBelow = 32;
// A system with at most this many interacting pairs (particle-particle and particle-wall
// type pairs with a model) lists all of them, near or far: a far pair costs one geometry
// evaluation per step and adds an exact zero, and the list never goes stale, so the steps
// need not track displacements against the skin (the AFM scenarios: 3 or 2 contacts).
constexpr std::size_t kCompleteListMaxPairs = 16;

struct Resolved {
  bool active = false;
  bool hertz = false;
  double kn = 0, restitution = 1, e_star = 0;
  bool tangential = false;
  double kt = 0, mu = 0, eta_t = 0;
  bool cohesion = false;
  double A = 0, d_in = 0, d_out = 0, asperity = 0, rfrac = 1;
  std::vector<PairForce> extras;
  double range = 0;
};

struct Contact {
  std::uint32_t i = 0, j = 0;  // j: particle or wall index
  const Resolved* model = nullptr;
  double eta_n = 0;            // linear model: from restitution and m_eff
  double m_eff = 0;
  // Per-contact constants, evaluated once per neighbour-list build with the kernels:
  double R_red = 0;            // reduced radius (Derjaguin), R for a wall
  double gap_offset = 0;       // particle pairs: R_i + R_j, so D = |x_j - x_i| - gap_offset
  double R_vdw = 0;            // radius in the vdW law (R_eq or R, times the radius fraction)
  double F_plateau = 0;        // vdW force for D <= D_in (constant there)
  bool simple = false;         // linear normal (+ vdW) only: the lean loop of simple_forces()
  Vec3 xi;                     // tangential spring history
};

double extras_force(const std::vector<PairForce>& extras, double R, double D, double closing_speed) {
  double F = 0;
  for (const auto& e : extras) {
    std::visit(overloaded{
                   [&](const DoubleLayerForce& d) {
                     const double range = d.range_m > 0 ? d.range_m : 10.0 * d.debye_length_m;
                     if (D >= range) return;
                     const double De = std::max(D, forces::kDefaultCutoff_m);
                     F += d.constant_charge
                              ? forces::double_layer_constant_charge_force(R, De, d.debye_length_m, d.potential_i_V,
                                                                           d.potential_j_V, d.relative_permittivity)
                              : forces::double_layer_constant_potential_force(R, De, d.debye_length_m, d.potential_i_V,
                                                                              d.potential_j_V, d.relative_permittivity);
                   },
                   [&](const CapillaryForce& c) {
                     F += forces::capillary_bridge_force(R, D, c.surface_tension_N_per_m, c.contact_angle_rad, c.volume_m3);
                   },
                   [&](const DragForce& d) {
                     if (D >= d.range_m) return;
                     F += forces::drag_force(forces::sphere_drag_coefficient(d.viscosity_Pa_s, R, D, d.drag_coefficient),
                                             closing_speed);
                   },
               },
               e);
  }
  return F;
}

std::uint64_t key(std::uint32_t i, std::uint32_t j) { return (std::uint64_t(i) << 32) | j; }

// Centre-to-centre geometry of a particle pair: d = x_j - x_i, 1/|d| and the surface gap
// D = |d| - (R_i + R_j). 1/|d| is sqrt(d2)/d2 so that the division runs in parallel with
// the square root instead of after it (both are on the step's critical path); the same
// value to an ulp. False for coincident centres (no normal).
struct PairGeometry {
  Vec3 d;
  double dist = 0, inv_dist = 0, D = 0;
};
inline bool pair_geometry(const Particle& pi, const Particle& pj, double radius_sum, PairGeometry& g) {
  g.d = pj.position_m - pi.position_m;
  const double d2 = dot(g.d, g.d);
  if (!(d2 > 0)) return false;
  g.dist = std::sqrt(d2);
  const double inv_d2 = 1.0 / d2;
  g.inv_dist = g.dist * inv_d2;
  g.D = g.dist - radius_sum;
  return true;
}

}  // namespace

// --- PairModel -----------------------------------------------------------------------

void PairModel::validate(const std::string& ctx) const {
  auto fail = [&](const std::string& what) { throw InvalidArgument(ctx + ": " + what); };
  std::visit(overloaded{
                 [&](const LinearNormal& n) {
                   if (!(n.stiffness_N_per_m > 0) || !std::isfinite(n.stiffness_N_per_m))
                     fail(fmt::format("normal.stiffness_N_per_m = {}. Violated constraint: > 0", n.stiffness_N_per_m));
                   if (!(n.restitution > 0 && n.restitution <= 1))
                     fail(fmt::format("normal.restitution = {}. Violated constraint: 0 < e <= 1", n.restitution));
                 },
                 [&](const HertzNormal& n) {
                   if (!(n.reduced_modulus_Pa > 0))
                     fail(fmt::format("normal.reduced_modulus_Pa = {}. Violated constraint: > 0", n.reduced_modulus_Pa));
                   if (!(n.restitution > 0 && n.restitution <= 1))
                     fail(fmt::format("normal.restitution = {}. Violated constraint: 0 < e <= 1", n.restitution));
                 },
             },
             normal);
  if (const auto* t = std::get_if<TangentialSpring>(&tangential)) {
    if (!(t->stiffness_N_per_m > 0))
      fail(fmt::format("tangential.stiffness_N_per_m = {}. Violated constraint: > 0", t->stiffness_N_per_m));
    if (!(t->friction_coefficient >= 0))
      fail(fmt::format("tangential.friction_coefficient = {}. Violated constraint: >= 0", t->friction_coefficient));
    if (!(t->damping_N_s_per_m >= 0))
      fail(fmt::format("tangential.damping_N_s_per_m = {}. Violated constraint: >= 0", t->damping_N_s_per_m));
    if (const auto* n = std::get_if<LinearNormal>(&normal); n && t->stiffness_N_per_m > n->stiffness_N_per_m * 10)
      fail(fmt::format("tangential.stiffness_N_per_m = {} and normal.stiffness_N_per_m = {}. Violated constraint: "
                       "k_t <= 10 k_n (MFiX uses k_t = 2/7 k_n)",
                       t->stiffness_N_per_m, n->stiffness_N_per_m));
  }
  if (const auto* c = std::get_if<VdwCohesion>(&cohesion)) {
    if (!(c->hamaker_J >= 0)) fail(fmt::format("cohesion.hamaker_J = {}. Violated constraint: >= 0", c->hamaker_J));
    if (!(c->inner_cutoff_m > 0))
      fail(fmt::format("cohesion.inner_cutoff_m = {}. Violated constraint: > 0", c->inner_cutoff_m));
    if (!(c->outer_cutoff_m > c->inner_cutoff_m))
      fail(fmt::format("cohesion.outer_cutoff_m = {} and cohesion.inner_cutoff_m = {}. Violated constraint: outer > inner",
                       c->outer_cutoff_m, c->inner_cutoff_m));
    if (!(c->asperity_radius_m >= 0))
      fail(fmt::format("cohesion.asperity_radius_m = {}. Violated constraint: >= 0", c->asperity_radius_m));
    if (!(c->radius_fraction > 0 && c->radius_fraction <= 1))
      fail(fmt::format("cohesion.radius_fraction = {}. Violated constraint: 0 < f <= 1", c->radius_fraction));
    if (c->asperity_radius_m > 0 && c->radius_fraction != 1.0)
      fail(fmt::format("cohesion.asperity_radius_m = {} and cohesion.radius_fraction = {}. Violated constraint: "
                       "use one roughness model, the asperity bracket or the radius fraction",
                       c->asperity_radius_m, c->radius_fraction));
  }
  for (std::size_t k = 0; k < extras.size(); ++k) {
    std::visit(overloaded{
                   [&](const DoubleLayerForce& d) {
                     if (!(d.debye_length_m > 0))
                       fail(fmt::format("extras[{}] (double layer).debye_length_m = {}. Violated constraint: > 0", k, d.debye_length_m));
                   },
                   [&](const CapillaryForce& c) {
                     if (!(c.volume_m3 > 0))
                       fail(fmt::format("extras[{}] (capillary).volume_m3 = {}. Violated constraint: > 0", k, c.volume_m3));
                   },
                   [&](const DragForce& d) {
                     if (!(d.viscosity_Pa_s >= 0))
                       fail(fmt::format("extras[{}] (drag).viscosity_Pa_s = {}. Violated constraint: >= 0", k, d.viscosity_Pa_s));
                   },
               },
               extras[k]);
  }
}

double PairModel::range_m() const {
  double r = 0;
  if (const auto* c = std::get_if<VdwCohesion>(&cohesion)) r = std::max(r, c->outer_cutoff_m);
  for (const auto& e : extras) {
    std::visit(overloaded{
                   [&](const DoubleLayerForce& d) { r = std::max(r, d.range_m > 0 ? d.range_m : 10.0 * d.debye_length_m); },
                   [&](const CapillaryForce& c) {
                     r = std::max(r, forces::capillary_rupture_distance(c.volume_m3, c.contact_angle_rad));
                   },
                   [&](const DragForce& d) { r = std::max(r, d.range_m); },
               },
               e);
  }
  return r;
}

// --- neighbour search ----------------------------------------------------------------

std::vector<std::pair<std::size_t, std::size_t>> neighbour_pairs_brute_force(const std::vector<Vec3>& x,
                                                                              const std::vector<double>& r,
                                                                              double range) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j)
      if (norm(x[j] - x[i]) - r[i] - r[j] < range) out.emplace_back(i, j);
  return out;
}

std::vector<std::pair<std::size_t, std::size_t>> neighbour_pairs_cell_list(const std::vector<Vec3>& x,
                                                                            const std::vector<double>& r,
                                                                            double range) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  const std::size_t n = x.size();
  if (n < 2) return out;
  if (r.size() != n) throw InvalidArgument("neighbour search: positions and radii differ in size");
  double rmax = 0;
  Vec3 lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  for (std::size_t i = 0; i < n; ++i) {
    rmax = std::max(rmax, r[i]);
    lo = {std::min(lo.x, x[i].x), std::min(lo.y, x[i].y), std::min(lo.z, x[i].z)};
    hi = {std::max(hi.x, x[i].x), std::max(hi.y, x[i].y), std::max(hi.z, x[i].z)};
  }
  double cell = 2.0 * rmax + std::max(range, 0.0);
  if (!(cell > 0)) cell = 1.0;
  // Bound the number of cells (sparse systems): grow the cell until the grid has at most
  // 8 n + 64 cells.
  auto dims = [&](double c) {
    return std::array<std::int64_t, 3>{std::int64_t((hi.x - lo.x) / c) + 1, std::int64_t((hi.y - lo.y) / c) + 1,
                                       std::int64_t((hi.z - lo.z) / c) + 1};
  };
  auto d = dims(cell);
  while (double(d[0]) * double(d[1]) * double(d[2]) > 8.0 * double(n) + 64.0) {
    cell *= 1.5;
    d = dims(cell);
  }
  const std::size_t ncell = std::size_t(d[0] * d[1] * d[2]);
  std::vector<std::uint32_t> cell_of(n), start(ncell + 1, 0), order(n);
  auto coord = [&](const Vec3& p) {
    return std::array<std::int64_t, 3>{std::int64_t((p.x - lo.x) / cell), std::int64_t((p.y - lo.y) / cell),
                                       std::int64_t((p.z - lo.z) / cell)};
  };
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = coord(x[i]);
    cell_of[i] = std::uint32_t((c[2] * d[1] + c[1]) * d[0] + c[0]);
    ++start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = std::uint32_t(i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = coord(x[i]);
    for (std::int64_t dz = -1; dz <= 1; ++dz) {
      const std::int64_t cz = c[2] + dz;
      if (cz < 0 || cz >= d[2]) continue;
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const std::int64_t cy = c[1] + dy;
        if (cy < 0 || cy >= d[1]) continue;
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const std::int64_t cx = c[0] + dx;
          if (cx < 0 || cx >= d[0]) continue;
          const std::size_t cc = std::size_t((cz * d[1] + cy) * d[0] + cx);
          for (std::uint32_t k = start[cc]; k < start[cc + 1]; ++k) {
            const std::size_t j = order[k];
            if (j <= i) continue;
            if (norm(x[j] - x[i]) - r[i] - r[j] < range) out.emplace_back(i, j);
          }
        }
      }
    }
  }
  return out;
}

// --- System --------------------------------------------------------------------------

// Hidden: the solver's internals are not part of the ABI, so calls between them bind directly
// (no PLT) and may be inlined.
struct [[gnu::visibility("hidden")]] System::Impl {
  Settings settings;
  std::vector<Particle> particles;
  std::vector<Wall> walls;
  std::vector<Bond> bonds;
  std::vector<std::pair<std::pair<int, int>, PairModel>> models;
  std::unordered_map<int, std::string> names;
  std::vector<Resolved> table;  // ntypes x ntypes
  int ntypes = 0;
  std::vector<Contact> pp, pw;  // the simple contacts first (build() partitions them)
  std::size_t pp_simple = 0, pw_simple = 0;
  std::vector<Vec3> x_at_build;
  std::vector<double> inv_m, inv_I;  // per particle, 0 for kinematic (refreshed at build)
  double skin = 0, max_range = 0;
  // Hoisted per build: without a tangential model no torque ever acts, so the angular
  // kicks and torque resets are skipped (they would add zeros); gravity likewise.
  bool rotation = false, gravity = false;
  bool validated = false, forces_ready = false, need_build = true;
  bool complete_list = false;  // every interacting pair is listed: no rebuild is ever needed
  double time = 0;
  std::size_t steps = 0, rebuilds = 0;
  std::vector<std::string> warnings;

  std::string type_name(int t) const {
    auto it = names.find(t);
    return it != names.end() ? it->second : fmt::format("type {}", t);
  }
  const Resolved& model(int a, int b) const { return table[std::size_t(a * ntypes + b)]; }

  static double inv_mass(const Particle& p) { return p.kinematic ? 0.0 : 1.0 / p.mass_kg; }
  static double meff(const Particle& a, const Particle* b) {
    const double ia = inv_mass(a), ib = b ? inv_mass(*b) : 0.0;
    return ia + ib > 0 ? 1.0 / (ia + ib) : 0.0;
  }

  void resolve_table() {
    int maxt = 0;
    for (const auto& p : particles) maxt = std::max(maxt, p.type);
    for (const auto& w : walls) maxt = std::max(maxt, w.type);
    for (const auto& m : models) maxt = std::max({maxt, m.first.first, m.first.second});
    ntypes = maxt + 1;
    table.assign(std::size_t(ntypes * ntypes), Resolved{});
    max_range = 0;
    for (const auto& [ab, pm] : models) {
      Resolved r;
      r.active = true;
      std::visit(overloaded{[&](const LinearNormal& n) {
                              r.kn = n.stiffness_N_per_m;
                              r.restitution = n.restitution;
                            },
                            [&](const HertzNormal& n) {
                              r.hertz = true;
                              r.e_star = n.reduced_modulus_Pa;
                              r.restitution = n.restitution;
                            }},
                 pm.normal);
      if (const auto* t = std::get_if<TangentialSpring>(&pm.tangential)) {
        r.tangential = true;
        r.kt = t->stiffness_N_per_m;
        r.mu = t->friction_coefficient;
        r.eta_t = t->damping_N_s_per_m;
      }
      if (const auto* c = std::get_if<VdwCohesion>(&pm.cohesion)) {
        r.cohesion = true;
        r.A = c->hamaker_J;
        r.d_in = c->inner_cutoff_m;
        r.d_out = c->outer_cutoff_m;
        r.asperity = c->asperity_radius_m;
        r.rfrac = c->radius_fraction;
      }
      r.extras = pm.extras;
      r.range = pm.range_m();
      max_range = std::max(max_range, r.range);
      table[std::size_t(ab.first * ntypes + ab.second)] = r;
      table[std::size_t(ab.second * ntypes + ab.first)] = r;
    }
    double rmax = 0;
    for (const auto& p : particles) rmax = std::max(rmax, p.radius_m);
    skin = settings.skin_m > 0 ? settings.skin_m : 0.05 * rmax;
    rotation = false;
    for (const auto& r : table) rotation = rotation || (r.active && r.tangential);
    const Vec3 g = settings.gravity_m_per_s2;
    gravity = g.x != 0 || g.y != 0 || g.z != 0;
  }

  void check_time_step() {
    const double dt = settings.time_step_s;
    // Smallest mass of each type (non-kinematic), +inf when all kinematic.
    std::vector<double> mmin(std::size_t(ntypes), kInf);
    std::vector<bool> present(std::size_t(ntypes), false), wall_present(std::size_t(ntypes), false);
    for (const auto& p : particles) {
      present[std::size_t(p.type)] = true;
      if (!p.kinematic) mmin[std::size_t(p.type)] = std::min(mmin[std::size_t(p.type)], p.mass_kg);
    }
    for (const auto& w : walls) wall_present[std::size_t(w.type)] = true;
    auto report = [&](const std::string& what, double k, double m) {
      const double tc = forces::contact_duration(m, k);
      const double limit = tc / settings.steps_per_contact;
      if (dt <= limit) return;
      const std::string msg = fmt::format(
          "DEM time step: dt = {:.4g} s exceeds t_c/{:g} = {:.4g} s for {}: k = {:.4g} N/m, m_eff = {:.4g} kg "
          "(t_c = pi sqrt(m_eff/k) = {:.4g} s)",
          dt, settings.steps_per_contact, limit, what, k, m, tc);
      if (settings.time_step_check == TimeStepCheck::error) throw InvalidArgument(msg);
      warnings.push_back(msg);
    };
    if (settings.time_step_check == TimeStepCheck::off) return;
    for (int a = 0; a < ntypes; ++a) {
      for (int b = a; b < ntypes; ++b) {
        const Resolved& r = model(a, b);
        if (!r.active || r.hertz) continue;
        auto m_of = [&](int t) { return mmin[std::size_t(t)]; };
        if (present[std::size_t(a)] && present[std::size_t(b)]) {
          const double ia = std::isinf(m_of(a)) ? 0 : 1 / m_of(a), ib = std::isinf(m_of(b)) ? 0 : 1 / m_of(b);
          if (ia + ib > 0) report(fmt::format("({}, {})", type_name(a), type_name(b)), r.kn, 1 / (ia + ib));
        }
        if (present[std::size_t(a)] && wall_present[std::size_t(b)] && !std::isinf(m_of(a)))
          report(fmt::format("({}, wall {})", type_name(a), type_name(b)), r.kn, m_of(a));
        if (a != b && present[std::size_t(b)] && wall_present[std::size_t(a)] && !std::isinf(m_of(b)))
          report(fmt::format("({}, wall {})", type_name(b), type_name(a)), r.kn, m_of(b));
      }
    }
    for (std::size_t k = 0; k < bonds.size(); ++k) {
      const auto& b = bonds[k];
      const double m = meff(particles[b.i], &particles[b.j]);
      if (m > 0) report(fmt::format("bond {} ({}-{})", k, b.i, b.j), b.stiffness_N_per_m, m);
    }
  }

  void validate() {
    if (!(settings.time_step_s > 0) || !std::isfinite(settings.time_step_s))
      throw InvalidArgument(fmt::format("DEM Settings::time_step_s = {}. Violated constraint: > 0", settings.time_step_s));
    if (!(settings.steps_per_contact >= 1))
      throw InvalidArgument(fmt::format("DEM Settings::steps_per_contact = {}. Violated constraint: >= 1", settings.steps_per_contact));
    for (std::size_t i = 0; i < particles.size(); ++i) {
      const auto& p = particles[i];
      if (!(p.radius_m > 0) || (!p.kinematic && !(p.mass_kg > 0)) || p.type < 0)
        throw InvalidArgument(fmt::format("DEM particle {}: radius_m = {}, mass_kg = {}, type = {}. Violated constraint: "
                                          "radius > 0, mass > 0 (unless kinematic), type >= 0",
                                          i, p.radius_m, p.mass_kg, p.type));
    }
    for (std::size_t i = 0; i < walls.size(); ++i) {
      const double nn = norm(walls[i].normal);
      if (!(nn > 0)) throw InvalidArgument(fmt::format("DEM wall {}: normal has zero length", i));
      walls[i].normal = (1.0 / nn) * walls[i].normal;
    }
    for (std::size_t k = 0; k < bonds.size(); ++k) {
      const auto& b = bonds[k];
      if (b.i >= particles.size() || b.j >= particles.size() || b.i == b.j || !(b.stiffness_N_per_m > 0) ||
          !(b.damping_N_s_per_m >= 0))
        throw InvalidArgument(fmt::format("DEM bond {}: particles {} and {}, stiffness {} N/m, damping {}. Violated "
                                          "constraint: two distinct existing particles, stiffness > 0, damping >= 0",
                                          k, b.i, b.j, b.stiffness_N_per_m, b.damping_N_s_per_m));
    }
    for (const auto& [ab, pm] : models) pm.validate(fmt::format("PairModel({}, {})", type_name(ab.first), type_name(ab.second)));
    resolve_table();
    warnings.clear();
    check_time_step();
    validated = true;
    need_build = true;
  }

  void build() {
    std::unordered_map<std::uint64_t, Vec3> history;
    for (const auto& c : pp)
      if (c.xi.x != 0 || c.xi.y != 0 || c.xi.z != 0) history[key(c.i, c.j)] = c.xi;
    std::unordered_map<std::uint64_t, Vec3> whistory;
    for (const auto& c : pw)
      if (c.xi.x != 0 || c.xi.y != 0 || c.xi.z != 0) whistory[key(c.i, c.j)] = c.xi;
    pp.clear();
    pw.clear();
    const std::size_t n = particles.size();
    std::vector<Vec3> x(n);
    std::vector<double> r(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = particles[i].position_m;
      r[i] = particles[i].radius_m;
    }
    auto interacts = [&](std::size_t i, std::size_t j) {
      return model(particles[i].type, particles[j].type).active && !(particles[i].kinematic && particles[j].kinematic);
    };
    complete_list = false;
    if (n < kBruteForceBelow) {
      std::size_t count = 0;
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) count += interacts(i, j) ? 1 : 0;
        if (!particles[i].kinematic)
          for (const auto& w : walls) count += model(particles[i].type, w.type).active ? 1 : 0;
      }
      complete_list = count <= kCompleteListMaxPairs;
    }
    // Few particles: checking every pair is cheaper than binning them (same pairs; the
    // cell list is tested equal to brute force).
    const double reach = complete_list ? kInf : max_range + skin;
    const auto pairs = n < kBruteForceBelow ? neighbour_pairs_brute_force(x, r, reach)
                                            : neighbour_pairs_cell_list(x, r, reach);
    for (const auto& [i, j] : pairs) {
      const Resolved& m = model(particles[i].type, particles[j].type);
      if (!interacts(i, j)) continue;
      if (!complete_list && norm(x[j] - x[i]) - r[i] - r[j] >= m.range + skin) continue;
      Contact c;
      c.i = std::uint32_t(i);
      c.j = std::uint32_t(j);
      c.model = &m;
      c.m_eff = meff(particles[i], &particles[j]);
      c.eta_n = m.hertz ? 0.0 : forces::damping_from_restitution(c.m_eff, m.kn, m.restitution);
      c.R_red = r[i] * r[j] / (r[i] + r[j]);
      c.gap_offset = r[i] + r[j];
      c.R_vdw = forces::mfix_equivalent_radius(r[i], r[j]) * m.rfrac;
      if (m.cohesion)
        c.F_plateau = forces::mfix_vdw_sphere_sphere_force(m.A, c.R_vdw, m.d_in, m.d_in, m.d_out, m.asperity);
      if (auto it = history.find(key(c.i, c.j)); it != history.end()) c.xi = it->second;
      pp.push_back(c);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (particles[i].kinematic) continue;
      for (std::size_t w = 0; w < walls.size(); ++w) {
        const Resolved& m = model(particles[i].type, walls[w].type);
        if (!m.active) continue;
        const double D = dot(x[i] - walls[w].point_m, walls[w].normal) - r[i];
        if (!complete_list && D >= m.range + skin) continue;
        Contact c;
        c.i = std::uint32_t(i);
        c.j = std::uint32_t(w);
        c.model = &m;
        c.m_eff = meff(particles[i], nullptr);
        c.eta_n = m.hertz ? 0.0 : forces::damping_from_restitution(c.m_eff, m.kn, m.restitution);
        c.R_red = r[i];
        c.R_vdw = r[i] * m.rfrac;
        if (m.cohesion)
          c.F_plateau = forces::mfix_vdw_sphere_wall_force(m.A, c.R_vdw, m.d_in, m.d_in, m.d_out, m.asperity);
        if (auto it = whistory.find(key(c.i, c.j)); it != whistory.end()) c.xi = it->second;
        pw.push_back(c);
      }
    }
    auto is_simple = [](const Contact& c) {
      return !c.model->hertz && !c.model->tangential && c.model->extras.empty();
    };
    for (auto* list : {&pp, &pw})
      for (auto& c : *list) c.simple = is_simple(c);
    pp_simple = std::size_t(std::stable_partition(pp.begin(), pp.end(), is_simple) - pp.begin());
    pw_simple = std::size_t(std::stable_partition(pw.begin(), pw.end(), is_simple) - pw.begin());
    x_at_build = std::move(x);
    inv_m.resize(n);
    inv_I.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Particle& q = particles[i];
      inv_m[i] = q.kinematic ? 0.0 : 1.0 / q.mass_kg;
      inv_I[i] = q.kinematic ? 0.0 : 1.0 / (0.4 * q.mass_kg * q.radius_m * q.radius_m);
    }
    need_build = false;
    ++rebuilds;
  }

  // Normal contact force (repulsion positive) of an overlapping contact.
  static double contact_normal(const Contact& c, double R_red, double overlap, double overlap_rate) {
    const Resolved& m = *c.model;
    if (m.hertz) {
      const double k = forces::hertz_stiffness(m.e_star, R_red, overlap);
      const double eta = forces::damping_from_restitution(c.m_eff, k, m.restitution);
      return forces::hertz_force(m.e_star, R_red, overlap) + eta * overlap_rate;
    }
    return forces::linear_spring_dashpot_force(m.kn, c.eta_n, overlap, overlap_rate);
  }

  // Tangential force on body "i" from the relative contact velocity v_t of i's contact
  // point with respect to the other body's; updates the history.
  Vec3 tangential(Contact& c, Vec3 n, Vec3 v_t_i, double fn_contact) const {
    const Resolved& m = *c.model;
    const double dt = settings.time_step_s;
    c.xi += dt * v_t_i;
    c.xi -= dot(c.xi, n) * n;  // keep the spring in the tangent plane
    Vec3 ft = -m.kt * c.xi - m.eta_t * v_t_i;
    const double mag = norm(ft);
    const double s = forces::coulomb_slider_scale(mag, m.mu, fn_contact);
    if (s < 1.0) {
      ft = s * ft;
      c.xi = (-1.0 / m.kt) * ft;  // sliding: the spring holds the Coulomb force
    }
    return ft;
  }

  // The contacts that are a linear spring-dashpot (+ MFiX vdW) and nothing else, in a
  // small loop of their own (no tangential history, no extras: everything stays in
  // registers). Same kernels and the same force as the general loop below.
  void simple_forces() {
    for (std::size_t k = 0; k < pp_simple; ++k) {
      const Contact& c = pp[k];
      Particle& pi = particles[c.i];
      Particle& pj = particles[c.j];
      const Resolved& m = *c.model;
      PairGeometry g;
      if (!pair_geometry(pi, pj, c.gap_offset, g)) continue;
      const Vec3& d = g.d;
      const double inv_dist = g.inv_dist, D = g.D;
      double Fn = 0;
      if (D < 0) {
        const double vn = dot(pj.velocity_m_per_s - pi.velocity_m_per_s, d) * inv_dist;
        Fn = forces::linear_spring_dashpot_force(m.kn, c.eta_n, -D, -vn);
      }
      if (m.cohesion)
        Fn += D <= m.d_in ? c.F_plateau
                          : forces::mfix_vdw_sphere_sphere_force(m.A, c.R_vdw, D, m.d_in, m.d_out, m.asperity);
      const Vec3 f = (Fn * inv_dist) * d;
      pi.force_N -= f;
      pj.force_N += f;
    }
    for (std::size_t k = 0; k < pw_simple; ++k) {
      const Contact& c = pw[k];
      Particle& p = particles[c.i];
      const Wall& w = walls[c.j];
      const Resolved& m = *c.model;
      const Vec3 n = w.normal;
      const double D = dot(p.position_m - w.point_m, n) - p.radius_m;
      double Fn = 0;
      if (D < 0) Fn = forces::linear_spring_dashpot_force(m.kn, c.eta_n, -D, -dot(p.velocity_m_per_s, n));
      if (m.cohesion)
        Fn += D <= m.d_in ? c.F_plateau
                          : forces::mfix_vdw_sphere_wall_force(m.A, c.R_vdw, D, m.d_in, m.d_out, m.asperity);
      p.force_N += Fn * n;
    }
  }

  void compute_forces() {
    if (gravity) {
      for (auto& p : particles) p.force_N = p.kinematic ? Vec3{} : p.mass_kg * settings.gravity_m_per_s2;
    } else {
      for (auto& p : particles) p.force_N = {};
    }
    if (rotation)
      for (auto& p : particles) p.torque_N_m = {};
    for (const auto& b : bonds) {
      Particle& pi = particles[b.i];
      Particle& pj = particles[b.j];
      const Vec3 r = pj.position_m - pi.position_m;
      const double L2 = dot(r, r);
      if (!(L2 > 0)) continue;
      const double L = std::sqrt(L2);
      const double inv_L = L * (1.0 / L2);  // the division in parallel with the square root
      const double F = b.stiffness_N_per_m * (L - b.rest_length_m) +
                       b.damping_N_s_per_m * (dot(pj.velocity_m_per_s - pi.velocity_m_per_s, r) * inv_L);
      const Vec3 f = (F * inv_L) * r;
      pi.force_N += f;
      pj.force_N -= f;
    }
    simple_forces();
    for (std::size_t k = pp_simple; k < pp.size(); ++k) {
      Contact& c = pp[k];
      Particle& pi = particles[c.i];
      Particle& pj = particles[c.j];
      const Resolved& m = *c.model;
      PairGeometry g;
      if (!pair_geometry(pi, pj, c.gap_offset, g)) continue;
      const Vec3& d = g.d;
      const double inv_dist = g.inv_dist, D = g.D;
      const Vec3 n = inv_dist * d;
      const Vec3 vrel = pj.velocity_m_per_s - pi.velocity_m_per_s;
      const double vn = dot(vrel, d) * inv_dist;  // separation rate
      double Fn = 0;
      if (D < 0) {
        const double fc = contact_normal(c, c.R_red, -D, -vn);
        Fn += fc;
        if (m.tangential) {
          // contact-point velocity of i relative to j
          const Vec3 vci = pi.velocity_m_per_s + cross(pi.angular_velocity_rad_per_s, pi.radius_m * n);
          const Vec3 vcj = pj.velocity_m_per_s + cross(pj.angular_velocity_rad_per_s, -pj.radius_m * n);
          const Vec3 v = vci - vcj;
          const Vec3 vt = v - dot(v, n) * n;
          const Vec3 ft = tangential(c, n, vt, fc);
          pi.force_N += ft;
          pj.force_N -= ft;
          pi.torque_N_m += cross(pi.radius_m * n, ft);
          pj.torque_N_m += cross(-pj.radius_m * n, -1.0 * ft);
        }
      } else {
        c.xi = {};
      }
      if (m.cohesion)
        Fn += D <= m.d_in ? c.F_plateau
                          : forces::mfix_vdw_sphere_sphere_force(m.A, c.R_vdw, D, m.d_in, m.d_out, m.asperity);
      if (!m.extras.empty()) Fn += extras_force(m.extras, c.R_red, D, -vn);
      pi.force_N -= Fn * n;
      pj.force_N += Fn * n;
    }
    for (std::size_t k = pw_simple; k < pw.size(); ++k) {
      Contact& c = pw[k];
      Particle& p = particles[c.i];
      const Wall& w = walls[c.j];
      const Resolved& m = *c.model;
      const Vec3 n = w.normal;
      const double D = dot(p.position_m - w.point_m, n) - p.radius_m;
      const double vn = dot(p.velocity_m_per_s, n);
      double Fn = 0;
      if (D < 0) {
        const double fc = contact_normal(c, p.radius_m, -D, -vn);
        Fn += fc;
        if (m.tangential) {
          const Vec3 v = p.velocity_m_per_s + cross(p.angular_velocity_rad_per_s, -p.radius_m * n);
          const Vec3 vt = v - dot(v, n) * n;
          const Vec3 ft = tangential(c, n, vt, fc);
          p.force_N += ft;
          p.torque_N_m += cross(-p.radius_m * n, ft);
        }
      } else {
        c.xi = {};
      }
      if (m.cohesion)
        Fn += D <= m.d_in ? c.F_plateau
                          : forces::mfix_vdw_sphere_wall_force(m.A, c.R_vdw, D, m.d_in, m.d_out, m.asperity);
      if (!m.extras.empty()) Fn += extras_force(m.extras, p.radius_m, D, -vn);
      p.force_N += Fn * n;
    }
    forces_ready = true;
  }

  // Everything a step needs before it can run.
  void prepare() {
    if (!validated) validate();
    if (need_build) build();
    if (!forces_ready) compute_forces();
  }

  // Velocity kick v += (dt_kick / m) F (and the angular one) of the non-kinematic particles.
  void kick(double dt_kick) {
    const std::size_t n = particles.size();
    for (std::size_t i = 0; i < n; ++i) {
      Particle& p = particles[i];
      if (p.kinematic) continue;
      p.velocity_m_per_s += (dt_kick * inv_m[i]) * p.force_N;
      if (rotation) p.angular_velocity_rad_per_s += (dt_kick * inv_I[i]) * p.torque_N_m;
    }
  }

  // Drift x += dt v, then the forces at the new positions (rebuilding the neighbour list
  // first when a particle moved more than half the skin since the last build).
  void drift_and_forces() {
    const double dt = settings.time_step_s;
    const std::size_t n = particles.size();
    double max_d2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      Particle& p = particles[i];
      p.position_m += dt * p.velocity_m_per_s;
      const Vec3 d = p.position_m - x_at_build[i];
      max_d2 = std::max(max_d2, dot(d, d));
    }
    if (!complete_list && max_d2 > 0.25 * skin * skin) build();
    compute_forces();
    time += dt;
    ++steps;
  }

  // One velocity-Verlet step (kick-drift-kick) from a prepared state; the forces of the
  // end of the step are those of the next one's first kick.
  void advance() {
    const double h = 0.5 * settings.time_step_s;
    kick(h);
    drift_and_forces();
    kick(h);
  }

  // `count` velocity-Verlet steps. Between two steps the closing half kick of one and the
  // opening half kick of the next are one kick of dt (leapfrog form: the same trajectory,
  // to rounding), fused with the drift: x += dt v_old + (dt^2/m) F, v += (dt/m) F, so that
  // the new position waits for the force through one multiply-add only. The velocities are
  // synchronised again (closing half kick) at the end.
  void run(std::size_t count) {
    if (count == 0) return;
    prepare();
    const double dt = settings.time_step_s;
    kick(0.5 * dt);
    drift_and_forces();
    if (complete_list)
      leapfrog<false>(count - 1);
    else
      leapfrog<true>(count - 1);
    kick(0.5 * dt);
  }
  // The fused kick-drift steps of run(); kTrack: follow the displacements since the last
  // neighbour-list build (not needed, and skipped, when the list is complete).
  template <bool kTrack>
  void leapfrog(std::size_t count) {
    const double dt = settings.time_step_s;
    const std::size_t n = particles.size();
    for (std::size_t s = 0; s < count; ++s) {
      double max_d2 = 0;
      for (std::size_t i = 0; i < n; ++i) {
        Particle& p = particles[i];
        const Vec3 x_free = p.position_m + dt * p.velocity_m_per_s;
        if (p.kinematic) {
          p.position_m = x_free;
        } else {
          const double c = dt * inv_m[i];
          p.position_m = x_free + (dt * c) * p.force_N;
          p.velocity_m_per_s += c * p.force_N;
          if (rotation) p.angular_velocity_rad_per_s += (dt * inv_I[i]) * p.torque_N_m;
        }
        if constexpr (kTrack) {
          const Vec3 d = p.position_m - x_at_build[i];
          max_d2 = std::max(max_d2, dot(d, d));
        }
      }
      if (kTrack && max_d2 > 0.25 * skin * skin) build();
      compute_forces();
      time += dt;
      ++steps;
    }
  }
  void step() {
    prepare();
    advance();
  }
};

System::System(Settings settings) : impl_(new Impl) { impl_->settings = settings; }
System::~System() { delete impl_; }
System::System(System&& o) noexcept : impl_(o.impl_) { o.impl_ = nullptr; }
System& System::operator=(System&& o) noexcept {
  if (this != &o) {
    delete impl_;
    impl_ = o.impl_;
    o.impl_ = nullptr;
  }
  return *this;
}

std::size_t System::add_particle(const Particle& p) {
  impl_->particles.push_back(p);
  impl_->validated = false;
  impl_->forces_ready = false;
  return impl_->particles.size() - 1;
}
std::size_t System::add_wall(const Wall& w) {
  impl_->walls.push_back(w);
  impl_->validated = false;
  impl_->forces_ready = false;
  return impl_->walls.size() - 1;
}
std::size_t System::add_bond(const Bond& b) {
  impl_->bonds.push_back(b);
  impl_->validated = false;
  impl_->forces_ready = false;
  return impl_->bonds.size() - 1;
}
void System::set_pair_model(int a, int b, PairModel model) {
  if (a < 0 || b < 0) throw InvalidArgument(fmt::format("DEM set_pair_model: types {} and {} must be >= 0", a, b));
  auto& ms = impl_->models;
  ms.erase(std::remove_if(ms.begin(), ms.end(),
                          [&](const auto& e) {
                            return (e.first.first == a && e.first.second == b) || (e.first.first == b && e.first.second == a);
                          }),
           ms.end());
  ms.push_back({{a, b}, std::move(model)});
  impl_->validated = false;
  impl_->forces_ready = false;
}
void System::set_type_name(int type, std::string name) { impl_->names[type] = std::move(name); }
void System::validate() { impl_->validate(); }
const std::vector<std::string>& System::warnings() const { return impl_->warnings; }
void System::step() { impl_->step(); }
void System::run(std::size_t steps) { impl_->run(steps); }
void System::compute_forces() {
  if (!impl_->validated) impl_->validate();
  impl_->build();
  impl_->compute_forces();
}
std::vector<Particle>& System::particles() {
  // The caller may move particles: recompute forces and the neighbour list on the next step.
  impl_->forces_ready = false;
  impl_->need_build = true;
  return impl_->particles;
}
const std::vector<Particle>& System::particles() const { return impl_->particles; }
const std::vector<Wall>& System::walls() const { return impl_->walls; }
const Settings& System::settings() const { return impl_->settings; }
double System::time_s() const { return impl_->time; }
std::size_t System::rebuilds() const { return impl_->rebuilds; }

double System::kinetic_energy() const {
  double e = 0;
  for (const auto& p : impl_->particles) {
    if (p.kinematic) continue;
    const double I = 0.4 * p.mass_kg * p.radius_m * p.radius_m;
    e += 0.5 * p.mass_kg * dot(p.velocity_m_per_s, p.velocity_m_per_s) +
         0.5 * I * dot(p.angular_velocity_rad_per_s, p.angular_velocity_rad_per_s);
  }
  return e;
}

double System::elastic_energy() const {
  const auto& I = *impl_;
  double e = 0;
  for (const auto& b : I.bonds) {
    const double L = norm(I.particles[b.j].position_m - I.particles[b.i].position_m);
    e += 0.5 * b.stiffness_N_per_m * (L - b.rest_length_m) * (L - b.rest_length_m);
  }
  auto add = [&](const Contact& c, double D, double R) {
    if (D < 0 && !c.model->hertz) e += 0.5 * c.model->kn * D * D;
    // integral of the Hertz force: (8/15) E* sqrt(R) delta^(5/2)
    if (D < 0 && c.model->hertz) e += 8.0 / 15.0 * c.model->e_star * std::sqrt(R) * std::pow(-D, 2.5);
    if (c.model->tangential) e += 0.5 * c.model->kt * dot(c.xi, c.xi);
  };
  for (const auto& c : I.pp) {
    const auto& pi = I.particles[c.i];
    const auto& pj = I.particles[c.j];
    add(c, norm(pj.position_m - pi.position_m) - pi.radius_m - pj.radius_m,
        pi.radius_m * pj.radius_m / (pi.radius_m + pj.radius_m));
  }
  for (const auto& c : I.pw) {
    const auto& p = I.particles[c.i];
    add(c, dot(p.position_m - I.walls[c.j].point_m, I.walls[c.j].normal) - p.radius_m, p.radius_m);
  }
  return e;
}

}  // namespace afm::dem
