#!/usr/bin/env python3
"""ARGoS reference runs read as the paper's figures draw them (the drawn
reading of docs/VALIDATION.md §2.1, which `roost report` applies to roost's
own runs):

    python3 scripts/argos/drawn.py tests/data/argos/I-N20-rho0.jsonl tests/data/argos/I-N20-rho0.2.jsonl

For each file (one condition, one run per line after its set-up line):

- the runs a figure-4 count takes: a colour's share of at least 0.9, as
  the authors' script counts a share into its top range [0.9, 1.1), per
  colour;
- the notched box plot of Φ_b as matplotlib's `boxplot(sym='',
  notch=True)` draws it (linear quartiles, whiskers to the last run within
  1.5 IQR, notch median ± 1.57 IQR/√n, fliers hidden), its lowest drawn
  point, and whether it is at the top (≥ 0.9);
- the probability that a figure of 200 runs like these draws the box at
  the top: a Bayesian bootstrap (Dirichlet(1, …, 1) weights on the runs,
  200 draws, 2,000 replicates, seed 1), as roost's calibration estimates
  it.

Standard library only."""

import json
import math
import random
import sys

REPLICATES = 2000


def quantile(s, p):
    """Type 7 (linear) quantile of sorted values."""
    h = (len(s) - 1) * p
    lo = math.floor(h)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (h - lo) * (s[hi] - s[lo])


def lowest_drawn(values):
    s = sorted(values)
    q1, med, q3 = quantile(s, 0.25), quantile(s, 0.5), quantile(s, 0.75)
    iqr = q3 - q1
    whisker = next(x for x in s if x >= q1 - 1.5 * iqr)
    notch = med - 1.57 * iqr / math.sqrt(len(s))
    return min(whisker, notch), (q1, med, q3, whisker, notch)


def at_top(y):
    return y >= 0.9 - 1e-9


def drawn_probability(values, runs=200, seed=1):
    rng = random.Random(seed)
    hits = 0
    for _ in range(REPLICATES):
        cumulative, total = [], 0.0
        for _ in values:
            total += -math.log(1.0 - rng.random())
            cumulative.append(total)
        sample = []
        for _ in range(runs):
            u = rng.random() * total
            lo, hi = 0, len(cumulative) - 1
            while lo < hi:
                mid = (lo + hi) // 2
                if cumulative[mid] <= u:
                    lo = mid + 1
                else:
                    hi = mid
            sample.append(values[lo])
        if at_top(lowest_drawn(sample)[0]):
            hits += 1
    return (hits + 0.5) / (REPLICATES + 1)


def read(path):
    with open(path) as f:
        lines = [json.loads(line) for line in f if line.strip()]
    setup = lines[0].get("setup", {})
    runs = [r for r in lines[1:] if "phi_b" in r]
    return setup, runs


def counted(phi, robots):
    return round(phi * robots) >= 0.9 * robots - 1e-9


def main(paths):
    if not paths:
        sys.exit(__doc__)
    print("condition | runs | ≥ 0.9 black / white | box of Φ_b (Q1, median, Q3, whisker, notch) | lowest drawn | at the top | P(200-run figure at the top)")
    for path in paths:
        setup, runs = read(path)
        n = setup.get("robots")
        if not runs or not n:
            print(f"{path}: no runs or no swarm size in its set-up line", file=sys.stderr)
            continue
        black = sum(counted(r["phi_b"], n) for r in runs)
        white = sum(counted(r["phi_w"], n) for r in runs)
        phis = [r["phi_b"] for r in runs]
        low, (q1, med, q3, whisker, notch) = lowest_drawn(phis)
        p = drawn_probability(phis)
        print(
            f"{path.rsplit('/', 1)[-1]} | {len(runs)} | {black} / {white} | "
            f"{q1:.2f}, {med:.2f}, {q3:.2f}, {whisker:.2f}, {notch:.2f} | {low:.2f} | "
            f"{'yes' if at_top(low) else 'no'} | {p:.2f}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
