"""Robot-ticks per second of a Python controller against the built-in
aggregation and flocking controllers, for N = 100 and N = 10,000 (README,
performance).

    pip install ./python            # the release build
    python3 scripts/bench/python-controller.py

Three rows per N: the built-in controller (`roost.run`), a vectorised
Python controller (`Settle` of docs/guide/controllers.md), and a Python
controller that returns a constant array (the cost of the crossing and of
the observations alone). Then two rows per N for flocking: the built-in
controller and `Flock` (examples/flock.py), on the flocking preset. Each is
the best of three runs, on one thread.
"""

import pathlib
import sys
import time

import numpy as np
import roost

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "examples"))
from flock import Flock  # noqa: E402


class Settle:
    name = "settle-bench"
    sensors = ("proximity", "ground")

    def __call__(self, obs):
        s = obs["wheel_speed"]
        wheels = np.tile(np.array([s, s]), (len(obs["informed"]), 1))
        wheels[obs["obstacle"]] = (-s, s)
        resting = obs["on_site"].all(axis=1)
        wheels[resting] = 0.0
        return wheels, resting


class Constant:
    name = "constant-bench"
    sensors = ("proximity", "ground")

    def __init__(self):
        self.reply = None

    def __call__(self, obs):
        n = len(obs["informed"])
        if self.reply is None or len(self.reply) != n:
            self.reply = np.zeros((n, 2))
        return self.reply


def rate(robots, ticks, controller, arena=1):
    best = 0.0
    for seed in (1, 2, 3):
        start = time.perf_counter()
        roost.run(arena=arena, robots=robots, ticks=ticks, seed=seed, threads=1, controller=controller)
        best = max(best, robots * ticks / (time.perf_counter() - start))
    return best


for robots, ticks in ((100, 20_000), (10_000, 200)):
    builtin = rate(robots, ticks, None)
    for label, c in (("built-in aggregation", None), ("Python Settle", Settle()), ("Python constant", Constant())):
        r = builtin if c is None else rate(robots, ticks, c)
        print(f"N = {robots:>6}  {label:<22} {r:10.3e} robot-ticks/s  ({builtin / r:5.1f}× slower than built-in)")

for robots, ticks in ((100, 3_000), (10_000, 30)):
    builtin = rate(robots, ticks, None, "flocking")
    for label, c in (("built-in flocking", None), ("Python Flock", Flock())):
        r = builtin if c is None else rate(robots, ticks, c, "flocking")
        print(f"N = {robots:>6}  {label:<22} {r:10.3e} robot-ticks/s  ({builtin / r:5.1f}× slower than built-in)")
