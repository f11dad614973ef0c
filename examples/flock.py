"""ARGoS's foot-bot flocking example as a Python controller, in numpy.

The same controller as roost's built-in ``flocking`` (docs/MODEL.md §10.3):
each robot sums its 24 light readings into a vector towards the light, adds
the generalised Lennard-Jones pull of the red LEDs its camera sees, and
turns its wheels with the hard, soft and no-turn thresholds of
flocking.argos. Every robot lights its beacon red.

    import roost
    from flock import Flock
    r = roost.run(scenario="scenarios/flocking.toml", seed=3, controller=Flock())
    print(r.flock["reach_tick"])

It is not bit-identical to the built-in one (numpy's trigonometry, and wheel
speeds kept in float32 by the world), but reaches the light in the same
time to within a few percent (python/tests/test_controller.py).
"""

from __future__ import annotations

import numpy as np

import roost


class Flock:
    """ARGoS's foot-bot flocking example (docs/MODEL.md §10.3) in numpy:
    the light vector, the Lennard-Jones pull of the red LEDs it sees, and
    the hard, soft and no-turn wheel logic; every robot lights red."""

    name = "flock"
    sensors = ("light", "camera")
    params = {"camera_aperture": 80.0}

    def __init__(self) -> None:
        self.hard, self.soft, self.none = np.radians([90.0, 70.0, 10.0])
        self.turning = None  # 0 none, 1 soft, 2 hard

    def __call__(self, obs):
        n = len(obs["informed"])
        if obs["tick"] == 0 or self.turning is None:
            # A new run: every robot starts going straight.
            self.turning = np.zeros(n, dtype=int)
        angles = np.pi / 24 + np.arange(24) * np.pi / 12
        lx, ly = obs["light"] @ np.cos(angles), obs["light"] @ np.sin(angles)
        norm = np.hypot(lx, ly)
        scale = np.where(norm > 0, 0.25 * 10.0 / np.where(norm > 0, norm, 1.0), 0.0)
        lx, ly = lx * scale, ly * scale
        d = obs["blob_distance"] * 100.0
        near = (obs["blob_colour"] == roost.LED_COLOURS.index("red")) & (d < 75.0 * 1.8)
        x = (75.0 / d[near]) ** 2
        f = -1000.0 / d[near] * (x * x - x)
        who, a = obs["blob_robot"][near], obs["blob_angle"][near]
        fx = np.bincount(who, f * np.cos(a), n)
        fy = np.bincount(who, f * np.sin(a), n)
        count = np.maximum(np.bincount(who, minlength=n), 1)
        fx, fy = fx / count, fy / count
        flen = np.hypot(fx, fy)
        cap = np.where(flen > 10.0, 10.0 / np.where(flen > 0, flen, 1.0), 1.0)
        vx, vy = lx + fx * cap, ly + fy * cap
        angle = np.arctan2(vy, vx)
        base = np.minimum(np.hypot(vx, vy), 10.0)
        off = np.abs(angle)
        mode = self.turning
        mode = np.where((mode == 2) & (off <= self.soft), 1, mode)
        mode = np.where((mode == 1) & (off > self.hard), 2, np.where((mode == 1) & (off <= self.none), 0, mode))
        mode = np.where((mode == 0) & (off > self.hard), 2, np.where((mode == 0) & (off > self.none), 1, mode))
        self.turning = mode
        factor = (self.hard - off) / self.hard
        s1 = np.select([mode == 0, mode == 1], [base, base * factor], -10.0)
        s2 = np.select([mode == 0, mode == 1], [base, base * (2.0 - factor)], 10.0)
        left = np.where(angle > 0, s1, s2) / 100.0
        right = np.where(angle > 0, s2, s1) / 100.0
        return {"wheels": np.column_stack([left, right]), "leds": np.full(n, roost.LED_COLOURS.index("red"))}
