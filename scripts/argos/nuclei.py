#!/usr/bin/env python3
"""Nuclei of aggregation, ARGoS against roost: how likely a small aggregate
is to grow to half the swarm, and whether it fails by losing robots or by
not gaining them.

Standard library only. Reads the same per-site count histories as
phases.py (ARGoS raw logs of `harness.py --work DIR`, roost
`--series` files; one sample every 100 ticks) and looks only at the time
before the first aggregate of half the swarm, h = ceil(N/2): the phase
where ARGoS's stalled runs stall (docs/VALIDATION.md §1).

Per run and site, an *excursion* is a stretch of samples with at least one
robot resting on the site. It ends
  - grown      when the site's count reaches h;
  - dissolved  when the count is back at 0;
  - censored   when another site reaches h first, or the run ends.
Per size k = 1 .. h-1 it reports, ARGoS against roost:
  - p_k, the probability that an excursion that reached k grows to h
    (dissolved and grown ones only; the splitting probability of k);
  - the excursions' mean life once they reached k (to their end, censored
    ones included);
  - per sample interval spent at size k (k = 0 included: the rate at
    which an empty site gets its first robot), the robots gained (joins) and lost
    (leaves), per 100 s: the aggregate's birth and death rates. Sampled
    every 10 s, these are net changes per interval, so they undercount
    both when both happen in one interval; both simulators are sampled
    alike.
Differences are roost - ARGoS (ratios roost / ARGoS), with percentile 90 %
intervals from resampling each simulator's runs, and a permutation test of
the runs' labels; both --reps times with a fixed --seed. The pooled line
sums k = --pool (default 2-6): one test of "small nuclei behave alike".

    python3 scripts/argos/nuclei.py --robots 20 \\
        --argos ARGOS_WORK_DIR/run-*.txt --roost ROOST_SERIES_DIR/seed-*.csv
"""

import argparse
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from phases import fmt, read_argos, read_roost, resample_test, seed_of, seed_range, write_text  # noqa: E402


def tally(rows, h):
    """Per-size sums of one run, as a dict of lists indexed by k (0 .. h):
    reached[k] and grown[k] (excursions that reached k, and of those, grown;
    censored excursions excluded), life[k] and lives[k] (samples from
    first reaching k to the excursion's end, and how many excursions),
    time[k], joins[k], leaves[k] (sample intervals spent at k and the robots
    gained and lost over them)."""
    z = lambda: [0] * (h + 1)
    t = dict(reached=z(), grown=z(), life=z(), lives=z(), time=z(), joins=z(), leaves=z())
    counts = [c for tick, c in rows if tick > 0]
    end = next((j for j, c in enumerate(counts) if max(c) >= h), len(counts) - 1)
    sites = len(counts[0])
    for s in range(sites):
        start = None  # sample index where the current excursion began
        first = {}  # size -> sample index it was first reached in this excursion
        for j in range(end + 1):
            c = counts[j][s]
            if j < end:
                d = counts[j + 1][s] - c
                if c < h:
                    t["time"][c] += 1
                    t["joins"][c] += max(d, 0)
                    t["leaves"][c] += max(-d, 0)
            if c > 0 and start is None:
                start = j
            if start is not None:
                for k in range(1, min(c, h - 1) + 1):
                    first.setdefault(k, j)
            outcome = None
            if start is not None:
                if c >= h:
                    outcome = "grown"
                elif c == 0:
                    outcome = "dissolved"
                elif j == end:
                    outcome = "censored"
            if outcome:
                for k, j0 in first.items():
                    t["life"][k] += j - j0
                    t["lives"][k] += 1
                    if outcome != "censored":
                        t["reached"][k] += 1
                        t["grown"][k] += outcome == "grown"
                start, first = None, {}
    return t


def total(runs, key, ks):
    return sum(r[key][k] for r in runs for k in ks)


def ratio(a, b):
    return a / b if b else None


STATS = {  # name: fn(runs, ks) -> value or None
    "p_grow": lambda runs, ks: ratio(total(runs, "grown", ks), total(runs, "reached", ks)),
    "life_s": lambda runs, ks: None if not total(runs, "lives", ks) else
        10 * total(runs, "life", ks) / total(runs, "lives", ks),
    "joins_per_100s": lambda runs, ks: None if not total(runs, "time", ks) else
        10 * total(runs, "joins", ks) / total(runs, "time", ks),
    "leaves_per_100s": lambda runs, ks: None if not total(runs, "time", ks) else
        10 * total(runs, "leaves", ks) / total(runs, "time", ks),
}


def compare(a, r, name, ks, reps, rng, as_ratio):
    """ARGoS's and roost's value, roost - ARGoS (or roost / ARGoS) with its
    90 % interval, and the permutation p (for ratios on the log scale, so
    that the test is symmetric)."""
    fn = STATS[name]

    def value(x, y):
        va, vr = fn(x, ks), fn(y, ks)
        if va is None or vr is None or (as_ratio and (va <= 0 or vr <= 0)):
            return None
        return vr / va if as_ratio else vr - va

    distance = (lambda v: abs(math.log(v))) if as_ratio else abs
    return (fn(a, ks), fn(r, ks)) + resample_test(a, r, value, distance, reps, rng)


def report(a, r, h, reps, seed, pool_ks, title):
    rng = random.Random(seed)
    out = [f"# Nuclei before half the swarm: {title}", "",
           f"ARGoS {len(a)} runs, roost {len(r)} runs; h = {h}; before the first sample with "
           f"{h} or more robots on one site. Intervals: 90 % percentile, {reps} resamples of "
           f"the runs; p: permutation of the runs' labels, {reps} times; seed {seed}.", ""]
    out.append("| size k | reached A / r | p_grow A / r | diff [90 %] | p | life after k, s, A / r | "
               "joins /100 s A / r | leaves /100 s A / r | leaves ratio r/A [90 %] | p |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    rows = [([k], str(k)) for k in range(0, h)]
    rows.append((pool_ks, f"{pool_ks[0]}-{pool_ks[-1]} pooled"))
    for ks, label in rows:
        pa, pr, pd, plo, phi, pp = compare(a, r, "p_grow", ks, reps, rng, False)
        la, lr = STATS["life_s"](a, ks), STATS["life_s"](r, ks)
        ja, jr = STATS["joins_per_100s"](a, ks), STATS["joins_per_100s"](r, ks)
        va, vr, vd, vlo, vhi, vp = compare(a, r, "leaves_per_100s", ks, reps, rng, True)
        out.append(
            f"| {label} | {total(a, 'reached', ks)} / {total(r, 'reached', ks)} | "
            f"{fmt(pa, '.3f')} / {fmt(pr, '.3f')} | {fmt(pd, '+.3f')} [{fmt(plo, '+.3f')}, "
            f"{fmt(phi, '+.3f')}] | {fmt(pp, '.3f')} | {fmt(la, '.0f')} / {fmt(lr, '.0f')} | "
            f"{fmt(ja, '.2f')} / {fmt(jr, '.2f')} | {fmt(va, '.2f')} / {fmt(vr, '.2f')} | "
            f"{fmt(vd, '.2f')} [{fmt(vlo, '.2f')}, {fmt(vhi, '.2f')}] | {fmt(vp, '.3f')} |")
    ja, jr, jd, jlo, jhi, jp = compare(a, r, "joins_per_100s", pool_ks, reps, rng, True)
    out += ["", f"Joins per 100 s at k = {pool_ks[0]}-{pool_ks[-1]}, ratio roost / ARGoS: "
            f"{fmt(jd, '.2f')} [{fmt(jlo, '.2f')}, {fmt(jhi, '.2f')}], p {fmt(jp, '.3f')} "
            f"(ARGoS {fmt(ja, '.2f')}, roost {fmt(jr, '.2f')})."]
    return "\n".join(out) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--argos", nargs="*", default=[], help="ARGoS raw logs (run-SEED.txt)")
    p.add_argument("--roost", nargs="*", default=[], help="roost --series CSV files")
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--sites", type=int, default=2, choices=[2, 3, 4], help="layout of the ARGoS logs' columns")
    p.add_argument("--seeds", help="keep only ARGoS seeds in this range, e.g. 1-40")
    p.add_argument("--pool", default="2-6", help="sizes pooled into one line, LO-HI")
    p.add_argument("--reps", type=int, default=2_000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--title", default="arena I, N = 20")
    p.add_argument("--summary", help="write the table (Markdown) here (default: stdout)")
    args = p.parse_args()
    h = math.ceil(args.robots / 2)
    lo, hi = (int(x) for x in args.pool.split("-"))
    if not 1 <= lo <= hi < h:
        p.error(f"--pool {args.pool}: expected LO-HI with 1 <= LO <= HI < {h} (half of --robots)")
    keep = seed_range(args.seeds)
    a = [tally(read_argos(f, args.robots, args.sites), h) for f in args.argos
         if keep is None or seed_of(f) in keep]
    r = [tally(read_roost(f), h) for f in args.roost]
    if not a or not r:
        p.error("need both --argos and --roost runs")
    text = report(a, r, h, args.reps, args.seed, list(range(lo, hi + 1)), args.title)
    write_text(text, args.summary)


if __name__ == "__main__":
    main()
