#!/usr/bin/env python3
"""Independent force-curve generator for evaluating `afm diagnose` (issue 14, point 4).

Written from the published force laws, not from libafm: it shares no code, no kernel and no
parameter table with libafm's simulator or its diagnosis. Standard library only.

    independent_gen.py OUTDIR [--seed N] [--subset N]

writes OUTDIR/<name>.csv (libafm native `afm-curve: 1` format, the metadata a user would
state) and OUTDIR/truth.json ({file: {expect, forms, effects, base, signal_over_noise}}),
deterministic for a given seed: each curve's random stream depends only on the seed and
its catalogue index, so a --subset holds the same curves as the full set.

Physics (every force F is on the tip, positive = repulsive, D = tip-sample separation):

* quasi-static cantilever equilibrium k d = F(D), D = h + d, h = z_s - z the distance of the
  undeflected tip from the surface; the stable branch is tracked with hysteresis (snap-in on
  approach, snap-off on retract where the branch ends: dh/dD changes sign), as in the
  analysis of Burnham & Colton, J. Vac. Sci. Technol. A 7 (1989) 2906, and Cappella & Dietler,
  Surf. Sci. Rep. 34 (1999) 1.
* sphere-plane van der Waals F = -A R / (6 D^2) for D >= D0 (Hamaker, Physica 4 (1937) 1058),
  D0 = 0.165 nm (Israelachvili, Intermolecular and Surface Forces).
* contact: DMT (Derjaguin, Muller & Toporov, J. Colloid Interface Sci. 53 (1975) 314):
  Hertz repulsion 4/3 E* sqrt(R) delta^1.5 (Hertz 1882) plus the adhesion at contact;
  JKR (Johnson, Kendall & Roberts, Proc. R. Soc. A 324 (1971) 301) in its parametric form
  F = 4 E* a^3 / (3R) - sqrt(8 pi W E* a^3), delta = a^2/R - sqrt(2 pi W a / E*),
  W = A / (12 pi D0^2); chosen by the Maugis parameter lambda = 1.157 mu_T with
  mu_T = (R gamma^2 / (E*^2 D0^3))^(1/3), gamma = W/2 (Tabor, J. Colloid Interface Sci. 58
  (1977) 2; Johnson & Greenwood, J. Colloid Interface Sci. 192 (1997) 326): DMT below 1,
  JKR above. The catalogue stays out of the Maugis-Dugdale band: the stiff curves have
  lambda <= 0.35 (DMT, as the thesis' mu_T < 1 and the shared validation set; its pull-off
  is there within ~8 % of Maugis-Dugdale's, methods.md: c = 1.951 at 0.1, 1.718 at 0.5),
  the soft ones lambda >= 5 (JKR within 0.5 %).
* hidden effects, each in several published forms (see the functions below for the
  citation of each).
* coloured noise: AR(1), e_i = phi e_(i-1) + sigma sqrt(1 - phi^2) w_i, one series over
  the whole curve in time order; a deflection offset and a z offset.
* the scan as an operator would run it: the approach stops at a deflection trigger, the
  retract returns over the same z samples, and the ramp is lengthened until the tip is free
  over at least half of the retract.
"""

import argparse
import json
import math
import os
import random

EPS0 = 8.8541878128e-12      # F/m
KB = 1.380649e-23            # J/K
QE = 1.602176634e-19         # C
D0 = 0.165e-9                # m, cut-off distance (Israelachvili)
GAMMA_WATER = 0.072          # N/m, surface tension of water at 20-25 C
ETA_WATER = 0.89e-3          # Pa s, viscosity of water at 25 C
EPS_WATER = 78.5             # relative permittivity of water at 25 C
TEMPERATURE = 298.15         # K
STERN_M = 0.5e-9             # m, Stern layer thickness (hydrated ions)

# --------------------------------------------------------------------------------------
# Base physics
# --------------------------------------------------------------------------------------


def reduced_modulus(e1, nu1, e2, nu2):
    """1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (Johnson, Contact Mechanics, 1985)."""
    return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)


def maugis_lambda(radius, hamaker, e_star):
    """Maugis parameter 1.157 mu_T, mu_T with gamma = A/(24 pi D0^2) (methods.md section 2)."""
    gamma = hamaker / (24.0 * math.pi * D0 * D0)
    mu = (radius * gamma * gamma / (e_star * e_star * D0 ** 3)) ** (1.0 / 3.0)
    return 1.157 * mu


def vdw_smooth(d, hamaker, radius):
    """Sphere-plane Hamaker force, F = -A R / (6 D^2) (Hamaker 1937)."""
    return -hamaker * radius / (6.0 * d * d)


def vdw_asperity(d, hamaker, radius, r_asp):
    """Hemispherical asperity of radius r on the sphere, touching the plane (modified Rumpf
    model, Rabinovich et al., J. Colloid Interface Sci. 232 (2000) 10, eq. 2):
    F = -(A/6) [ r R / ((r + R) D^2) + R / (D + r)^2 ]."""
    return -(hamaker / 6.0) * (r_asp * radius / ((r_asp + radius) * d * d) + radius / (d + r_asp) ** 2)


def vdw_rms(d, hamaker, radius, rms, wavelength):
    """Two-scale rms roughness (Rabinovich et al., J. Colloid Interface Sci. 232 (2000) 17,
    eq. 7, with the separation D in place of H0):
    F = -(A R / 6) [ 1 / ((1 + 58.14 R rms / lambda^2) D^2) + 1 / (D + 1.82 rms)^2 ]."""
    return -(hamaker * radius / 6.0) * (1.0 / ((1.0 + 58.14 * radius * rms / wavelength ** 2) * d * d)
                                        + 1.0 / (d + 1.82 * rms) ** 2)


def debye_length(ionic_strength_molar):
    """Debye length in water at 25 C: 0.304 nm / sqrt(I [M]) (Israelachvili, eq. 14.37)."""
    return 0.304e-9 / math.sqrt(ionic_strength_molar)


def dl_force(d, radius, psi1, psi2, lam, form):
    """Electrostatic double layer between a sphere and a plane, Derjaguin approximation
    F = 2 pi R W(D), W the energy per area between two planes:
    constant potential (Hogg, Healy & Fuerstenau, Trans. Faraday Soc. 62 (1966) 1638):
      W = (eps eps0 kappa / 2) [2 psi1 psi2 csch(kappa D) - (psi1^2 + psi2^2)(coth(kappa D) - 1)];
    constant charge (Wiese & Healy, Trans. Faraday Soc. 66 (1970) 490; Usui 1984):
      the same with + before the second term;
    linear superposition with the non-linear Gouy-Chapman potentials (Bell, Levine &
    McCartney, J. Colloid Interface Sci. 33 (1970) 335; Gregory 1975):
      F = 64 pi eps eps0 R (kT/e)^2 tanh(e psi1 / 4kT) tanh(e psi2 / 4kT) kappa exp(-kappa D).
    The diffuse layers start at the Stern planes, STERN_M outside each surface (Stern 1924;
    Israelachvili ch. 14), so the planes of charge are D + 2 STERN_M apart: without it the
    constant-charge force diverges at contact."""
    eps = EPS_WATER * EPS0
    kappa = 1.0 / lam
    x = kappa * (max(d, D0) + 2.0 * STERN_M)
    if form == "lsa":
        vt = KB * TEMPERATURE / QE
        return (64.0 * math.pi * eps * radius * vt * vt * math.tanh(psi1 / (4 * vt)) * math.tanh(psi2 / (4 * vt))
                * kappa * math.exp(-x))
    if x > 300.0:
        return 0.0
    csch = 1.0 / math.sinh(x)
    coth_m1 = math.exp(-x) / math.sinh(x)   # coth(x) - 1 = e^-x / sinh(x)
    sign = -1.0 if form == "constant_potential" else 1.0
    w = 0.5 * eps * kappa * (2.0 * psi1 * psi2 * csch + sign * (psi1 * psi1 + psi2 * psi2) * coth_m1)
    return 2.0 * math.pi * radius * w


def capillary_force(d, radius, p):
    """Attractive meniscus force (negative) at separation d >= D0; 0 beyond rupture.
    constant_volume: Rabinovich et al., Langmuir 21 (2005) 10992, eq. 9 (sphere-plane,
      equal contact angles): F = -2 pi R gamma (2 cos theta) [1 - 1/sqrt(1 + 2V/(pi R D^2))],
      rupture at (1 + theta/2) V^(1/3) (Lian, Thornton & Adams, J. Colloid Interface Sci. 161
      (1993) 138);
    kelvin: meniscus of constant Kelvin radius r_K = 0.54 nm / ln(100/RH) (Kelvin equation
      for water at 20 C), Laplace pressure over the wetted area for r_K << R
      (Butt & Kappl, Adv. Colloid Interface Sci. 146 (2009) 48, eq. 33):
      F = -4 pi R gamma cos theta (1 - D / (2 r_K cos theta)), zero beyond 2 r_K cos theta;
    exponential / linear: empirical decays of an amplitude F0 to a rupture distance."""
    x = max(d, D0)
    if x >= p["rupture_m"]:
        return 0.0
    form = p["form"]
    if form == "constant_volume":
        cth = math.cos(p["theta"])
        return -4.0 * math.pi * radius * GAMMA_WATER * cth * (
            1.0 - 1.0 / math.sqrt(1.0 + 2.0 * p["volume_m3"] / (math.pi * radius * x * x)))
    if form == "kelvin":
        cth = math.cos(p["theta"])
        return -4.0 * math.pi * radius * GAMMA_WATER * cth * (1.0 - x / p["rupture_m"])
    if form == "exponential":
        return -p["f0_N"] * math.exp(-(x - D0) / p["decay_m"])
    return -p["f0_N"] * (1.0 - (x - D0) / (p["rupture_m"] - D0))   # linear


def lubrication_coefficient(d, radius, slip):
    """Drag coefficient of a sphere approaching a plane: Reynolds lubrication 6 pi eta R^2 / D
    (Reynolds 1886; Brenner 1961 near field) times the slip correction of Vinogradova,
    Langmuir 11 (1995) 2213: f* = (D / 3b) [(1 + D / 6b) ln(1 + 6b / D) - 1], plus the Stokes
    far-field term 6 pi eta R."""
    f_star = 1.0
    if slip > 0.0:
        u = d / (3.0 * slip)
        f_star = u * ((1.0 + d / (6.0 * slip)) * math.log(1.0 + 6.0 * slip / d) - 1.0)
    return 6.0 * math.pi * ETA_WATER * radius * (radius / d * f_star + 1.0)


# --------------------------------------------------------------------------------------
# Force laws on a separation grid
# --------------------------------------------------------------------------------------


def separation_grid(d_min, d_max):
    """Ascending separations: 2 pm steps through contact and the first 30 nm, coarser after."""
    grid, d = [], d_min
    while d < d_max:
        grid.append(d)
        gap = d - D0
        d += 2e-12 if gap < 30e-9 else (2e-11 if gap < 200e-9 else 2e-10)
    grid.append(d_max)
    return grid


def jkr_branch(radius, e_star, w, delta_max, a_stop):
    """JKR contact nodes (D, F), ascending D, from delta_max down to the contact radius
    a_stop (Johnson, Kendall & Roberts 1971, parametric in a)."""
    nodes = []
    a_hi = (radius * delta_max) ** 0.5 * 1.5
    n = 6000
    for i in range(n + 1):
        a = a_hi - (a_hi - a_stop) * i / n
        delta = a * a / radius - math.sqrt(2.0 * math.pi * w * a / e_star)
        f = 4.0 * e_star * a ** 3 / (3.0 * radius) - math.sqrt(8.0 * math.pi * w * e_star * a ** 3)
        if delta <= delta_max:
            nodes.append((D0 - delta, f))
    return nodes


class Law:
    """A force law as (D, F) nodes ascending in D, with breaks (index i: no continuity
    between node i-1 and node i)."""

    def __init__(self, nodes, breaks):
        self.d = [n[0] for n in nodes]
        self.f = [n[1] for n in nodes]
        self.breaks = set(breaks)


def build_laws(c):
    """Approach and retract laws for curve spec c (base physics plus its hidden effects)."""
    radius, hamaker, e_star, k = c["R"], c["A"], c["E_true"], c["k"]
    eff = c["effects"]
    asp = eff.get("asperity")

    def vdw(d):
        x = max(d, D0)
        if asp and asp["form"] == "single":
            return vdw_asperity(x, hamaker, radius, asp["r_m"])
        if asp and asp["form"] == "rms":
            return vdw_rms(x, hamaker, radius, asp["rms_m"], asp["wavelength_m"])
        return vdw_smooth(x, hamaker, radius)

    def extra(d, segment, in_contact):
        f = 0.0
        if "double_layer" in eff:
            p = eff["double_layer"]
            f += dl_force(d, radius, p["psi1_V"], p["psi2_V"], p["debye_m"], p["form"])
        if "capillary" in eff and (segment == "retract" or in_contact):
            f += capillary_force(d, radius, eff["capillary"])
        if "hydrodynamic_drag" in eff:
            p = eff["hydrodynamic_drag"]
            coeff = p.get("body_Ns_per_m", 0.0)
            if not in_contact and p.get("sphere", False):
                # the lubrication gap is cut at a hydrodynamic offset (roughness, the
                # "shifted plane" of Vinogradova & Yakubov, Langmuir 19 (2003) 1227): the
                # quasi-static tip moves at the piezo speed, which holds only while the drag
                # stays small against k times the travel
                coeff += lubrication_coefficient(max(d, p["offset_m"]), radius, p.get("slip_m", 0.0))
            f += coeff * c["v"] * (1.0 if segment == "approach" else -1.0)
        return f

    r_contact = radius
    if asp and asp["form"] == "single":
        r_contact = asp["r_m"] * radius / (asp["r_m"] + radius)
    lam = maugis_lambda(r_contact, hamaker, e_star)
    c["contact_model"] = "JKR" if lam > 1.0 else "DMT"
    c["maugis_lambda"] = lam
    f_adh = vdw(D0)
    delta_max = c["delta_max"]
    far = separation_grid(D0, c["h_max"] + 50e-9)
    laws = {}
    for segment in ("approach", "retract"):
        nodes, breaks = [], []
        if c["contact_model"] == "DMT":
            for d in separation_grid(D0 - delta_max, D0)[:-1]:
                dl = D0 - d
                nodes.append((d, 4.0 / 3.0 * e_star * math.sqrt(r_contact) * dl ** 1.5 + f_adh))
        else:
            w = hamaker / (12.0 * math.pi * D0 * D0)
            a0 = (2.0 * math.pi * w * r_contact ** 2 / e_star) ** (1.0 / 3.0)
            a_min = (math.pi * w * r_contact ** 2 / (8.0 * e_star)) ** (1.0 / 3.0)
            nodes = jkr_branch(r_contact, e_star, w, delta_max, a0 if segment == "approach" else a_min)
        nodes = [(d, f + extra(d, segment, True)) for d, f in nodes]
        d_last = nodes[-1][0]
        breaks.append(len(nodes))
        nodes += [(d, vdw(d) + extra(d, segment, False)) for d in far if d > max(d_last, D0)]
        if "capillary" in eff and segment == "retract":
            r = eff["capillary"]["rupture_m"]
            breaks += [i for i in range(1, len(nodes)) if nodes[i - 1][0] < r <= nodes[i][0]]
        laws[segment] = Law(nodes, breaks)
    return laws


# --------------------------------------------------------------------------------------
# Quasi-static equilibrium with snap-in / snap-off
# --------------------------------------------------------------------------------------


class Branches:
    """Stable pieces of h(D) = D - F(D)/k (h rising with D: dh/dD > 0)."""

    def __init__(self, law, k):
        self.law = law
        self.h = [d - f / k for d, f in zip(law.d, law.f)]
        self.pieces = []
        start = 0
        for i in range(1, len(self.h)):
            if self.h[i] <= self.h[i - 1] or i in law.breaks:
                if i - 1 > start:
                    self.pieces.append((start, i - 1))
                start = i
        if len(self.h) - 1 > start:
            self.pieces.append((start, len(self.h) - 1))

    def contains(self, p, h):
        i0, i1 = self.pieces[p]
        return self.h[i0] <= h <= self.h[i1]

    def solve(self, p, h):
        """Force on piece p at undeflected height h (linear interpolation in h)."""
        lo, hi = self.pieces[p]
        h_arr = self.h
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if h_arr[mid] <= h:
                lo = mid
            else:
                hi = mid
        t = (h - h_arr[lo]) / (h_arr[hi] - h_arr[lo]) if h_arr[hi] > h_arr[lo] else 0.0
        return self.law.f[lo] + t * (self.law.f[hi] - self.law.f[lo]), \
            self.law.d[lo] + t * (self.law.d[hi] - self.law.d[lo])

    def nearest(self, h, d_ref, direction):
        """Piece holding h next to separation d_ref in the direction of motion (-1 inward,
        +1 outward, 0 either)."""
        best, best_dist = None, None
        for p, (i0, i1) in enumerate(self.pieces):
            if not self.contains(p, h):
                continue
            mid = 0.5 * (self.law.d[i0] + self.law.d[i1])
            if direction < 0 and self.law.d[i0] > d_ref:
                continue
            if direction > 0 and self.law.d[i1] < d_ref:
                continue
            dist = abs(mid - d_ref)
            if best is None or dist < best_dist:
                best, best_dist = p, dist
        return best


def track(branches, hs, p_start, direction):
    """Forces along the heights hs, following piece p_start, jumping where it ends."""
    out, p = [], p_start
    d_now = None
    for h in hs:
        if p is None or not branches.contains(p, h):
            p = branches.nearest(h, d_now if d_now is not None else 0.0, direction)
            if p is None:
                raise RuntimeError("no stable equilibrium at h = %.4g m (grid too short)" % h)
        f, d_now = branches.solve(p, h)
        out.append((f, d_now))
    return out


def trigger_height(branches, k, deflection):
    """Height h at which the innermost piece reaches deflection (the approach trigger)."""
    i0, i1 = branches.pieces[0]
    target = k * deflection
    for i in range(i0, i1 + 1):
        if branches.law.f[i] <= target:
            return branches.h[i]
    raise RuntimeError("trigger not reached inside the contact grid")


# --------------------------------------------------------------------------------------
# Curve assembly
# --------------------------------------------------------------------------------------


def ar1_noise(n, sigma, phi, rng):
    e, out = 0.0, []
    s = sigma * math.sqrt(1.0 - phi * phi)
    e = rng.gauss(0.0, sigma)
    for _ in range(n):
        out.append(e)
        e = phi * e + s * rng.gauss(0.0, 1.0)
    return out


def artefacts(z, t, eff):
    """Measurement artefacts added to the deflection (m): virtual deflection (linear in z,
    optical interference ripple of period ~ half the laser wavelength; Jaschke & Butt,
    Rev. Sci. Instrum. 66 (1995) 1258) and thermal drift (constant rate or exponential
    settling)."""
    a = 0.0
    vd = eff.get("virtual_deflection")
    if vd:
        a += vd.get("slope", 0.0) * z
        if vd.get("ripple_m", 0.0) > 0.0:
            a += vd["ripple_m"] * math.sin(2.0 * math.pi * z / vd["period_m"] + vd["phase"])
    dr = eff.get("thermal_drift")
    if dr:
        if dr["form"] == "constant":
            a += dr["rate_m_per_s"] * t
        else:
            a += dr["amplitude_m"] * (1.0 - math.exp(-t / dr["tau_s"]))
    return a


def make_curve(c, rng, h_trig=None):
    """Rows (segment, z_m, deflection_m) of curve spec c, and the trigger height. The
    approach ends where the deflection reaches the set-point, unless h_trig is given."""
    k, n = c["k"], c["n"]
    c["delta_max"] = c["setpoint_m"] * 8.0 if c["E_true"] < 5e9 else 6e-9
    fixed = h_trig is not None
    while True:
        c["h_max"] = c["start_gap"] + 10e-9
        laws = build_laws(c)
        app, ret = Branches(laws["approach"], k), Branches(laws["retract"], k)
        if not fixed:
            h_trig = trigger_height(app, k, c["setpoint_m"])
        hs = [c["start_gap"] - (c["start_gap"] - h_trig) * i / (n - 1) for i in range(n)]
        pa = app.nearest(hs[0], 1.0, 0)
        a_res = track(app, hs, pa, -1)
        hs_r = list(reversed(hs))
        pr = ret.nearest(hs_r[0], a_res[-1][1], 0)
        r_res = track(ret, hs_r, pr, +1)
        # as an operator would: the tip is free (> 5 nm from the surface) over at least
        # half of the retract, so its baseline is measured after the pull-off
        if fixed or sum(1 for _, d in r_res if d > D0 + 5e-9) >= 0.5 * n:
            break
        c["start_gap"] *= 1.6
        # and a longer ramp gets a higher trigger, so the contact stays >= 10 % of the approach
        c["setpoint_m"] = max(c["setpoint_m"], 0.1 * c["start_gap"])
        c["delta_max"] = c["setpoint_m"] * 8.0 if c["E_true"] < 5e9 else 6e-9
    z_s = c["z0"] + c["start_gap"]
    dz = (c["start_gap"] - h_trig) / (n - 1)
    noise = ar1_noise(2 * n, c["noise_m"], c["phi"], rng)
    rows = []
    for seg, hlist, res in (("approach", hs, a_res), ("retract", hs_r, r_res)):
        for i, (h, (f, _)) in enumerate(zip(hlist, res)):
            z = z_s - h
            travel = (z - c["z0"]) if seg == "approach" else (n - 1) * dz + (z_s - h_trig - z)
            t = travel / c["v"]
            j = len(rows)
            defl = f / k + artefacts(z, t, c["effects"]) + c["offset_m"] + noise[j]
            rows.append((seg, z, defl))
    return rows, h_trig


def effect_signal(c, h_trig, name):
    """RMS and largest |deflection| difference (m) between the curve and the same curve
    without its hidden effect `name` (the other effects kept), both noise-free, on the same
    z samples, a constant offset taken out: how visible that effect is against the noise."""
    clean = dict(c, noise_m=0.0)
    rest = {k: v for k, v in c["effects"].items() if k != name}
    bare = dict(clean, effects=rest)
    if name == "contact_compliance":
        bare["E_true"] = c["E_star_stated"]
    a, _ = make_curve(clean, random.Random(0), h_trig)
    b, _ = make_curve(bare, random.Random(0), h_trig)
    diff = [(ra[2] - rb[2]) for ra, rb in zip(a, b)]
    mean = sum(diff) / len(diff)      # a constant offset is no signal (every fit has one)
    dev = [x - mean for x in diff]
    return math.sqrt(sum(x * x for x in dev) / len(dev)), max(abs(x) for x in dev)


def write_csv(path, c, rows):
    env = c["environment"]
    lines = [
        "# afm-curve: 1",
        "# spring_constant: %.6g N/m" % c["k"],
        "# tip_radius: %.3f nm" % (c["R"] * 1e9),
        "# hamaker: %.6g J" % c["A"],
        "# cutoff_distance: 0.165 nm",
        "# youngs_modulus: %.6g GPa" % (c["E_sample_stated"] / 1e9),
        "# poisson_ratio: %.6g" % c["nu_sample"],
        "# probe_youngs_modulus: %.6g GPa" % (c["E_probe"] / 1e9),
        "# probe_poisson_ratio: %.6g" % c["nu_probe"],
        "# velocity: %.6g um/s" % (c["v"] * 1e6),
        "# environment: %s" % env,
        "# probe: %s" % c["probe"],
        "# sample: sample",
    ]
    if env == "air":
        lines.append("# humidity: %.6g %%" % c["humidity"])
    else:
        lines.append("# ionic_strength: %.6g mM" % (c["ionic_M"] * 1e3))
    lines.append("segment,z_nm,deflection_nm")
    for seg, z, d in rows:
        lines.append("%s,%.5f,%.6f" % (seg, z * 1e9, d * 1e9))
    with open(path, "w", encoding="ascii") as fh:
        fh.write("\n".join(lines) + "\n")


# --------------------------------------------------------------------------------------
# The catalogue: controls, single effects (several forms each) and pairs
# --------------------------------------------------------------------------------------

def log_uniform(rng, lo, hi):
    return math.exp(rng.uniform(math.log(lo), math.log(hi)))


def base_spec(rng, setup, n):
    """Base curve: probe, cantilever, medium and scan, as a user's metadata would state them."""
    c = {"setup": setup, "n": n, "effects": {}, "forms": {}}
    if setup.startswith("sharp"):
        c.update(k=rng.uniform(0.06, 0.3), R=rng.uniform(15e-9, 45e-9), probe="Si3N4",
                 E_probe=280e9, nu_probe=0.2, start_gap=rng.uniform(150e-9, 350e-9),
                 setpoint_m=rng.uniform(15e-9, 45e-9), noise_m=rng.uniform(0.02e-9, 0.07e-9))
    else:
        c.update(k=rng.uniform(0.3, 2.0), R=rng.uniform(2e-6, 10e-6), probe="silica_sphere",
                 E_probe=72e9, nu_probe=0.17, start_gap=rng.uniform(200e-9, 400e-9),
                 setpoint_m=rng.uniform(15e-9, 40e-9), noise_m=rng.uniform(0.04e-9, 0.12e-9))
    c["environment"] = "water" if setup.endswith("water") else "air"
    if c["environment"] == "air":
        c["A"] = rng.uniform(5e-20, 1.2e-19) if setup.startswith("sharp") else rng.uniform(2e-21, 8e-21)
        c["humidity"] = round(rng.uniform(30.0, 60.0))
    else:
        c["A"] = rng.uniform(0.6e-20, 2.5e-20) if setup.startswith("sharp") else rng.uniform(0.5e-21, 3e-21)
        c["ionic_M"] = round(log_uniform(rng, 0.3e-3, 5e-3), 5)
    c["E_sample_stated"] = rng.uniform(30e9, 150e9)
    c["nu_sample"] = rng.choice([0.17, 0.22, 0.25, 0.3])
    c["E_true"] = reduced_modulus(c["E_sample_stated"], c["nu_sample"], c["E_probe"], c["nu_probe"])
    c["E_star_stated"] = c["E_true"]
    c["v"] = rng.choice([0.5e-6, 1e-6, 1e-6, 2e-6])
    c["phi"] = rng.uniform(0.3, 0.85)
    c["z0"] = rng.uniform(-300e-9, 300e-9)
    c["offset_m"] = rng.uniform(-5e-9, 5e-9)
    return c


def add_effect(c, name, form, rng):
    """Hidden effect `name` in `form`, parameters drawn from physically usual ranges."""
    e = c["effects"]
    c["forms"][name] = form
    if name == "capillary":
        theta = math.radians(rng.uniform(10.0, 50.0))
        f_vdw = abs(vdw_smooth(D0, c["A"], c["R"]))
        if form == "constant_volume":
            rupture = rng.uniform(5e-9, 15e-9)
            e[name] = {"form": form, "theta": theta, "rupture_m": rupture,
                       "volume_m3": (rupture / (1.0 + theta / 2.0)) ** 3}
        elif form == "kelvin":
            c["humidity"] = round(rng.uniform(55.0, 85.0))
            r_k = 0.54e-9 / math.log(100.0 / c["humidity"])
            e[name] = {"form": form, "theta": theta, "kelvin_radius_m": r_k,
                       "rupture_m": 2.0 * r_k * math.cos(theta)}
        elif form == "exponential":
            decay = rng.uniform(2e-9, 8e-9)
            e[name] = {"form": form, "f0_N": rng.uniform(0.3, 1.0) * f_vdw, "decay_m": decay,
                       "rupture_m": decay * rng.uniform(3.0, 6.0)}
        else:
            e[name] = {"form": "linear", "f0_N": rng.uniform(0.3, 1.0) * f_vdw,
                       "rupture_m": rng.uniform(5e-9, 25e-9)}
    elif name == "double_layer":
        lam = debye_length(c["ionic_M"])
        if form.endswith("free_debye"):
            lam *= rng.choice([rng.uniform(0.45, 0.75), rng.uniform(1.4, 2.2)])
        psi1, psi2 = rng.uniform(0.04, 0.1), rng.uniform(0.03, 0.09)
        if "attractive" in form:
            psi2 = -psi2
        law = form.split("+")[0]
        e[name] = {"form": law, "psi1_V": psi1, "psi2_V": psi2, "debye_m": lam,
                   "debye_tied": not form.endswith("free_debye")}
    elif name == "asperity":
        if form == "single":
            frac = rng.uniform(0.08, 0.3) if c["R"] < 1e-6 else rng.uniform(0.004, 0.03)
            e[name] = {"form": form, "r_m": frac * c["R"]}
        else:
            e[name] = {"form": "rms", "rms_m": rng.uniform(0.5e-9, 3e-9),
                       "wavelength_m": rng.uniform(30e-9, 300e-9)}
    elif name == "contact_compliance":
        # soft enough for the JKR limit (lambda >= 5), so no curve falls in the
        # Maugis-Dugdale band where neither limit is accurate
        lam_ref = maugis_lambda(c["R"], c["A"], 1e8)
        e_max = min(300e6, 1e8 * (lam_ref / 5.0) ** 1.5)
        c["E_true"] = log_uniform(rng, 10e6, max(e_max, 12e6))
        e[name] = {"form": "soft", "E_star_Pa": c["E_true"]}
    elif name == "hydrodynamic_drag":
        c["v"] = rng.uniform(10e-6, 50e-6)
        p = {"form": form}
        if form in ("body", "body+sphere"):
            p["body_Ns_per_m"] = log_uniform(rng, 3e-6, 2e-5)
        if form in ("sphere", "body+sphere"):
            p.update(sphere=True, offset_m=rng.uniform(3e-9, 10e-9),
                     slip_m=rng.choice([0.0, rng.uniform(2e-9, 20e-9)]))
        e[name] = p
    elif name == "virtual_deflection":
        p = {"form": form}
        if form in ("linear", "linear+ripple"):
            p["slope"] = rng.choice([-1.0, 1.0]) * rng.uniform(0.003, 0.02)
        if form in ("ripple", "linear+ripple"):
            p.update(ripple_m=rng.uniform(0.2e-9, 0.8e-9), period_m=rng.uniform(300e-9, 350e-9),
                     phase=rng.uniform(0.0, 2.0 * math.pi))
        e[name] = p
    elif name == "thermal_drift":
        total_s = 2.0 * c["start_gap"] / c["v"]
        if form == "constant":
            e[name] = {"form": form,
                       "rate_m_per_s": rng.choice([-1.0, 1.0]) * rng.uniform(1.5e-9, 5e-9) / total_s}
        else:
            e[name] = {"form": "exponential", "amplitude_m": rng.choice([-1.0, 1.0]) * rng.uniform(1.5e-9, 5e-9),
                       "tau_s": rng.uniform(0.2, 1.0) * total_s}


# (name, setup, [(effect, form), ...])
CATALOGUE = [
    ("i_ctrl_air_1", "sharp_air", []),
    ("i_ctrl_air_2", "sharp_air", []),
    ("i_ctrl_water_1", "sharp_water", []),
    ("i_ctrl_water_2", "sharp_water", []),
    ("i_ctrl_particle_air", "particle_air", []),
    ("i_ctrl_particle_water", "particle_water", []),
    ("i_cap_volume", "sharp_air", [("capillary", "constant_volume")]),
    ("i_cap_kelvin", "sharp_air", [("capillary", "kelvin")]),
    ("i_cap_exponential", "sharp_air", [("capillary", "exponential")]),
    ("i_cap_linear_particle", "particle_air", [("capillary", "linear")]),
    ("i_dl_potential", "sharp_water", [("double_layer", "constant_potential")]),
    ("i_dl_charge", "sharp_water", [("double_layer", "constant_charge")]),
    ("i_dl_lsa_attractive", "sharp_water", [("double_layer", "lsa+attractive")]),
    ("i_dl_free_debye", "sharp_water", [("double_layer", "constant_potential+free_debye")]),
    ("i_asp_single_particle", "particle_air", [("asperity", "single")]),
    ("i_asp_single_sharp", "sharp_air", [("asperity", "single")]),
    ("i_asp_rms_particle", "particle_air", [("asperity", "rms")]),
    ("i_soft_air", "sharp_air", [("contact_compliance", "soft")]),
    ("i_soft_water", "sharp_water", [("contact_compliance", "soft")]),
    ("i_drag_body", "sharp_water", [("hydrodynamic_drag", "body")]),
    ("i_drag_sphere", "particle_water", [("hydrodynamic_drag", "sphere")]),
    ("i_drag_body_sphere", "particle_water", [("hydrodynamic_drag", "body+sphere")]),
    ("i_vd_linear", "sharp_air", [("virtual_deflection", "linear")]),
    ("i_vd_ripple", "sharp_water", [("virtual_deflection", "ripple")]),
    ("i_drift_constant", "sharp_air", [("thermal_drift", "constant")]),
    ("i_drift_exponential", "sharp_water", [("thermal_drift", "exponential")]),
    ("i_pair_cap_vd", "sharp_air", [("capillary", "constant_volume"), ("virtual_deflection", "linear")]),
    ("i_pair_cap_drift", "sharp_air", [("capillary", "exponential"), ("thermal_drift", "constant")]),
    ("i_pair_dl_drag", "sharp_water", [("double_layer", "constant_charge"), ("hydrodynamic_drag", "body")]),
    ("i_pair_dl_vd", "sharp_water", [("double_layer", "lsa"), ("virtual_deflection", "linear+ripple")]),
    ("i_pair_asp_drift", "particle_air", [("asperity", "single"), ("thermal_drift", "exponential")]),
    ("i_pair_soft_vd", "sharp_air", [("contact_compliance", "soft"), ("virtual_deflection", "linear")]),
    ("i_pair_soft_dl", "sharp_water", [("contact_compliance", "soft"), ("double_layer", "constant_potential")]),
    ("i_pair_drag_drift", "particle_water", [("hydrodynamic_drag", "sphere"), ("thermal_drift", "constant")]),
]

POINTS = [500, 700, 1000, 1400, 2000, 4096]
# A hidden effect must be visible in the data, or no analysis could be asked to name it:
# noise-free, the curve with it differs from the curve without it (the other effects of a
# pair kept; same z samples; a constant offset taken out) by >= 1 noise sigma RMS and >= 10 sigma somewhere. A draw that
# fails is drawn again (the criterion looks at the data only, never at a diagnosis).
MIN_SIGNAL_RMS, MIN_SIGNAL_MAX, MAX_DRAWS = 1.0, 10.0, 30


def generate(outdir, seed, subset=None, controls_only=False):
    os.makedirs(outdir, exist_ok=True)
    truth = {}
    picked = range(len(CATALOGUE))
    if subset is not None and subset < len(CATALOGUE):   # evenly spread: controls, singles, pairs
        picked = sorted({round(i * (len(CATALOGUE) - 1) / max(subset - 1, 1)) for i in range(subset)})
    if controls_only:   # the entries without a hidden effect (bench/diagnose_false_alarm.py)
        picked = [i for i in picked if not CATALOGUE[i][2]]
    for index in picked:
        name, setup, effects = CATALOGUE[index]
        rng = random.Random(seed * 1000 + index)
        base = base_spec(rng, setup, rng.choice(POINTS))
        for _ in range(MAX_DRAWS):
            c = dict(base, effects={}, forms={})
            for effect, form in effects:
                add_effect(c, effect, form, rng)
            rows, h_trig = make_curve(c, random.Random(seed * 1000 + index + 500000))
            signal = {e: effect_signal(c, h_trig, e) for e, _ in effects}
            if all(r >= MIN_SIGNAL_RMS * c["noise_m"] and m >= MIN_SIGNAL_MAX * c["noise_m"]
                   for r, m in signal.values()):
                break
        else:
            raise RuntimeError("%s: no visible draw of its effects in %d tries" % (name, MAX_DRAWS))
        fname = name + ".csv"
        write_csv(os.path.join(outdir, fname), c, rows)
        truth[fname] = {
            "expect": sorted(e for e, _ in effects),
            "forms": c["forms"],
            "effects": c["effects"],
            "base": {"k": c["k"], "R": c["R"], "A": c["A"], "E_star": c["E_star_stated"],
                     "E_star_true": c["E_true"], "contact_model": c["contact_model"],
                     "maugis_lambda": c["maugis_lambda"],
                     "points_per_segment": c["n"], "noise_m": c["noise_m"], "ar1_phi": c["phi"]},
            "signal_over_noise": {e: {"rms": r / c["noise_m"], "max": m / c["noise_m"]}
                                  for e, (r, m) in signal.items()},
        }
    with open(os.path.join(outdir, "truth.json"), "w", encoding="ascii") as fh:
        json.dump(truth, fh, indent=1, sort_keys=True)
    return truth


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("outdir")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--subset", type=int, default=None, help="N curves spread evenly over the catalogue")
    a = ap.parse_args()
    truth = generate(a.outdir, a.seed, a.subset)
    print("wrote %d curves and truth.json to %s" % (len(truth), a.outdir))


if __name__ == "__main__":
    main()
