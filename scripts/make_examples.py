#!/usr/bin/env python3
"""Writes the small synthetic inputs of data/examples/ (used by the worked examples that
end every `afm ... --help`). Standard library only, fixed seeds: the files are the same on
every machine. Run from the repository root: python3 scripts/make_examples.py

- lateral_line.csv: one trace/retrace line of a lateral-force scan, half loop width 0.12 V,
  offset 0.05 V, Gaussian noise sd 0.01 V (256 points).
- wedge_flat.csv, wedge_slope.csv: the facet forward model of the wedge method (Ogletree,
  Carpick & Salmeron 1996; Varenberg, Etsion & Halperin 2003): mu 0.18, calibration
  35 nN/V, load 40 nN, adhesion 12 nN, facet angle 54.74 deg, noise sd 0.005 V.
- grating_profile.txt: a cross-section of a tip over a sharp grating, a parabola of apex
  radius 25 nm (y = -x^2 / (2 R)), heights in nm, noise sd 0.05 nm.
- probe_scan.txt: a 41 x 41 topography (2 nm pixels, heights in nm) of a probe with two
  paraboloid asperities of radius 30 nm and 20 nm on a gentle dome.
"""
import math
import random
from pathlib import Path

OUT = Path("data/examples")


def lines(path, header, rows):
    with open(path, "w", encoding="ascii", newline="\n") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join("%.6g" % v for v in r) + "\n")


def lateral_line(rng):
    w, off = 0.12, 0.05
    rows = [(off + w + rng.gauss(0, 0.01), off - w + rng.gauss(0, 0.01)) for _ in range(256)]
    lines(OUT / "lateral_line.csv", "trace_V,retrace_V", rows)


def wedge(rng):
    mu, alpha, load, adh = 0.18, 35e-9, 40e-9, 12e-9
    th = math.radians(54.74)
    s, c = math.sin(th), math.cos(th)
    up = (load * s + mu * (load * c + adh)) / (c - mu * s)
    down = (load * s - mu * (load * c + adh)) / (c + mu * s)
    facets = {"wedge_slope.csv": (0.5 * (up - down) / alpha, 0.5 * (up + down) / alpha + 0.07),
              "wedge_flat.csv": (mu * (load + adh) / alpha, 0.07)}
    for name, (w, d) in facets.items():
        rows = [(d + w + rng.gauss(0, 0.005), d - w + rng.gauss(0, 0.005)) for _ in range(128)]
        lines(OUT / name, "trace_V,retrace_V", rows)


def grating_profile(rng):
    radius = 25.0
    with open(OUT / "grating_profile.txt", "w", encoding="ascii", newline="\n") as f:
        f.write("# unit: nm\n")
        for i in range(-40, 41):
            x = 0.25 * i
            f.write("%.4f %.4f\n" % (x, 20.0 - x * x / (2 * radius) + rng.gauss(0, 0.05)))


def probe_scan():
    caps = [(-16.0, 0.0, 30.0, 10.0), (18.0, 6.0, 20.0, 8.0)]  # x, y, radius, apex height (nm)
    with open(OUT / "probe_scan.txt", "w", encoding="ascii", newline="\n") as f:
        f.write("# pixel_size: 2nm\n")
        for iy in range(41):
            row = []
            for ix in range(41):
                x, y = 2.0 * (ix - 20), 2.0 * (iy - 20)
                base = -(x * x + y * y) / 4000.0  # a gentle dome: no flat plateau in the corners
                h = max([base] + [a - ((x - cx) ** 2 + (y - cy) ** 2) / (2 * r) for cx, cy, r, a in caps])
                row.append("%.4f" % h)
            f.write(",".join(row) + "\n")


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rng = random.Random(21)
    lateral_line(rng)
    wedge(rng)
    grating_profile(rng)
    probe_scan()


if __name__ == "__main__":
    main()
