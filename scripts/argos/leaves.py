#!/usr/bin/env python3
"""Why robots leave small aggregates (or join them), ARGoS against roost:
how many resting neighbours a standing robot (or a walker over a site)
hears at an aggregate of k robots, and how likely it is to leave (join)
given what it hears.

Standard library only. Reads the leave counts of both simulators, one cell
per (pre, k, n, ground): robot-ticks of standing robots and the leaves
among them (k: robots in Stay on the robot's site, n: Stay messages it
heard at its draw, ground: its ground sensors over a site, 0-4; with none
the controller leaves whatever it hears; pre: 1 before any site held half
the swarm):
  --argos  RUN.txt.leaves files of roost's ARGoS loop functions
           (scripts/argos/leaves/, `harness.py --loop-label
           aggregation_leave_events --work DIR`; seed from the file name),
           or such runs gathered into one file with a `seed` column first
           (tests/data/argos/leaves-*.txt);
  --roost  the output of `cargo run --release -p roost --example leaves`
           (a `seed` column first).
Files of join counts (last column `joins`: walkers over a site, k the
count on the nearest site, the example's `--joins`) are read the same
way, with join rates for leave rates; an analysis takes one kind.
Per size k it reports the leave rate per standing robot (per 100 s), the
mean n, and the share of robot-ticks with fewer than four sensors over the
site (on its rim); per n, the leave rate given n of robots wholly on a site
(ground 4: the draw's response to n); per ground, the leave rate given it.
For the sizes pooled by --pool it splits the ratio of the leave rates,
roost / ARGoS, into three factors that multiply to it, over the cells
c = (k, n, ground):
  k-mix      sum_k wR(k) hR(k) / sum_k wA(k) hR(k): roost's rate at each
             size, averaged over roost's against ARGoS's time at each size;
  situation  sum_c wA(c) hR(k) / sum_c wA(c) hR(c): roost's rate at each
             size against roost's rate in each cell, both over ARGoS's
             cells (what robots hear and where they stand at a size);
  response   sum_c wA(c) hR(c) / sum_c wA(c) hA(c): roost's response against
             ARGoS's, over ARGoS's cells;
(w: share of robot-ticks in k or c, h: leaves per robot-tick there). Intervals:
90 % percentile, resampling each simulator's runs; p: permutation of the
runs' labels (log ratios, two-sided); --reps times, seed --seed.

    python3 scripts/argos/leaves.py --robots 20 --argos DIR/run-*.txt.leaves \\
        --roost roost-leaves.txt
"""

import argparse
import collections
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from phases import fmt, resample_test, seed_of, seed_range, write_text  # noqa: E402

NMAX = 12  # n above this is pooled into NMAX (resting neighbours heard)
GROUND = 5  # ground sensors over a site: 0 .. 4
CELLS = (NMAX + 1) * GROUND  # c = n * GROUND + ground
TICKS_PER_100S = 1000
# The words of the report, per event counted.
EVENTS = {
    "leaves": dict(who="standing robots", Rate="Leave rate", rate="leave rate", zero="0 (off site)",
                   given_n="robots wholly on a site (ground 4)", n_ground=lambda g: g == GROUND - 1),
    "joins": dict(who="walkers with a ground sensor over a site", Rate="Join rate", rate="join rate",
                  zero="0 (empty site)", given_n="walkers over a site (any ground)",
                  n_ground=lambda g: True),
}


def read_runs(path):
    """The runs of one file: `pre k n ground ticks leaves` (one run: the
    ARGoS loop functions' RUN.txt.leaves) or the same with a `seed` column
    first (one run per seed: the roost example's output, or ARGoS runs
    gathered into one file, after `#` lines saying where they come from). A
    run is a Counter over (pre, k, c, 0 for ticks / 1 for leaves)."""
    runs = collections.defaultdict(collections.Counter)
    with open(path) as f:
        head = f.readline().split()
        while head and head[0].startswith("#"):  # provenance lines
            head = f.readline().split()
        fields = ["pre", "k", "n", "ground", "ticks", head[-1] if head else ""]
        if fields[-1] not in EVENTS or head not in (fields, ["seed"] + fields):
            raise SystemExit(f"{path}: expected the header `[seed] pre k n ground ticks "
                             f"leaves|joins`, got {head}")
        for number, line in enumerate(f, 2):
            v = line.split()
            if len(v) != len(head):
                raise SystemExit(f"{path}:{number}: expected {len(head)} fields, got {len(v)}")
            seed = int(v.pop(0)) if head[0] == "seed" else seed_of(path)
            pre, k, n, g, t, l = map(int, v)
            if not 0 <= g < GROUND:
                raise SystemExit(f"{path}:{number}: ground {g}, expected 0 to {GROUND - 1}")
            c = min(n, NMAX) * GROUND + g
            runs[seed][(pre, k, c, 0)] += t
            runs[seed][(pre, k, c, 1)] += l
    return fields[-1], sorted(runs.items())


def matrices(a, r, pres, ks, keep=lambda n, g: True, by_k=False):
    """Per run of each simulator, ticks and leaves summed over pres (and
    over ks unless by_k), as lists over the cells within keep(n, ground)
    that either simulator shows, (k, c) cells if by_k; and those cells."""
    groups = [[k] for k in ks] if by_k else [ks]
    cells = [(g, c) for g in groups for c in range(CELLS) if keep(c // GROUND, c % GROUND)
             and any(run[(p, k, c, 0)] for run in a + r for p in pres for k in g)]

    def rows(runs):
        return [([sum(run[(p, k, c, 0)] for p in pres for k in g) for g, c in cells],
                 [sum(run[(p, k, c, 1)] for p in pres for k in g) for g, c in cells])
                for run in runs]
    return rows(a), rows(r), [(g[0] if by_k else None, c) for g, c in cells]


def summed(rows):
    t = [sum(col) for col in zip(*(rt for rt, _ in rows))]
    l = [sum(col) for col in zip(*(rl for _, rl in rows))]
    return t, l


def rate(t, l):
    return None if not sum(t) else TICKS_PER_100S * sum(l) / sum(t)


def rate_ratio(x, y):
    return None if not rate(*x) or not rate(*y) else rate(*y) / rate(*x)


def factors(a, r, cells):
    """(ratio, k-mix, situation, response) of summed ticks/leaves a and r
    over (k, c) cells, or None where undefined: ratio = k-mix x situation x
    response (module docstring)."""
    (ta, la), (tr, lr) = a, r
    if not sum(tr) or not sum(la):
        return None
    # roost's response in a cell it never shows is unknown: such cells are
    # left out of both sides of the split (their weight is reported).
    keep = [i for i in range(len(tr)) if tr[i]]
    wa = sum(ta[i] for i in keep)
    if not wa:
        return None
    by_k = collections.defaultdict(lambda: [0, 0, 0])  # k: ARGoS ticks, roost ticks, roost leaves
    for i in keep:
        e = by_k[cells[i][0]]
        e[0] += ta[i]
        e[1] += tr[i]
        e[2] += lr[i]
    own_r = sum(lr) / sum(tr)
    mix = sum(e[0] * e[2] / e[1] for e in by_k.values()) / wa  # roost's rate per k, ARGoS's k
    cross = sum(ta[i] * lr[i] / tr[i] for i in keep) / wa  # roost's rate per cell, ARGoS's cells
    own_a = sum(la[i] for i in keep) / wa
    if not mix or not cross or not own_a:
        return None
    return own_r / own_a, own_r / mix, mix / cross, cross / own_a


def boot_and_perm(a_rows, r_rows, fn, reps, rng):
    """fn(summed A, summed r) -> a ratio (> 0) or None: observed, 90 %
    interval and a two-sided permutation p on the log scale."""
    def value(a, r):
        v = fn(summed(a), summed(r))
        return v if v is not None and v > 0 else None
    return resample_test(a_rows, r_rows, value, lambda v: abs(math.log(v)), reps, rng)


def describe(t, l, cells):
    """Leave rate, mean n, share of robot-ticks on the rim (ground < 4)."""
    s = sum(t)
    if not s:
        return None, None, None
    mean_n = sum((c // GROUND) * x for (_, c), x in zip(cells, t)) / s
    rim = sum(x for (_, c), x in zip(cells, t) if c % GROUND < GROUND - 1) / s
    return rate(t, l), mean_n, rim


def line(label, matrices_, reps, rng, extra=True):
    ma, mr, cells = matrices_
    if not cells:
        return None
    (ta, la), (tr, lr) = summed(ma), summed(mr)
    ra, na, sa = describe(ta, la, cells)
    rr, nr, sr = describe(tr, lr, cells)
    v, lo, hi, p = boot_and_perm(ma, mr, rate_ratio, reps, rng)
    text = (f"| {label} | {sum(ta)} / {sum(tr)} | {sum(la)} / {sum(lr)} | "
            f"{fmt(ra, '.2f')} / {fmt(rr, '.2f')} | {fmt(v, '.2f')} "
            f"[{fmt(lo, '.2f')}, {fmt(hi, '.2f')}] | {fmt(p, '.3f')} |")
    if extra:
        text += f" {fmt(na, '.2f')} / {fmt(nr, '.2f')} | {fmt(sa, '.3f')} / {fmt(sr, '.3f')} |"
    return text


def report(a, r, robots, pres, pool_ks, reps, seed, title, event="leaves"):
    words = EVENTS[event]
    rng = random.Random(seed)
    h = math.ceil(robots / 2)
    when = "before the first aggregate of half the swarm" if pres == [1] else "over whole runs"
    head = "| {} | robot-ticks A / r | " + event + " A / r | rate A / r | ratio r / A [90 %] | p |"
    out = [f"# {event.capitalize()}, by aggregate size, by what was heard, by where: {title}", "",
           f"ARGoS {len(a)} runs, roost {len(r)} runs; {words['who']} {when}. "
           f"{words['Rate']}s per robot per 100 s; n: Stay messages heard at the draw "
           f"(n >= {NMAX} pooled); rim: fewer than four ground sensors over the site. "
           f"Intervals 90 %, {reps} resamples of the runs; p: permutation of the runs' labels; "
           f"seed {seed}.", "",
           head.format("k") + " mean n A / r | rim A / r |", "|---|---|---|---|---|---|---|---|"]
    sizes = [([k], str(k)) for k in range(0, h)] + [(list(range(h, robots + 1)), f">= {h}")]
    sizes.append((pool_ks, f"{pool_ks[0]}-{pool_ks[-1]} pooled"))
    for ks, label in sizes:
        out.append(line(words["zero"] if ks == [0] else label, matrices(a, r, pres, ks), reps, rng))
    on_site = list(range(1, robots + 1))
    out += ["", f"{words['Rate']} given n, {words['given_n']}, all k >= 1, {when}:",
            "", head.format("n"), "|---|---|---|---|---|---|"]
    for n in range(NMAX + 1):
        keep = lambda m, g, n=n: m == n and words["n_ground"](g)
        out.append(line(str(n) if n < NMAX else f">= {NMAX}",
                        matrices(a, r, pres, on_site, keep), reps, rng, extra=False))
    out += ["", f"{words['Rate']} given the ground sensors over the site (all n, all k >= 1, {when}):",
            "", head.format("ground"), "|---|---|---|---|---|---|"]
    for g in range(GROUND):
        keep = lambda m, q, g=g: q == g
        out.append(line(str(g), matrices(a, r, pres, on_site, keep), reps, rng, extra=False))
    ma, mr, cells = matrices(a, r, pres, pool_ks, by_k=True)
    out += ["", f"The {words['rate']} at k = {pool_ks[0]}-{pool_ks[-1]}, roost / ARGoS, split into "
            "the time spent at each size (k-mix), where robots stand and what they hear at a "
            "size (situation), and how they respond to it:",
            "", "| factor | value [90 %] | p |", "|---|---|---|"]
    for i, name in enumerate(["ratio", "k-mix (roost's k against ARGoS's)",
                              "situation (roost's (n, ground) at each k against ARGoS's)",
                              "response (roost's rate given (k, n, ground) against ARGoS's)"]):
        fn = lambda x, y, i=i: (lambda f: None if f is None else f[i])(factors(x, y, cells))
        v, lo, hi, p = boot_and_perm(ma, mr, fn, reps, rng)
        out.append(f"| {name} | {fmt(v, '.2f')} [{fmt(lo, '.2f')}, {fmt(hi, '.2f')}] | {fmt(p, '.3f')} |")
    (ta, _), (tr, _) = summed(ma), summed(mr)
    unmatched = sum(x for x, y in zip(ta, tr) if not y)
    out += ["", f"ARGoS robot-ticks in a cell roost never shows at these sizes (left out of the "
            f"split): {unmatched} of {sum(ta)}."]
    return "\n".join(x for x in out if x is not None) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--argos", nargs="*", default=[], help="RUN.txt.leaves files")
    p.add_argument("--roost", nargs="*", default=[], help="outputs of the leaves example")
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--seeds", help="keep only ARGoS seeds in this range, e.g. 1-40")
    p.add_argument("--all", action="store_true", help="whole runs, not only before half the swarm")
    p.add_argument("--pool", default="3-8", help="sizes pooled for the split, LO-HI")
    p.add_argument("--reps", type=int, default=1_000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--title", default="arena I, N = 20, rho_I = 0")
    p.add_argument("--summary", help="write the tables (Markdown) here (default: stdout)")
    args = p.parse_args()
    lo, hi = (int(x) for x in args.pool.split("-"))
    if not 1 <= lo <= hi <= args.robots:
        p.error(f"--pool {args.pool}: expected LO-HI with 1 <= LO <= HI <= {args.robots} (--robots)")
    keep = seed_range(args.seeds)
    events, a, r = set(), [], []
    for f in args.argos + args.roost:
        event, runs = read_runs(f)
        events.add(event)
        if f in args.argos:
            a += [run for seed, run in runs if keep is None or seed in keep]
        else:
            r += [run for _, run in runs]
    if not a or not r:
        p.error("need both --argos and --roost runs")
    if len(events) > 1:
        p.error(f"the files count different events: {' and '.join(sorted(events))}")
    text = report(a, r, args.robots, [0, 1] if args.all else [1], list(range(lo, hi + 1)),
                  args.reps, args.seed, args.title, events.pop())
    write_text(text, args.summary)


if __name__ == "__main__":
    main()
