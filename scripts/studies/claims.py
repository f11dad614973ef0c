#!/usr/bin/env python3
"""The tests behind the claims of docs/STUDIES.md, from the cell tables
the study pages write (DIR/report/data/study-cells.csv):

    python3 scripts/studies/claims.py best-of-n/ conflict/ perception-leave/ exploration/

Counts are recovered from each cell's shares and run counts. Shares pooled
over cells get a Wilson 95 % interval; two shares are compared with
Fisher's exact test (two-sided), a share with one half by the exact
binomial test, and restricted mean times (Kaplan-Meier over the run, the
cell table's "± 95 %" read back as a standard error) by a z test on the
mean of the cell differences. Standard library only."""

import csv
import math
import sys
from pathlib import Path

Z95 = 1.959963984540054


def wilson(k, n, z=Z95):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (0.0 if k == 0 else max(0.0, c - h), 1.0 if k == n else min(1.0, c + h))


def share(k, n):
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {100 * k / n:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def ln_choose(n, k):
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def fisher(a, n1, c, n2):
    """Two-sided Fisher p for a/n1 against c/n2 (R's fisher.test)."""
    m1, n = a + c, n1 + n2
    lo, hi = max(0, m1 - n2), min(n1, m1)
    lp = lambda x: ln_choose(n1, x) + ln_choose(n2, m1 - x) - ln_choose(n, m1)
    obs = lp(a)
    return min(1.0, sum(math.exp(lp(x)) for x in range(lo, hi + 1) if lp(x) <= obs + 1e-7))


def binomial_half(k, n):
    """Two-sided exact binomial p of k in n against 1/2."""
    lp = lambda x: ln_choose(n, x) - n * math.log(2)
    obs = lp(k)
    return min(1.0, sum(math.exp(lp(x)) for x in range(n + 1) if lp(x) <= obs + 1e-7))


def fmt_p(p):
    return f"{p:.1e}" if p < 1e-4 else f"{p:.4f}"


def cells(folder):
    path = Path(folder) / "report" / "data" / "study-cells.csv"
    rows = list(csv.reader(path.open()))
    head, out = rows[0], []
    for r in rows[1:]:
        d = {"runs": int(r[head.index("runs")])}
        for i, col in enumerate(head):
            if col.endswith(" (%)"):
                d[col[:-4]] = round(float(r[i] or 0) * d["runs"] / 100)
            elif col.startswith("restricted mean"):
                m, _, half = r[i].partition(" ± ")
                d["rmst"] = (float(m), abs(float(half)) / Z95) if m else None
            elif i < head.index("runs"):
                d[col] = r[i]
        out.append(d)
    return out


def pooled(rows, key):
    return sum(r[key] for r in rows), sum(r["runs"] for r in rows)


def rmst_difference(pairs):
    """Mean over matched cells of the restricted mean difference x − y, s,
    its standard error and z-test p."""
    d = [x["rmst"][0] - y["rmst"][0] for x, y in pairs]
    se = math.sqrt(sum(x["rmst"][1] ** 2 + y["rmst"][1] ** 2 for x, y in pairs)) / len(pairs)
    mean = sum(d) / len(d)
    p = math.erfc(abs(mean / se) / math.sqrt(2)) if se > 0 else float("nan")
    return f"{mean:+.0f} s [{mean - Z95 * se:+.0f}, {mean + Z95 * se:+.0f}], z test p = {fmt_p(p)} ({len(pairs)} cells)"


def best_of_n(folder):
    rows = cells(folder)
    print("(a) best-of-n:", folder)
    by = lambda n, low: [r for r in rows if r["arena"] == f"best-of-{n}" and (float(r["informed"]) <= 0.2) == low]
    for low in (True, False):
        a2, n2 = pooled(by(2, low), "P(black wins)")
        a5, n5 = pooled(by(5, low), "P(black wins)")
        span = "rho_I <= 0.2" if low else "rho_I >= 0.3"
        print(f"  P(black wins), {span}: n = 2 {share(a2, n2)}; n = 5 {share(a5, n5)}; Fisher p = {fmt_p(fisher(a2, n2, a5, n5))}")
    for n in (3, 4, 5):
        pairs = [(x, y) for x in rows if x["arena"] == f"best-of-{n}"
                 for y in rows if y["arena"] == "best-of-2" and y["informed"] == x["informed"]]
        print(f"  restricted mean time, n = {n} minus n = 2, matched rho_I: {rmst_difference(pairs)}")


def conflict(folder):
    rows = cells(folder)
    print("(b) conflict:", folder)
    for n in ("20", "100"):
        at = [r for r in rows if r["robots"] == n]
        a = lambda r: float(r["group.A"])
        b = lambda r: float(r["group.B"])
        sel = [r for r in at if b(r) >= 0.1 - 1e-9]
        k, m = pooled(sel, "P(black wins)")
        ke, _ = pooled(sel, "P(black wins among eligible)")
        print(f"  N = {n}, rho_B >= 0.1: black wins {share(k, m)}; among eligible {share(ke, m)}")
        diag = [r for r in at if abs(a(r) - b(r)) < 1e-9 and a(r) >= 0.2 - 1e-9]
        kb, m = pooled(diag, "P(black wins among eligible)")
        kw, _ = pooled(diag, "P(white wins among eligible)")
        kn, _ = pooled(diag, "P(no consensus)")
        print(f"  N = {n}, rho_A = rho_B >= 0.2: no consensus {share(kn, m)}; among eligible: black {share(kb, m)}, white {share(kw, m)}, neither {share(m - kb - kw, m)}")
        both = [r for r in at if abs(a(r) - b(r)) >= 0.1 - 1e-9 and min(a(r), b(r)) >= 0.1 - 1e-9]
        major = sum(r["P(black wins among eligible)" if a(r) > b(r) else "P(white wins among eligible)"] for r in both)
        minor = sum(r["P(white wins among eligible)" if a(r) > b(r) else "P(black wins among eligible)"] for r in both)
        m = sum(r["runs"] for r in both)
        print(f"  N = {n}, both groups >= 0.1, 0.1 or more apart: the larger group's kind {share(major, m)}, the smaller's {share(minor, m)}; binomial p (of {major + minor} won) = {fmt_p(binomial_half(major, major + minor))}")


def perception_leave(folder):
    rows = cells(folder)
    print("(c) perception x leave:", folder)
    key = "P(two black aggregates ≥ 10 %)"
    for profile in ("paper", "argos-2018"):
        at = [r for r in rows if r["profile"] == profile]
        for axis in ("informed", "controller.n_cap", "controller.b", "rab.range"):
            values = []
            for r in at:
                if r[axis] not in values:
                    values.append(r[axis])
            parts = []
            for v in values:
                k, n = pooled([r for r in at if r[axis] == v], key)
                parts.append(f"{v}: {share(k, n)}")
            k0, n0 = pooled([r for r in at if r[axis] == values[0]], key)
            k1, n1 = pooled([r for r in at if r[axis] == values[-1]], key)
            print(f"  {profile}, {axis}: " + "; ".join(parts) + f"; {values[0]} vs {values[-1]}: Fisher p = {fmt_p(fisher(k0, n0, k1, n1))}")


def exploration(folder):
    rows = cells(folder)
    print("(d) exploration:", folder)
    walks = ["wrapped-cauchy", "correlated", "levy"]
    k0, n0 = pooled([r for r in rows if r["controller.walk"] == walks[0]], "P(black wins)")
    for w in walks:
        k, n = pooled([r for r in rows if r["controller.walk"] == w], "P(black wins)")
        extra = "" if w == walks[0] else f"; against the paper's walk: Fisher p = {fmt_p(fisher(k, n, k0, n0))}"
        print(f"  P(black wins), {w}: {share(k, n)}{extra}")
    for w in walks[1:]:
        pairs = [(x, y) for x in rows if x["controller.walk"] == w
                 for y in rows if y["controller.walk"] == walks[0]
                 and (y["robots"], y["informed"]) == (x["robots"], x["informed"])]
        print(f"  restricted mean time, {w} minus the paper's walk: {rmst_difference(pairs)}")
        for n in ("20", "50", "100"):
            print(f"    N = {n}: {rmst_difference([p for p in pairs if p[0]['robots'] == n])}")


STUDIES = {"best-of-n": best_of_n, "conflict": conflict, "perception-leave": perception_leave, "exploration": exploration}

if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for folder in sys.argv[1:]:
        name = next((s for s in STUDIES if s in Path(folder).resolve().name), None)
        if name is None:
            sys.exit(f"{folder}: expected a folder named after a study ({', '.join(STUDIES)})")
        STUDIES[name](folder)
