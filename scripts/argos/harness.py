#!/usr/bin/env python3
"""Runs the authors' aggregation controller in real ARGoS, K runs of one
condition, and writes one JSON line per run: the reference data that
`roost compare` and the parity test set roost against.

Standard library only. ARGoS and the authors' controller and loop functions
are not part of roost: build them from their own sources (see README.md in
this folder) and pass the paths.

    scripts/argos/harness.py --argos PREFIX --controller LIB.so --loop LIB.so \
        --template aggregation.argos --robots 20 --sites 2 --informed 0 \
        --runs 40 --jobs 2 --out tests/data/argos/I-N20-rho0.jsonl

Reruns resume: runs whose seed is already in the output are skipped.
"""

import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

# The public code's set-up per swarm size (script-aggregation, argosp.py,
# the "realone" block): site radius, site offset d, wall radius, start
# square half side.
SETUPS = {
    20: dict(radius_spot=0.9, offset=1.5, wall_radius=4.17, half_side=2.0),
    50: dict(radius_spot=1.4, offset=2.3, wall_radius=6.47, half_side=4.3),
    100: dict(radius_spot=2.0, offset=3.5, wall_radius=9.16, half_side=6.2),
}

# Controller parameters of the public set-up (the template at 9e70177).
CONTROLLER = dict(goStraight=1500, walkInsideSpot=500, waitInsideSpot=1,
                  minDist=400, aParam=2.6, bParam=2.2, rule=2, informedSpot=0)

TICKS = int(os.environ.get("ROOST_ARGOS_TICKS", 100_000))
LOG_EVERY = 100


def site_layout(sites, d):
    """(colour, x, y) per site, in the order roost numbers them (SITES of
    the loop functions' output columns below)."""
    if sites == 2:
        return [("black", -d, 0.0), ("white", d, 0.0)]
    if sites == 3:
        return [("black", -d, 0.0), ("white", d, d), ("white", d, -d)]
    if sites == 4:
        return [("black", -d, d), ("black", -d, -d), ("white", d, d), ("white", d, -d)]
    raise SystemExit(f"--sites {sites}: expected 2, 3 or 4")


# Output columns of the loop functions (tab separated, every 100 ticks):
# clock, black/N, white/N, white1/N, white2/N, black2/N, black1/N. The
# per-site columns in roost's site order, per layout:
SITE_COLUMNS = {2: [6, 3], 3: [6, 3, 4], 4: [6, 5, 3, 4]}


def write_config(template, path, args, seed, output):
    s = SETUPS[args.robots]
    tree = ET.parse(template)
    root = tree.getroot()
    root.find("framework/system").set("threads", "0")
    exp = root.find("framework/experiment")
    exp.set("length", str(TICKS // 10))
    exp.set("ticks_per_second", "10")
    exp.set("random_seed", str(seed))
    loop = root.find("loop_functions")
    loop.set("library", args.loop)
    if args.loop_label:
        loop.set("label", args.loop_label)
    loop.set("output", output)
    loop.set("radiusSpot", str(s["radius_spot"]))
    loop.set("blackSpotSize", str(s["offset"]))
    loop.set("whiteSpotSize", str(s["offset"]))
    loop.set("totalSpots", str(args.sites))
    ctrl = root.find("controllers/footbot_aggregation_controller")
    ctrl.set("library", args.controller)
    params = ctrl.find("params")
    for key, value in CONTROLLER.items():
        params.set(key, str(value))
    params.set("numInformedRobot", str(informed_count(args)))
    ctrl.find("sensors/footbot_motor_ground").set("noise_level", "0")
    arena = root.find("arena")
    size = 2 * s["wall_radius"]
    arena.set("size", f"{size:g},{size:g},1")
    dist = arena.find("distribute")
    h = s["half_side"]
    dist.find("position").set("min", f"-{h:g},-{h:g},0")
    dist.find("position").set("max", f"{h:g},{h:g},0")
    entity = dist.find("entity")
    entity.set("quantity", str(args.robots))
    entity.set("max_trials", "100")
    # Only a spatial index: a run with it gave byte-identical output to the
    # authors' 1,1,1 grid, which is much slower.
    root.find("media/range_and_bearing").set("grid_size", "10,10,1")
    tree.write(path)


def informed_count(args):
    return int(round(args.informed * args.robots))


def parse_output(path, args):
    rows = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if fields:
                rows.append([float(v) for v in fields])
    if not rows or int(rows[-1][0]) != TICKS:
        last = int(rows[-1][0]) if rows else None
        raise RuntimeError(f"{path}: the log ends at tick {last}, expected {TICKS}")
    colours = [c for c, _, _ in site_layout(args.sites, 0.0)]
    n = args.robots

    def counts(row):
        return [int(round(row[c] * n)) for c in SITE_COLUMNS[args.sites]]

    def phis(row):
        k = counts(row)
        b = max(c for c, col in zip(k, colours) if col == "black")
        w = max(c for c, col in zip(k, colours) if col == "white")
        return b / n, w / n

    first = None
    for row in rows:
        b, w = phis(row)
        if max(b, w) > 0.9:
            first = int(row[0])
            break
    phi_b, phi_w = phis(rows[-1])
    return dict(phi_b=phi_b, phi_w=phi_w, first_tick_over_90=first,
                final_counts=counts(rows[-1]), samples=len(rows))


def run_one(args, seed, work):
    config = os.path.join(work, f"run-{seed}.argos")
    output = os.path.join(work, f"run-{seed}.txt")
    if os.path.exists(output):
        os.remove(output)  # the loop functions append
    write_config(args.template, config, args, seed, output)
    env = dict(os.environ)
    lib = os.path.join(args.argos, "lib", "argos3")
    env["LD_LIBRARY_PATH"] = lib + ":" + env.get("LD_LIBRARY_PATH", "")
    argos3 = os.path.join(args.argos, "bin", "argos3")
    start = time.monotonic()
    done = subprocess.run([argos3, "-n", "-c", config], env=env, cwd=work,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.monotonic() - start
    if done.returncode != 0:
        raise RuntimeError(f"seed {seed}: argos3 exited {done.returncode}: {done.stderr[-2000:]}")
    result = parse_output(output, args)
    if not args.work:
        os.remove(output)
        os.remove(config)
    return dict(seed=seed, **result, wall_seconds=round(wall, 2))


def header(args):
    s = SETUPS[args.robots]
    layout = site_layout(args.sites, s["offset"])
    return {"setup": {
        "simulator": "ARGoS " + args.argos_version,
        "controller": "ziyafirat/argos3-aggregation " + args.controller_commit
                      + " controllers/footbot_aggregation, loop_functions/aggregation_loop_functions",
        "template": "experiments/aggregation.argos at " + args.template_commit,
        "robots": args.robots,
        "informed": args.informed,
        "informed_count": informed_count(args),
        "sites": [dict(colour=c, x=x, y=y, radius=s["radius_spot"]) for c, x, y in layout],
        "wall_radius": s["wall_radius"],
        "start_half_side": s["half_side"],
        "ticks": TICKS,
        "sample_every": LOG_EVERY,
        "controller_params": CONTROLLER,
        "threads": 0,
        "rab_grid": "10,10,1",
        "ground_noise_level": 0,
    }}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--argos", required=True, help="ARGoS install prefix (bin/argos3, lib/argos3)")
    p.add_argument("--argos-version", default="3.0.0-beta48")
    p.add_argument("--controller", required=True, help="the built libfootbot_aggregation.so")
    p.add_argument("--loop", required=True, help="the built libaggregation_loop_functions.so")
    p.add_argument("--loop-label", help="the loop functions' label in --loop, if not the template's "
                   "(aggregation_leave_events: the authors' loop functions plus roost's leave "
                   "counts, scripts/argos/leaves/)")
    p.add_argument("--template", required=True, help="experiments/aggregation.argos of the authors' tree")
    p.add_argument("--controller-commit", default="a706ebd")
    p.add_argument("--template-commit", default="9e70177")
    p.add_argument("--robots", type=int, default=20, choices=sorted(SETUPS))
    p.add_argument("--sites", type=int, default=2, choices=[2, 3, 4])
    p.add_argument("--informed", type=float, default=0.0)
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", required=True)
    p.add_argument("--work", help="keep the .argos files and raw logs in this folder "
                   "(default: a temporary folder, removed at the end)")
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
    with tempfile.TemporaryDirectory(prefix="roost-argos-") as scratch, \
            concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        work = args.work or scratch
        os.makedirs(work, exist_ok=True)
        futures = [pool.submit(run_one, args, s, work) for s in seeds]
        for future in concurrent.futures.as_completed(futures):
            result = future.result()
            with open(args.out, "a") as f:
                f.write(json.dumps(result) + "\n")
            print(f"seed {result['seed']}: phi_b {result['phi_b']:.2f} phi_w {result['phi_w']:.2f} "
                  f"{result['wall_seconds']:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
