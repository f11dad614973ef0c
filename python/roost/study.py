"""The study's commands: :func:`paper`, :func:`study`, :func:`calibrate` and
:func:`compare`, each the same library call as the command of the same name
(``roost paper``, ``roost study``, …): the same options, the same checks,
the same files."""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Union

from . import _roost
from .sweeps import PlanLike, ProgressInfo, _Observer

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[bool, Callable[[ProgressInfo], Any]]


def _command(name: str, args: Sequence[Any], kwargs: Mapping[str, Any]) -> str:
    shown = [repr(os.fspath(a) if isinstance(a, os.PathLike) else a) for a in args]
    shown += [f"{k}={os.fspath(v) if isinstance(v, os.PathLike) else v!r}" for k, v in kwargs.items()]
    return f"python: roost.{name}(" + ", ".join(shown) + ")"


def _interrupted(result: Dict[str, Any]) -> Dict[str, Any]:
    # The pipeline stopped because Ctrl-C reached it from another thread's
    # signal: Python has raised already; this is the rare stop without one.
    if result.get("interrupted"):
        raise KeyboardInterrupt("stopped; rerun the same call to continue")
    return result


def paper(
    out: PathLike = "roost-out",
    *,
    quick: bool = False,
    profile: Optional[str] = None,
    jobs: int = 0,
    report_only: bool = False,
    ode_bootstrap: int = 200,
    runs: Optional[int] = None,
    ticks: Optional[int] = None,
    progress: Progress = True,
    quiet: bool = False,
) -> Dict[str, Any]:
    """The whole study, as ``roost paper``: the sweep of the paper's grid
    into ``out/roost.sqlite`` (resumable), the ODE bifurcation diagrams in
    ``out/ode/`` and the report in ``out/report/``.

    Args:
        out: the output folder.
        quick: 20 runs per cell (1,980 runs) instead of 200 (19,800).
        profile: "paper" (default) or "argos-2018".
        jobs: worker threads; 0 = all cores.
        report_only: skip the sweep; rebuild the diagrams and the report.
        ode_bootstrap: bootstrap replicates of the ODE page's fits.
        runs, ticks: runs per cell and run length of a trial of the whole
            pipeline (the runs are the first replicates of the full study).
        progress: as :func:`roost.sweep`.
        quiet: no log lines on stderr (warnings still reach Python's
            warnings).

    Returns a dict: store, sweep (the :func:`roost.sweep` summary dict, or
    None), report (as :func:`roost.report`), seconds. Ctrl-C finishes the
    runs in flight and raises KeyboardInterrupt; rerun to resume.
    """
    kwargs = dict(quick=quick, profile=profile, jobs=jobs, report_only=report_only,
                  ode_bootstrap=ode_bootstrap, runs=runs, ticks=ticks)
    observer = _Observer(progress, quiet)
    try:
        r = _roost._paper(out=out, observer=observer,
                          command=_command("paper", [out], kwargs), **kwargs)
    finally:
        observer.close()
    return _interrupted(dict(r))


def study(
    plan: PlanLike,
    out: PathLike = "roost-out/study",
    *,
    quick: bool = False,
    jobs: int = 0,
    report_only: bool = False,
    progress: Progress = True,
    quiet: bool = False,
) -> Dict[str, Any]:
    """A plan's study, as ``roost study``: the sweep into
    ``out/roost.sqlite`` (resumable) and the report, whose study page draws
    what the plan varies, in ``out/report/``.

    Args:
        plan: a plan file's path or a dict in its layout (as
            :func:`roost.sweep`).
        quick: the plan's ``[quick]`` variant.

    The other arguments and the result are those of :func:`paper`.
    """
    kwargs = dict(quick=quick, jobs=jobs, report_only=report_only)
    observer = _Observer(progress, quiet)
    shown = dict(plan) if isinstance(plan, Mapping) else plan
    try:
        r = _roost._study(shown, out=out, observer=observer,
                          command=_command("study", [shown, out], kwargs), **kwargs)
    finally:
        observer.close()
    return _interrupted(dict(r))


def calibrate(
    out: PathLike = "roost-out/calibration",
    *,
    target: Optional[PathLike] = None,
    screen_runs: int = 20,
    refine_runs: int = 40,
    confirm_runs: int = 60,
    refine_factors: int = 4,
    reading: str = "drawn",
    ticks: int = 100_000,
    jobs: int = 0,
    progress: Progress = True,
    quiet: bool = False,
) -> Dict[str, Any]:
    """Which documented settings produced the published figures, as
    ``roost calibrate``: screening, refinement, confirmation and the
    held-out check, each a resumable sweep into ``out``. Every option, and
    every stage store already in ``out``, is checked before the first run.
    ``reading`` ("drawn" or "strict") is the reading of the published
    claims that ranks the configurations; both are scored.

    Returns a dict: summary (the text of calibration.txt), best (the best
    configuration's name), files (every file written).
    """
    kwargs = dict(target=target, screen_runs=screen_runs, refine_runs=refine_runs,
                  confirm_runs=confirm_runs, refine_factors=refine_factors, reading=reading,
                  ticks=ticks, jobs=jobs)
    observer = _Observer(progress, quiet)
    try:
        r = _roost._calibrate(out=out, observer=observer,
                              command=_command("calibrate", [out], kwargs), **kwargs)
    finally:
        observer.close()
    return _interrupted(dict(r))


def score_stores(
    stores: Sequence[PathLike],
    *,
    target: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """Scores the configurations of stores already swept against the
    published counts (or ``target``), in both readings with 90 % intervals,
    as ``roost calibrate --score``; writes nothing.

    Returns a dict: scores (one dict per configuration: store,
    configuration, runs (fewest, most per scored cell), and per reading
    "drawn" and "strict" its deviance, interval, reproduced and decided
    claims) and text (the command's table).
    """
    return dict(_roost._score_stores([str(s) for s in stores], target=target))


def compare(
    store: PathLike,
    references: Sequence[PathLike],
    *,
    out: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """A store's runs against reference runs (ARGoS), condition by
    condition and pooled, as ``roost compare``: returns a dict with table
    (the text of compare.txt: the per-condition table, the pooled one and
    the family-wise line), csv (compare.csv, per condition), pooled_csv
    (compare-pooled.csv) and files (written under ``out``)."""
    if isinstance(references, (str, os.PathLike)):
        references = [references]
    observer = _Observer(False)
    return dict(_roost._compare(store, list(references), out=out, observer=observer))
