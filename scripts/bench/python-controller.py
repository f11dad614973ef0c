"""Robot-ticks per second of a Python controller against the built-in
aggregation controller, for N = 100 and N = 10,000 (README, performance).

    pip install ./python            # the release build
    python3 scripts/bench/python-controller.py

Three rows per N: the built-in controller (`roost.run`), a vectorised
Python controller (`Settle` of docs/guide/controllers.md), and a Python
controller that returns a constant array (the cost of the crossing and of
the observations alone). Each is the best of three runs, on one thread.
"""

import time

import numpy as np
import roost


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


def rate(robots, ticks, controller):
    best = 0.0
    for seed in (1, 2, 3):
        start = time.perf_counter()
        roost.run(arena=1, robots=robots, ticks=ticks, seed=seed, threads=1, controller=controller)
        best = max(best, robots * ticks / (time.perf_counter() - start))
    return best


for robots, ticks in ((100, 20_000), (10_000, 200)):
    builtin = rate(robots, ticks, None)
    for label, c in (("built-in aggregation", None), ("Python Settle", Settle()), ("Python constant", Constant())):
        r = builtin if c is None else rate(robots, ticks, c)
        print(f"N = {robots:>6}  {label:<22} {r:10.3e} robot-ticks/s  ({builtin / r:5.1f}× slower than built-in)")
