"""Sweeps: :func:`sweep` runs a plan into a resumable results store, as
``roost sweep`` does, with a progress bar in a terminal or in Jupyter."""

from __future__ import annotations

import os
import sys
import time
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Tuple, Union

from . import _roost

PathLike = Union[str, "os.PathLike[str]"]
#: A plan: a preset name ("quick", "paper"), a plan file's path (os.PathLike,
#: or a str ending in .toml or naming a folder), or a dict in the layout of a
#: plan file (``version`` may be left out).
PlanLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
#: What a progress callback receives: total, done_before, done_now,
#: robot_ticks, elapsed (s), finished.
ProgressInfo = Dict[str, Any]


@dataclass(frozen=True)
class SweepSummary:
    """What :func:`sweep` did."""

    done_now: int
    """Runs finished and stored by this call."""
    already_present: int
    """Runs of this shard that were in the store already."""
    total: int
    """Runs in this shard (the whole plan without a shard)."""
    plan_total: int
    """Runs in the whole plan."""
    wall_seconds: float
    """Wall time of this call, s."""
    robot_ticks: int
    """Robot-ticks simulated by this call."""
    interrupted: bool
    """Stopped early (never true on return: an interrupt raises)."""


def _fmt_secs(s: float) -> str:
    if s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


def _in_notebook() -> bool:
    return "ipykernel" in sys.modules


class _Progress:
    """The default progress display: a tqdm bar (tqdm.auto: a widget in
    Jupyter when ipywidgets is there, text otherwise) if tqdm is installed;
    else one line rewritten in place on a terminal or in Jupyter, or a log
    line every ROOST_PROGRESS_SECONDS (default 10) s elsewhere, like the
    command line."""

    def __init__(self, stream: Any = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.bar: Any = None
        self.started = False
        self.last = 0.0
        self.done = False
        try:
            every = float(os.environ.get("ROOST_PROGRESS_SECONDS", "10"))
        except ValueError:
            every = 10.0
        self.every = every if every >= 0 else 10.0
        try:
            interactive = self.stream.isatty()
        except Exception:
            interactive = False
        self.in_place = interactive or _in_notebook()

    def _tqdm(self, p: ProgressInfo) -> Any:
        try:
            with warnings.catch_warnings():
                # tqdm.auto warns when Jupyter lacks ipywidgets, then uses text.
                warnings.simplefilter("ignore")
                from tqdm.auto import tqdm
        except ImportError:
            return None
        return tqdm(
            total=p["total"],
            initial=p["done_before"],
            unit="run",
            desc="sweep",
            file=self.stream,
            dynamic_ncols=True,
        )

    @staticmethod
    def _rates(p: ProgressInfo) -> Tuple[float, float, float]:
        secs = max(p["elapsed"], 1e-9)
        rps = p["done_now"] / secs
        left = p["total"] - p["done_before"] - p["done_now"]
        eta = left / rps if rps > 0 else float("nan")
        return rps, p["robot_ticks"] / secs, eta

    def __call__(self, p: ProgressInfo) -> None:
        if self.done:
            return
        if not self.started:
            self.started = True
            self.bar = self._tqdm(p)
            if self.bar is None and not self.in_place:
                print(
                    f"sweep: {p['done_before']}/{p['total']} runs already in the store; "
                    f"running {p['total'] - p['done_before']}",
                    file=self.stream,
                    flush=True,
                )
        rps, rtps, eta = self._rates(p)
        done = p["done_before"] + p["done_now"]
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
            self.bar.set_postfix_str(f"{rtps:.3e} robot-ticks/s", refresh=False)
            if p["finished"]:
                self.close()
            return
        now = time.monotonic()
        line = (
            f"sweep: {done}/{p['total']} runs ({100.0 * done / max(p['total'], 1):.1f} %), "
            f"{rps:.2f} runs/s, {rtps:.3e} robot-ticks/s, ETA {_fmt_secs(eta)}"
        )
        if p["finished"]:
            if self.in_place:
                self.stream.write("\r" + line + "\n")
            else:
                print(
                    f"sweep: {done}/{p['total']} runs in the store; {p['done_now']} run now in "
                    f"{_fmt_secs(p['elapsed'])} ({rps:.2f} runs/s, {rtps:.3e} robot-ticks/s)",
                    file=self.stream,
                )
            self.stream.flush()
            self.done = True
        elif self.in_place:
            if now - self.last >= 0.2:
                self.last = now
                self.stream.write("\r" + line)
                self.stream.flush()
        elif p["done_now"] > 0 and now - self.last >= self.every:
            self.last = now
            print(line, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None and not self.done:
            self.bar.close()
        elif self.started and self.in_place and not self.done:
            self.stream.write("\n")
            self.stream.flush()
        self.done = True


class _Observer:
    """Renders a pipeline's events as the command line does: a progress
    display per sweep (a new one for each stage of a calibration), the
    pipeline's lines on stderr unless quiet, and its warnings as Python
    warnings. A callable ``progress`` receives the sweeps' progress dicts
    instead of the display."""

    def __init__(self, progress: Union[bool, Callable[[ProgressInfo], Any], None], quiet: bool = False) -> None:
        if progress is not True and progress is not False and progress is not None and not callable(progress):
            raise TypeError(f"progress: expected True, False or a callable, got {type(progress).__name__}")
        self.progress = progress
        self.quiet = quiet
        self.display: Optional[_Progress] = None

    def __call__(self, kind: str, payload: Any) -> None:
        if kind == "sweep":
            if callable(self.progress):
                self.progress(payload)
            elif self.progress is True:
                if self.display is None:
                    self.display = _Progress()
                self.display(payload)
                if payload["finished"]:
                    self.display.close()
                    self.display = None
        elif kind == "line":
            if not self.quiet:
                print(payload, file=sys.stderr, flush=True)
        elif kind == "warning":
            warnings.warn(payload, RuntimeWarning, stacklevel=3)

    def close(self) -> None:
        if self.display is not None:
            self.display.close()
            self.display = None


def _shard(shard: Union[None, str, Tuple[int, int]]) -> Optional[Tuple[int, int]]:
    if shard is None:
        return None
    if isinstance(shard, str):
        i, sep, k = shard.partition("/")
        try:
            return (int(i), int(k)) if sep else _bad_shard(shard)
        except ValueError:
            return _bad_shard(shard)
    index, count = shard
    return (int(index), int(count))


def _bad_shard(s: str) -> Tuple[int, int]:
    raise ValueError(f"shard = {s!r}: expected I/K with 0 <= I < K, e.g. 0/4")


def sweep(
    plan: PlanLike,
    *,
    store: PathLike = "roost-out/roost.sqlite",
    profile: Optional[str] = None,
    quick: bool = False,
    jobs: int = 0,
    shard: Union[None, str, Tuple[int, int]] = None,
    progress: Union[bool, Callable[[ProgressInfo], Any]] = True,
    controller: Optional[Any] = None,
) -> SweepSummary:
    """Runs the runs of ``plan`` that ``store`` lacks, into that SQLite
    store, exactly as ``roost sweep`` does: the same rows, the same values,
    whatever ``jobs``, the shard split or interruptions. Rerunning resumes.

    Args:
        plan: "quick" or "paper" (the study grid: 3 arenas × N ∈ {20, 50,
            100} × ρ_I ∈ {0, 0.1, …, 1}, with 20 or 200 runs per cell), a
            plan file's path, or a dict in the layout of a plan file.
        store: the store file; created (with its folder) if absent. A store
            of another plan is refused (ValueError).
        profile: base parameter profile ("paper" or "argos-2018"); the
            plan's, or "paper", if None.
        quick: the plan's quick variant (its ``[quick]`` section's
            replicates and ticks), as ``roost sweep --quick``; not for a
            preset.
        jobs: worker threads; 0 = all cores.
        shard: (I, K) or "I/K": only the runs with id ≡ I (mod K).
        progress: True for a progress bar (tqdm if installed, else a plain
            line), False for none, or a callable that receives a dict
            (total, done_before, done_now, robot_ticks, elapsed in s,
            finished) on the calling thread.
        controller: a Python controller object (as for :func:`roost.run`)
            that every run of the plan runs. A plan given as a dict gets it
            as its ``[base]`` controller; a plan file must name it
            (``controller.name = "python:<name>"`` in its ``[base]``). With
            ``jobs`` > 1 its calls come from several runs at a time, one at
            a time (the GIL): keep per-run state keyed by
            ``observations["seed"]``.

    Ctrl-C finishes the runs in flight, stores them and raises
    KeyboardInterrupt (``roost sweep`` exits with 130); a second Ctrl-C
    raises at once. Rerun the same call to resume.
    """
    if isinstance(plan, (str, Mapping)):
        shown: Any = dict(plan) if isinstance(plan, Mapping) else plan
    elif isinstance(plan, os.PathLike):
        shown = os.fspath(plan)
    else:
        raise TypeError(
            f"plan: expected a preset name, a plan file's path or a dict, got {type(plan).__name__}"
        )
    parts = [repr(shown)]
    parts.append(f"store={os.fspath(store)!r}")
    if profile is not None:
        parts.append(f"profile={profile!r}")
    if quick:
        parts.append("quick=True")
    parts.append(f"jobs={jobs}")
    if shard is not None:
        parts.append(f"shard={shard!r}")
    command = "python: roost.sweep(" + ", ".join(parts) + ")"
    observer = _Observer(progress)
    try:
        s = _roost._sweep(
            dict(plan) if isinstance(plan, Mapping) else plan,
            store=store,
            profile=profile,
            quick=quick,
            jobs=jobs,
            shard=_shard(shard),
            observer=observer,
            command=command,
            controller=controller,
        )
    finally:
        observer.close()
    return SweepSummary(**s)


def plan_info(
    plan: PlanLike, *, profile: Optional[str] = None, quick: bool = False
) -> Dict[str, Any]:
    """What :func:`sweep` would run, without running it: plan_toml (the
    canonical plan), plan_hash, total_runs and cells (their number)."""
    return dict(_roost._plan_info(plan, profile=profile, quick=quick))
