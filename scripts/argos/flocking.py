#!/usr/bin/env python3
"""Runs ARGoS's foot-bot flocking example (argos3-examples), K runs with N
robots, and writes one JSON line per run with roost's flocking metrics:
the reference data `roost compare` sets roost's `flocking` controller
against (docs/VALIDATION.md §4).

Standard library only. ARGoS, the example controller and roost's logging
loop functions (flocking/flocking_log.cpp) are built outside roost (see
README.md in this folder); pass the paths.

    scripts/argos/flocking.py --argos PREFIX --controller libfootbot_flocking.so \
        --loop libflocking_log.so --template flocking.argos --robots 10 \
        --runs 40 --jobs 2 --out tests/data/argos/flocking-N10.jsonl

Reruns resume: runs whose seed is already in the output are skipped.
"""

import argparse
import concurrent.futures
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

TICKS = int(os.environ.get("ROOST_ARGOS_TICKS", 3000))
LOG_EVERY = 10
SERIES_EVERY = 100  # the distance's time course kept in the file, ticks
LIGHT = (8.9, 2.7)
REACH = 0.5
CAMERA_ELEVATION = 0.288699733
APERTURE = 80.0


def start_square(robots):
    """The start square of N robots: flocking.argos's (4, 4)-(5, 5) for 10,
    the same centre and N/10 times the area otherwise (roost's
    Scenario::flocking)."""
    half = 0.5 * math.sqrt(robots / 10.0)
    return (4.5 - half, 4.5 - half, 4.5 + half, 4.5 + half)


def write_config(template, path, args, seed, output):
    tree = ET.parse(template)
    root = tree.getroot()
    root.find("framework/system").set("threads", "0")
    exp = root.find("framework/experiment")
    exp.set("length", str(TICKS // 10))
    exp.set("ticks_per_second", "10")
    exp.set("random_seed", str(seed))
    ctrl = root.find("controllers/footbot_flocking_controller")
    ctrl.set("library", args.controller)
    for sensor in ctrl.find("sensors"):
        sensor.set("show_rays", "false")
    loop = ET.SubElement(root, "loop_functions", library=args.loop, label="flocking_log")
    ET.SubElement(loop, "log", output=output, every=str(LOG_EVERY))
    dist = root.find("arena/distribute")
    x0, y0, x1, y1 = start_square(args.robots)
    dist.find("position").set("min", f"{x0:.9g},{y0:.9g},0")
    dist.find("position").set("max", f"{x1:.9g},{y1:.9g},0")
    dist.find("entity").set("quantity", str(args.robots))
    vis = root.find("visualization")
    if vis is not None:
        root.remove(vis)
    tree.write(path)


def components(xs, ys, rng):
    """Connected components joined when |dx| < rng and |dy| < rng: count and
    the largest's size (roost's flock::components)."""
    n = len(xs)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(xs[i] - xs[j]) < rng and abs(ys[i] - ys[j]) < rng:
                a, b = root(i), root(j)
                parent[max(a, b)] = min(a, b)
    sizes = {}
    for i in range(n):
        r = root(i)
        sizes[r] = sizes.get(r, 0) + 1
    return len(sizes), max(sizes.values())


def snapshot(values):
    xs, ys, th = values[0::3], values[1::3], values[2::3]
    n = len(xs)
    cx, cy = sum(xs) / n, sum(ys) / n
    sx, sy = sum(math.cos(t) for t in th), sum(math.sin(t) for t in th)
    groups, largest = components(xs, ys, CAMERA_ELEVATION * math.tan(math.radians(APERTURE)))
    return dict(light_distance=math.hypot(LIGHT[0] - cx, LIGHT[1] - cy),
                polarisation=math.hypot(sx, sy) / n,
                cohesion=sum(math.hypot(x - cx, y - cy) for x, y in zip(xs, ys)) / n,
                groups=groups, largest_group=largest / n)


def parse_output(path, args):
    rows = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if fields:
                rows.append((int(fields[0]), [float(v) for v in fields[1:]]))
    if not rows or rows[-1][0] != TICKS:
        raise RuntimeError(f"{path}: the log ends at tick {rows[-1][0] if rows else None}, expected {TICKS}")
    reach = None
    distance = []
    for tick, values in rows:
        if len(values) != 3 * args.robots:
            raise RuntimeError(f"{path}: tick {tick} has {len(values) // 3} robots, expected {args.robots}")
        s = snapshot(values)
        if tick > 0 and tick % SERIES_EVERY == 0:
            distance.append(round(s["light_distance"], 4))
            if reach is None and s["light_distance"] <= REACH:
                reach = tick
    last = snapshot(rows[-1][1])
    return dict(reach_tick=reach, **{k: round(v, 6) for k, v in last.items()},
                distance_series=distance)


def run_one(args, seed, work):
    config = os.path.join(work, f"flock-{seed}.argos")
    output = os.path.join(work, f"flock-{seed}.txt")
    write_config(args.template, config, args, seed, output)
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.path.join(args.argos, "lib", "argos3") + ":" + env.get("LD_LIBRARY_PATH", "")
    start = time.monotonic()
    done = subprocess.run([os.path.join(args.argos, "bin", "argos3"), "-n", "-c", config], env=env,
                          cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.monotonic() - start
    if done.returncode != 0:
        raise RuntimeError(f"seed {seed}: argos3 exited {done.returncode}: {done.stderr[-2000:]}")
    result = parse_output(output, args)
    if not args.work:
        os.remove(output)
        os.remove(config)
    return dict(seed=seed, **result, wall_seconds=round(wall, 3))


def header(args):
    return {"setup": {
        "simulator": "ARGoS " + args.argos_version,
        "behaviour": "flocking",
        "controller": "ilpincy/argos3-examples " + args.examples_commit + " controllers/footbot_flocking",
        "template": "experiments/flocking.argos at " + args.examples_commit,
        "loop_functions": "roost scripts/argos/flocking/flocking_log.cpp (logging only)",
        "robots": args.robots,
        "start": dict(zip(["x_min", "y_min", "x_max", "y_max"], start_square(args.robots))),
        "light": dict(x=LIGHT[0], y=LIGHT[1], height=0.5, intensity=3.0, reach=REACH),
        "ticks": TICKS,
        "sample_every": LOG_EVERY,
        "distance_series_every": SERIES_EVERY,
        "camera_aperture": APERTURE,
        "threads": 0,
    }}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--argos", required=True, help="ARGoS install prefix (bin/argos3, lib/argos3)")
    p.add_argument("--argos-version", default="3.0.0-beta48")
    p.add_argument("--controller", required=True, help="the built libfootbot_flocking.so")
    p.add_argument("--loop", required=True, help="the built libflocking_log.so")
    p.add_argument("--template", required=True, help="experiments/flocking.argos of argos3-examples")
    p.add_argument("--examples-commit", default="b527a14")
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", required=True)
    p.add_argument("--work", help="keep the .argos files and raw logs in this folder")
    args = p.parse_args()
    for key in ("controller", "loop", "template", "argos"):
        setattr(args, key, os.path.abspath(getattr(args, key)))
        if not os.path.exists(getattr(args, key)):
            raise SystemExit(f"--{key} {getattr(args, key)}: no such file")
    done = set()
    if os.path.exists(args.out):
        with open(args.out) as f:
            lines = [json.loads(line) for line in f if line.strip()]
        if not lines or lines[0].get("setup") != header(args)["setup"]:
            raise SystemExit(f"{args.out}: its set-up differs from this condition's")
        done = {line["seed"] for line in lines[1:]}
    else:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            f.write(json.dumps(header(args)) + "\n")
    seeds = [s for s in range(args.first_seed, args.first_seed + args.runs) if s not in done]
    print(f"{args.out}: {len(done)} runs done, {len(seeds)} to run", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="roost-flock-") as scratch, \
            concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        work = args.work or scratch
        os.makedirs(work, exist_ok=True)
        futures = [pool.submit(run_one, args, s, work) for s in seeds]
        for future in concurrent.futures.as_completed(futures):
            r = future.result()
            with open(args.out, "a") as f:
                f.write(json.dumps(r) + "\n")
            print(f"seed {r['seed']}: reach {r['reach_tick']} polarisation {r['polarisation']:.2f} "
                  f"cohesion {r['cohesion']:.2f} {r['wall_seconds']:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
