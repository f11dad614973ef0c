#!/usr/bin/env python3
"""The implicit-leader study's tables (docs/STUDIES.md, "Implicit leaders in
a moving group"), from a store of plans/leaders.toml or
plans/leaders-conflict.toml. Standard library only.

    python3 scripts/studies/leaders.py leaders.sqlite [conflict.sqlite]

For each cell (N, rho_I, and theta for the conflict): the runs, the share
whose centroid came within 0.5 m of a light (with its Wilson 95 %
interval), the median time to reach among those that did, the median final
distance from the centroid to light 0 (4.75 m at the start), the share ending
split (more than one group at camera range) and the mean share in the
largest group; for the conflict also the share reaching light A (the
majority, 3/5 of the informed), light B, and the median final bearing of
the centroid's displacement (A lies at +theta/2, B at -theta/2) beside the
bearing of the two groups' unit directions weighted by their sizes
(3 : 2, atan(0.2 tan(theta/2))).
"""

import math
import sqlite3
import statistics
import sys
from collections import defaultdict


def wilson(k, n, z=1.959964):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (c - h, c + h)


def share(k, n):
    lo, hi = wilson(k, n)
    return f"{k}/{n} {100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"


def cells(path):
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    rows = db.execute(
        "select arena, robots, informed, flock_light, flock_reach_tick, flock_groups, "
        "flock_largest_group, flock_bearing, flock_light_distance from runs").fetchall()
    out = defaultdict(list)
    for arena, robots, informed, light, reach, groups, largest, bearing, distance in rows:
        out[(arena, robots, informed)].append(dict(light=light, reach=reach, groups=groups,
                                                   largest=largest, bearing=bearing, distance=distance))
    return out


def theta(arena):
    return int(arena.split("-")[1]) if arena.startswith("conflict-") else None


def table(path):
    data = cells(path)
    conflict = any(theta(a) is not None for a, _, _ in data)
    head = ["N"] + (["theta"] if conflict else ["rho_I"]) + ["reached a light", "median time, s",
                                                               "median final distance to light 0, m",
                                                               "split at the end", "largest group"]
    if conflict:
        head += ["reached A (majority)", "reached B", "median bearing, deg",
                 "bearing of the weighted average, deg"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    key = lambda c: (c[1], c[2], theta(c[0]) or 0)
    for cell in sorted(data, key=key):
        arena, robots, informed = cell
        runs = data[cell]
        n = len(runs)
        reached = [r for r in runs if r["reach"] is not None]
        times = [r["reach"] / 10 for r in reached]
        split = sum(1 for r in runs if r["groups"] > 1)
        row = [str(robots)] + ([str(theta(arena))] if conflict else [f"{informed:g}"])
        row += [share(len(reached), n),
                f"{statistics.median(times):.0f}" if times else "—",
                f"{statistics.median(r['distance'] for r in runs):.2f}",
                share(split, n),
                f"{statistics.mean(r['largest'] for r in runs):.2f}"]
        if conflict:
            a = sum(1 for r in runs if r["light"] == 0)
            b = sum(1 for r in runs if r["light"] == 1)
            bearings = [r["bearing"] for r in runs if r["bearing"] is not None]
            half = math.radians(theta(arena) / 2)
            # The sum of the two groups' unit directions, weighted 3 : 2.
            average = math.degrees(math.atan2(0.6 * math.sin(half) - 0.4 * math.sin(half), math.cos(half)))
            row += [share(a, n), share(b, n), f"{statistics.median(bearings):+.0f}" if bearings else "—",
                    f"{average:+.0f}"]
        print("| " + " | ".join(row) + " |")


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    for path in sys.argv[1:]:
        print(f"\n{path}\n")
        table(path)


if __name__ == "__main__":
    main()
