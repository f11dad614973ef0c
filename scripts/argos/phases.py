#!/usr/bin/env python3
"""Phases of aggregation, ARGoS against roost: where in the process the two
simulators differ.

Standard library only. Reads, per run, the history of per-site counts
sampled every 100 ticks -- ARGoS raw logs (the authors' loop functions'
output, kept by `harness.py --work DIR`: DIR/run-SEED.txt) and roost series
files (`roost run --series FILE.csv`: tick,phi_b,phi_w,site_0,...) -- and
from the largest count on any site, m(t), computes per run:

  T5, T10, T15, T19  first logged tick with m >= k (for N = 20; in general
                     ceil(N/4), ceil(N/2), ceil(3N/4) and the smallest
                     count > 0.9 N), censored at the run's end (100,000
                     ticks) when never reached;
  breakups           times m falls from >= N/2 to < N/4 (hysteresis: a
                     break-up is counted once, and the next needs m back
                     at >= N/2);
  drops              times m falls from >= N/4 to < N/4 - 2 (hysteresis
                     likewise): lost nuclei, broken-up aggregates included;
  final counts       per site at the last tick, and the final class
                     (> 90 %, 50-90 %, < 50 % of N on one site).

Phases, with Tk* = min(Tk, end), add up exactly to the censored time to
consensus (T19* = D1 + D2 + D3 + D4):

  nucleation    D1 = T5*            (0 -> N/4)
  early growth  D2 = T10* - T5*     (N/4 -> N/2)
  late growth   D3 = T15* - T10*    (N/2 -> 3N/4)
  completion    D4 = T19* - T15*    (3N/4 -> > 90 %)
  (growth       D2 + D3 = T15* - T5*; to half D1 + D2 = T10*;
   half to consensus D3 + D4 = T19* - T10*)

Since every run is censored at the same end, the mean of Tk* is the
Kaplan-Meier restricted mean, and the difference of the restricted mean of
T19 between the simulators splits exactly into the differences of the
phases' means: that is the share of the T19 difference each phase carries.

Per phase it reports, ARGoS against roost:
  - n entering the phase (runs that reached its start) and n completing it;
  - Kaplan-Meier median of the conditional duration (from the phase's start,
    among runs that reached it, censored at the run's end), each simulator,
    and roost - ARGoS with a bootstrap 90 % percentile interval;
  - the mean of D (restricted mean), roost - ARGoS with a bootstrap 90 %
    interval, and a permutation test of that difference (two-sided);
  - a permutation Kolmogorov-Smirnov test on D (exact under the ties that
    censoring makes: the censored values are equal across runs);
  - the share of the T19 restricted-mean difference it accounts for;
  - slower or stalled: runs that entered the phase and never completed it
    (Fisher's exact test), and the mean duration among runs that completed
    it (bootstrap 90 % interval, permutation test).
Plus the break-up and final-state tables with Fisher's exact test.

Bootstraps resample each simulator's runs separately; permutations relabel
the pooled runs; both 10,000 times with a fixed seed (--seed).

    python3 scripts/argos/phases.py --robots 20 --hold 10 \\
        --argos ARGOS_WORK_DIR/run-*.txt \\
        --roost ROOST_SERIES_DIR/seed-*.csv \\
        --csv tests/data/argos/phases-I-N20-rho0.csv --summary summary.md

(ARGOS_WORK_DIR: `harness.py --work`; ROOST_SERIES_DIR: the files of
`roost run --series`, one per seed.)
"""

import argparse
import bisect
import csv
import math
import os
import random
import re
import sys

TICKS = 100_000

# The loop functions' columns (tab separated, every 100 ticks): clock,
# black/N, white/N, white1/N, white2/N, black2/N, black1/N; per-site columns
# in roost's site order per layout (as harness.py).
SITE_COLUMNS = {2: [6, 3], 3: [6, 3, 4], 4: [6, 5, 3, 4]}


def seed_of(path):
    found = re.findall(r"\d+", os.path.basename(path))
    if not found:
        raise SystemExit(f"{path}: no seed number in the file name")
    return int(found[-1])


def seed_range(spec):
    """`--seeds LO-HI` as a range (None: every seed)."""
    if not spec:
        return None
    lo, hi = (int(x) for x in spec.split("-"))
    return range(lo, hi + 1)


def write_text(text, path):
    """The report to `--summary PATH`, or to stdout."""
    if path:
        with open(path, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


def read_argos(path, robots, sites):
    rows = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if fields:
                v = [float(x) for x in fields]
                rows.append((int(v[0]), [int(round(v[c] * robots)) for c in SITE_COLUMNS[sites]]))
    return rows


def read_roost(path):
    rows = []
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        cols = [i for i, h in enumerate(head) if h.startswith("site_")]
        for rec in r:
            if rec:
                rows.append((int(rec[0]), [int(rec[i]) for i in cols]))
    return rows


def thresholds(robots):
    return [math.ceil(robots / 4), math.ceil(robots / 2), math.ceil(3 * robots / 4),
            math.floor(0.9 * robots) + 1]


def run_record(sim, seed, rows, robots, end, hold=1):
    rows = [r for r in rows if r[0] > 0]  # ARGoS logs from tick 100
    if not rows or rows[-1][0] != end:
        raise SystemExit(f"{sim} seed {seed}: log ends at {rows[-1][0] if rows else None}, expected {end}")
    ks = thresholds(robots)
    first = [None] * len(ks)
    half, quarter = ks[1], ks[0]
    up_b = up_d = False
    breakups = drops = 0
    largest = [max(c) for _, c in rows]
    for j, (tick, counts) in enumerate(rows):
        m = largest[j]
        for i, k in enumerate(ks):
            # reached: m >= k at this sample and the next hold - 1 samples
            if first[i] is None and j + hold <= len(rows) and min(largest[j:j + hold]) >= k:
                first[i] = tick
        if m >= half:
            up_b = True
        elif up_b and m < quarter:
            breakups += 1
            up_b = False
        if m >= quarter:
            up_d = True
        elif up_d and m < quarter - 2:
            drops += 1
            up_d = False
    final = rows[-1][1]
    fm = max(final)
    cls = "over90" if fm >= ks[3] else ("half-90" if fm >= half else "under-half")
    return dict(simulator=sim, seed=seed, T=first, breakups=breakups, drops=drops,
                final=final, final_class=cls)


# ---- statistics -------------------------------------------------------------

def km_median(times, events):
    """Kaplan-Meier median (smallest t with S(t) <= 0.5), None if not reached."""
    data = sorted(zip(times, events))
    n = len(data)
    if n == 0:
        return None
    s = 1.0
    i = 0
    at_risk = n
    while i < n:
        t = data[i][0]
        d = c = 0
        while i < n and data[i][0] == t:
            if data[i][1]:
                d += 1
            else:
                c += 1
            i += 1
        if d:
            s *= 1 - d / at_risk
            if s <= 0.5 + 1e-12:
                return t
        at_risk -= d + c
    return None


def mean(x):
    return sum(x) / len(x)


def ks_stat(a, b):
    """Two-sample KS statistic (exact with ties)."""
    sa, sb = sorted(a), sorted(b)
    na, nb = len(sa), len(sb)
    d = 0.0
    for v in set(sa) | set(sb):
        fa = bisect.bisect_right(sa, v) / na
        fb = bisect.bisect_right(sb, v) / nb
        d = max(d, abs(fa - fb))
    return d


def perm_p(a, b, stat, reps, rng):
    obs = stat(a, b)
    pool = list(a) + list(b)
    na = len(a)
    hits = 0
    for _ in range(reps):
        rng.shuffle(pool)
        if stat(pool[:na], pool[na:]) >= obs - 1e-9:
            hits += 1
    return (hits + 1) / (reps + 1)


def pct(sorted_vals, q):
    if not sorted_vals:
        return None
    i = q * (len(sorted_vals) - 1)
    lo = math.floor(i)
    hi = math.ceil(i)
    return sorted_vals[lo] + (sorted_vals[hi] - sorted_vals[lo]) * (i - lo)


def boot_diff(a_items, b_items, fn, reps, rng):
    """Percentile 90 % interval of fn(b*) - fn(a*) (roost - ARGoS); resamples
    whose statistic is undefined are counted as +/- infinity by side."""
    out = []
    na, nb = len(a_items), len(b_items)
    for _ in range(reps):
        a = [a_items[rng.randrange(na)] for _ in range(na)]
        b = [b_items[rng.randrange(nb)] for _ in range(nb)]
        fa, fb = fn(a), fn(b)
        if fa is None and fb is None:
            continue
        if fa is None:
            out.append(-math.inf)
        elif fb is None:
            out.append(math.inf)
        else:
            out.append(fb - fa)
    out.sort()
    return pct(out, 0.05), pct(out, 0.95)


def resample_test(a, r, value, distance, reps, rng):
    """value(ARGoS runs, roost runs) -> a comparison (a difference or a
    ratio), or None where undefined; distance(v): how far v is from no
    difference. Returns the observed value, its percentile 90 % interval
    from resampling each simulator's runs, and the two-sided permutation p
    of the runs' labels (resamples and relabellings where value is None are
    left out)."""
    obs = value(a, r)
    if obs is None:
        return None, None, None, None
    boots = sorted(v for v in (value([a[rng.randrange(len(a))] for _ in a],
                                     [r[rng.randrange(len(r))] for _ in r])
                               for _ in range(reps)) if v is not None)
    pool = list(a) + list(r)
    hits = tried = 0
    for _ in range(reps):
        rng.shuffle(pool)
        v = value(pool[:len(a)], pool[len(a):])
        if v is not None:
            tried += 1
            hits += distance(v) >= distance(obs) - 1e-12
    return obs, pct(boots, 0.05), pct(boots, 0.95), (hits + 1) / (tried + 1)


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def fisher(a, n1, b, n2):
    """Two-sided Fisher exact p for a/n1 against b/n2."""
    k = a + b
    n = n1 + n2
    def pr(x):
        return math.comb(n1, x) * math.comb(n2, k - x) / math.comb(n, k)
    p0 = pr(a)
    lo, hi = max(0, k - n2), min(k, n1)
    return min(1.0, sum(pr(x) for x in range(lo, hi + 1) if pr(x) <= p0 * (1 + 1e-7)))


# ---- phases -----------------------------------------------------------------

PHASES = [  # name, start index (None = tick 0), end index into T
    ("nucleation (0 -> 5)", None, 0),
    ("early growth (5 -> 10)", 0, 1),
    ("late growth (10 -> 15)", 1, 2),
    ("completion (15 -> 19)", 2, 3),
    ("growth (5 -> 15)", 0, 2),
    ("to half (0 -> 10)", None, 1),
    ("half to consensus (10 -> 19)", 1, 3),
    ("consensus T19 (0 -> 19)", None, 3),
]


def censored(T, end):
    return [end if t is None else t for t in T]


def d_value(rec, s, e, end):
    c = censored(rec["T"], end)
    return c[e] - (0 if s is None else c[s])


def conditional(rec, s, e, end):
    """(duration, event) from the phase's start, or None if the run never
    reached the start."""
    T = rec["T"]
    start = 0 if s is None else T[s]
    if start is None:
        return None
    if T[e] is None:
        return (end - start, False)
    return (T[e] - start, True)


def fmt_s(ticks):
    """Ticks to seconds."""
    if ticks is None:
        return "n.r."
    if ticks in (math.inf, -math.inf):
        return "+inf" if ticks > 0 else "-inf"
    return f"{ticks / 10:.0f}"


def analyse(argos, roost, end, reps, seed):
    rng = random.Random(seed)
    lines = []
    table = []
    t19_a = mean([d_value(r, None, 3, end) for r in argos])
    t19_r = mean([d_value(r, None, 3, end) for r in roost])
    t19_diff = t19_r - t19_a
    for name, s, e in PHASES:
        ca = [x for x in (conditional(r, s, e, end) for r in argos) if x]
        cr = [x for x in (conditional(r, s, e, end) for r in roost) if x]
        med = lambda items: km_median([t for t, _ in items], [ev for _, ev in items])
        ma, mr = med(ca), med(cr)
        mlo, mhi = boot_diff(ca, cr, med, reps, rng)
        da = [d_value(r, s, e, end) for r in argos]
        dr = [d_value(r, s, e, end) for r in roost]
        diff = mean(dr) - mean(da)
        lo, hi = boot_diff(da, dr, mean, reps, rng)
        p_mean = perm_p(da, dr, lambda a, b: abs(mean(a) - mean(b)), reps, rng)
        p_ks = perm_p(da, dr, ks_stat, reps, rng)
        share = diff / t19_diff if t19_diff else float("nan")
        # Among runs that completed the phase: durations (no censoring).
        fa = [t for t, ev in ca if ev]
        fr = [t for t, ev in cr if ev]
        if fa and fr:
            f_lo, f_hi = boot_diff(fa, fr, mean, reps, rng)
            f_p = perm_p(fa, fr, lambda a, b: abs(mean(a) - mean(b)), reps, rng)
            done = (mean(fa), mean(fr), mean(fr) - mean(fa), f_lo, f_hi, f_p)
        else:
            done = None
        stalled = (len(ca) - len(fa), len(ca), len(cr) - len(fr), len(cr))
        table.append(dict(done=done, stalled=stalled,
            phase=name,
            entered=(len(ca), len(cr)),
            completed=(sum(ev for _, ev in ca), sum(ev for _, ev in cr)),
            km=(ma, mr, None if ma is None or mr is None else mr - ma, mlo, mhi),
            mean=(mean(da), mean(dr), diff, lo, hi), p_mean=p_mean, p_ks=p_ks, share=share))
    return table, (t19_a, t19_r)


def report(argos, roost, table, end, reps, seed, title, hold):
    out = [f"# Phases of aggregation: {title}", ""]
    out.append(f"ARGoS: {len(argos)} runs; roost: {len(roost)} runs; run end {end} ticks "
               f"({end // 10} s); times in s. Bootstrap/permutation: {reps} resamples, seed {seed}. "
               f"A threshold is reached when held for {hold} sample(s) of 100 ticks.")
    out.append("")
    out.append("| phase | entered A / r | done A / r | KM median A / r | diff [90 %] | "
               "mean D A / r | diff [90 %] | perm p (mean) | perm KS p | share of T19 diff |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for row in table:
        ma, mr, md, mlo, mhi = row["km"]
        a, r, d, lo, hi = row["mean"]
        out.append(
            f"| {row['phase']} | {row['entered'][0]} / {row['entered'][1]} | "
            f"{row['completed'][0]} / {row['completed'][1]} | {fmt_s(ma)} / {fmt_s(mr)} | "
            f"{fmt_s(md)} [{fmt_s(mlo)}, {fmt_s(mhi)}] | {a / 10:.0f} / {r / 10:.0f} | "
            f"{d / 10:+.0f} [{lo / 10:+.0f}, {hi / 10:+.0f}] | {row['p_mean']:.3f} | "
            f"{row['p_ks']:.3f} | {100 * row['share']:.0f} % |")
    out.append("")
    out.append("Slower, or stalled? Per phase, runs that entered it and never completed it (Fisher), "
               "and the mean duration among runs that completed it (roost - ARGoS, bootstrap 90 %, "
               "permutation p):")
    out.append("")
    out.append("| phase | stalled A | stalled r | Fisher p | mean if done A / r | diff [90 %] | perm p |")
    out.append("|---|---|---|---|---|---|---|")
    for row in table:
        sa, na_, sr, nr_ = row["stalled"]
        if row["done"]:
            a, r, d, lo, hi, p = row["done"]
            tail = f"{a / 10:.0f} / {r / 10:.0f} | {d / 10:+.0f} [{lo / 10:+.0f}, {hi / 10:+.0f}] | {p:.3f}"
        else:
            tail = "- | - | -"
        out.append(f"| {row['phase']} | {sa}/{na_} | {sr}/{nr_} | {fisher(sa, na_, sr, nr_):.3f} | {tail} |")
    out.append("")
    out.append("Phases: D = difference of the censored first-passage ticks (never = the run's end); "
               "the four disjoint phases (and also to half + half to consensus) add up to T19's restricted mean, so their shares add to 100 %. "
               "KM median: of the duration from the phase's start among runs that reached it "
               "(n.r.: not reached; +/-inf in an interval: a resample's median not reached).")
    out.append("")
    # Break-ups and final states.
    def share(recs, pred):
        return sum(1 for r in recs if pred(r))
    na, nr = len(argos), len(roost)
    out.append("| event | ARGoS | roost | Fisher p |")
    out.append("|---|---|---|---|")
    events = [
        ("runs with a break-up (>= N/2 to < N/4)", lambda r: r["breakups"] > 0),
        ("runs with a lost nucleus (>= N/4 to < N/4 - 2)", lambda r: r["drops"] > 0),
        ("final > 90 % on one site", lambda r: r["final_class"] == "over90"),
        ("final 50-90 %", lambda r: r["final_class"] == "half-90"),
        ("final < 50 %", lambda r: r["final_class"] == "under-half"),
        ("reached > 90 % at some tick", lambda r: r["T"][3] is not None),
        ("reached > 90 % but ended below it", lambda r: r["T"][3] is not None and r["final_class"] != "over90"),
        ("never reached N/4", lambda r: r["T"][0] is None),
        ("reached N/4, never N/2", lambda r: r["T"][0] is not None and r["T"][1] is None),
        ("reached 3N/4, never > 90 %", lambda r: r["T"][2] is not None and r["T"][3] is None),
    ]
    for label, pred in events:
        a, b = share(argos, pred), share(roost, pred)
        out.append(f"| {label} | {a}/{na} | {b}/{nr} | {fisher(a, na, b, nr):.3f} |")
    # The T19 difference, split into runs that never reach > 90 % (stalls)
    # and the time of those that do: mean T19* = (1 - s) E[T19 | done] + s end.
    def split(recs):
        done = [r["T"][3] for r in recs if r["T"][3] is not None]
        return 1 - len(done) / len(recs), (mean(done) if done else 0.0)
    s_a, e_a = split(argos)
    s_r, e_r = split(roost)
    total = ((1 - s_r) * e_r + s_r * end) - ((1 - s_a) * e_a + s_a * end)
    stall = (s_r - s_a) * (end - e_a)
    speed = (1 - s_r) * (e_r - e_a)
    out.append("")
    out.append(f"T19 restricted-mean difference {total / 10:+.0f} s = stalls {stall / 10:+.0f} s "
               f"(share never > 90 %: ARGoS {s_a:.3f}, roost {s_r:.3f}) + speed {speed / 10:+.0f} s "
               f"(mean T19 of runs reaching > 90 %: ARGoS {e_a / 10:.0f} s, roost {e_r / 10:.0f} s).")
    def stalled_in(recs):
        names = ["0->5", "5->10", "10->15", "15->19"]
        got = {}
        for r in recs:
            for i, t in enumerate(r["T"]):
                if t is None:
                    got.setdefault(names[i], []).append(r["seed"])
                    break
        return "; ".join(f"{k}: {' '.join(map(str, v))}" for k, v in got.items()) or "none"
    out.append(f"Seeds stalled, by phase: ARGoS {stalled_in(argos)}; roost {stalled_in(roost)}.")
    ba = sum(r["breakups"] for r in argos) / na
    br = sum(r["breakups"] for r in roost) / nr
    da = sum(r["drops"] for r in argos) / na
    dr = sum(r["drops"] for r in roost) / nr
    out.append("")
    out.append(f"Mean break-ups per run: ARGoS {ba:.2f}, roost {br:.2f}; "
               f"lost nuclei per run: ARGoS {da:.2f}, roost {dr:.2f}.")
    return "\n".join(out) + "\n"


def write_csv(path, recs):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["simulator", "seed", "T5", "T10", "T15", "T19", "breakups", "drops",
                    "final_counts", "final_class"])
        for r in recs:
            w.writerow([r["simulator"], r["seed"]] + ["" if t is None else t for t in r["T"]]
                       + [r["breakups"], r["drops"], " ".join(map(str, r["final"])), r["final_class"]])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                epilog="Thresholds for N = 20: 5, 10, 15, 19. Empty T in the CSV: "
                                       "never reached (censored at the run's end).")
    p.add_argument("--argos", nargs="*", default=[], help="ARGoS raw logs (run-SEED.txt)")
    p.add_argument("--roost", nargs="*", default=[], help="roost --series CSV files (seed = last number in the name)")
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--sites", type=int, default=2, choices=[2, 3, 4], help="layout of the ARGoS logs' columns")
    p.add_argument("--ticks", type=int, default=TICKS, help="run end (censoring tick)")
    p.add_argument("--seeds", help="keep only ARGoS seeds in this range, e.g. 1-40")
    p.add_argument("--hold", type=int, default=1,
                   help="a threshold counts as reached only if held for this many consecutive "
                        "samples (default 1: the first sample at or above it)")
    p.add_argument("--reps", type=int, default=10_000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--csv", help="write the per-run table here")
    p.add_argument("--summary", help="write the comparison (Markdown) here (default: stdout)")
    p.add_argument("--title", default="arena I, N = 20")
    args = p.parse_args()
    keep = seed_range(args.seeds)
    argos = []
    for path in args.argos:
        s = seed_of(path)
        if keep is None or s in keep:
            argos.append(run_record("argos", s, read_argos(path, args.robots, args.sites), args.robots, args.ticks, args.hold))
    roost = [run_record("roost", seed_of(path), read_roost(path), args.robots, args.ticks, args.hold)
             for path in args.roost]
    argos.sort(key=lambda r: r["seed"])
    roost.sort(key=lambda r: r["seed"])
    if args.csv:
        write_csv(args.csv, argos + roost)
    if not argos or not roost:
        print("need both --argos and --roost runs for the comparison", file=sys.stderr)
        return
    table, _ = analyse(argos, roost, args.ticks, args.reps, args.seed)
    text = report(argos, roost, table, args.ticks, args.reps, args.seed, args.title, args.hold)
    write_text(text, args.summary)


if __name__ == "__main__":
    main()
