"""roost: swarms of foot-bot robots that aggregate on black and white sites.

A reproduction (and extension) of *On self-organised aggregation dynamics in
swarms of robots with informed robots* (Firat, Ferrante, Gillet, Tuci). The
simulator is roost's Rust core; this package drives it from Python.

- :func:`run` simulates one run, bit for bit as ``roost run`` does.
- :class:`World` is a simulation to step and steer (the viewer's commands).
- :func:`sweep` runs a plan into a resumable SQLite store, as ``roost sweep``.
- :func:`open_store` reads a store into DataFrames; :func:`report` builds the
  HTML report of one.
- :func:`paper`, :func:`study`, :func:`calibrate` and :func:`compare` are the
  commands of the same names, the same library calls; :func:`score_stores`
  is ``roost calibrate --score``.
- :mod:`roost.ode` analyses the macroscopic ODE model.

Units: lengths in m, angles in rad, wheel speeds in m/s, time in ticks of
0.1 s unless stated. Bad arguments raise ValueError (or TypeError for a
wrong type) with the command line's message, e.g.
``informed = 1.5: expected a proportion in [0, 1]``; files that cannot be
read raise OSError (FileNotFoundError, PermissionError).
"""

from __future__ import annotations

from . import ode
from ._roost import RobotIndexError, Snapshot, World, __version__, git_commit
from .report import report
from .result import RunResult, run, scenario_toml
from .store import Store, open_store
from .study import calibrate, compare, paper, score_stores, study
from .sweeps import SweepSummary, plan_info, sweep

#: The colours of a robot's beacon LED, by the index a Python controller's
#: ``leds`` reply and its ``blob_colour`` observations use.
LED_COLOURS = ("off", "red", "green", "blue", "yellow", "white")

__all__ = [
    "LED_COLOURS",
    "RobotIndexError",
    "RunResult",
    "Snapshot",
    "Store",
    "SweepSummary",
    "World",
    "__version__",
    "calibrate",
    "score_stores",
    "compare",
    "git_commit",
    "ode",
    "open_store",
    "paper",
    "plan_info",
    "report",
    "run",
    "scenario_toml",
    "study",
    "sweep",
]
