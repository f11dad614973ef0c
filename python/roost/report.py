"""The HTML report of a store: :func:`report`, as ``roost report``."""

from __future__ import annotations

import os
from typing import Any, Dict, Union

from . import _roost
from .sweeps import _Observer

PathLike = Union[str, "os.PathLike[str]"]


def report(
    store: PathLike,
    out: PathLike = "roost-out/report",
    *,
    time_course_arena: Union[int, str] = "I",
    time_course_robots: int = 100,
    ode: bool = True,
    ode_bootstrap: int = 200,
    quiet: bool = False,
) -> Dict[str, Any]:
    """Builds the report of a results store into the folder ``out``, as
    ``roost report --store STORE --out OUT`` does (the same library call):
    ``index.html`` (opens offline), ``figures/`` (SVG and PNG), ``data/``
    (the CSV of every figure and table), ``tables.txt``, and, when the
    store covers arena I and ``ode`` is true, the page of the ODE models
    against the simulation (``roost report --no-ode`` leaves it out). A
    store that a sweep is still writing works: missing cells are listed,
    never invented.

    Args:
        store: the results store.
        out: the output folder (created if needed).
        time_course_arena: the arena of the time-course figure, "I", "II"
            or "III" (or 1, 2, 3).
        time_course_robots: the swarm size of the time-course figure.
        ode: add the ODE page (fits, FSM model, confrontation).
        ode_bootstrap: bootstrap replicates of its fits.
        quiet: no log lines on stderr.

    Returns a dict: index (the page's path), files (every file written),
    runs (runs in the study), missing_cells (planned cells with runs
    missing: arena, robots, informed, found, expected) and checks (the
    published claims: id, claim, paper, ours, interval, verdict).
    """
    command = (
        f"python: roost.report({os.fspath(store)!r}, {os.fspath(out)!r}, "
        f"time_course_arena={time_course_arena!r}, time_course_robots={time_course_robots}, "
        f"ode={ode!r}, ode_bootstrap={ode_bootstrap})"
    )
    return dict(
        _roost._report(
            store,
            out,
            time_course_arena=time_course_arena,
            time_course_robots=time_course_robots,
            ode=ode,
            ode_bootstrap=ode_bootstrap,
            observer=_Observer(False, quiet),
            command=command,
        )
    )
