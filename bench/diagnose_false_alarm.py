#!/usr/bin/env python3
"""False-alarm rate of `afm diagnose` on control curves (no hidden effect) that libafm did not make.

    bench/diagnose_false_alarm.py [--afm BIN] [--seeds 15-24] [--jobs 2] [--work-dir DIR]
                                  [--false-alarm A]

For each seed, tests/diagnose/independent_gen.py draws its 6 controls (sharp tip in air and
water, colloidal probe in air and water; AR(1) noise, random setups); each is diagnosed
with `afm diagnose FILE --json` and any named effect is a false alarm. Prints the count,
the rate, its 95 % Clopper-Pearson upper bound, and the nominal rate the diagnosis states
(Options::false_alarm, per step). Issue 14 / branch diag14c: the acceptance of an effect is
a likelihood-ratio test at a stated false-alarm rate, and this measures it.
"""

import argparse
import math
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TESTS = os.path.join(HERE, "..", "tests", "diagnose")
sys.path.insert(0, TESTS)
sys.dont_write_bytecode = True
import independent_gen  # noqa: E402
import independent_eval  # noqa: E402


def upper_95(k, n):
    """One-sided 95 % Clopper-Pearson upper bound of a binomial rate (bisection on the tail)."""
    if k >= n:
        return 1.0
    lo, hi = k / n, 1.0
    for _ in range(60):
        p = 0.5 * (lo + hi)
        tail = sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k + 1))
        (lo, hi) = (p, hi) if tail > 0.05 else (lo, p)
    return hi


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--afm", default=os.environ.get("AFM_BIN", "build/bin/afm"))
    ap.add_argument("--seeds", default="15-24", help="a range A-B of generator seeds (6 controls each)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--work-dir", default=None)
    a = ap.parse_args()
    first, last = (int(x) for x in a.seeds.split("-"))
    tmp = None
    if a.work_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="afm_false_alarm_")
        a.work_dir = tmp.name
    rows = []
    for seed in range(first, last + 1):
        folder = os.path.join(a.work_dir, "seed%d" % seed)
        truth = independent_gen.generate(folder, seed, controls_only=True)
        for r in independent_eval.score_set(a.afm, folder, truth, a.jobs):
            r["file"] = "seed%d/%s" % (seed, r["file"])
            rows.append(r)
    summary = independent_eval.report("controls of seeds %d-%d" % (first, last), rows)
    n, fp = summary["controls"], summary["controls_with_named_effect"]
    print("false alarms: %d of %d controls (%.1f %%; 95 %% upper bound %.1f %%)" % (
        fp, n, 100.0 * fp / max(n, 1), 100.0 * upper_95(fp, n)))
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
