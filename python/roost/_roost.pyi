"""Type stubs of roost._roost, the compiled half of the package.

Use the names re-exported by :mod:`roost`; the functions with a leading
underscore are wrapped by roost.result, roost.sweeps, roost.store,
roost.report and roost.ode.
"""

import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple, Union, final

import numpy as np
import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]
_Scenario = Union[str, os.PathLike[str], Mapping[str, Any]]
_Arena = Union[int, str]

__all__ = [
    "RobotIndexError",
    "Snapshot",
    "World",
    "__version__",
    "_calibrate",
    "_score_stores",
    "_compare",
    "_ode_bifurcation",
    "_ode_equilibria",
    "_ode_existence",
    "_ode_fold_curve",
    "_ode_integrate",
    "_ode_master",
    "_ode_master_store",
    "_paper",
    "_plan_info",
    "_report",
    "_run",
    "_scenario_toml",
    "_store_info",
    "_store_runs",
    "_store_series",
    "_store_table",
    "_study",
    "_sweep",
    "git_commit",
]
__version__: str
git_commit: Optional[str]

class RobotIndexError(IndexError, ValueError):
    """A robot index out of range: both an IndexError and a ValueError."""

@final
class Snapshot:
    """A saved state of a :class:`World` (a full copy), for branching runs."""

    @property
    def tick(self) -> int:
        """Ticks stepped when the snapshot was taken."""
    @property
    def robots(self) -> int:
        """Number of robots."""

@final
class World:
    """A simulation to step and steer from Python.

    Takes the scenario options of :func:`roost.run` (``ticks`` only matters
    for the scenario's record). Robot ``i`` of every method and array is the
    robot in storage slot ``i``; ``ids[i]`` is its identity, which equals
    ``i`` below 20,000 robots (larger swarms are stored in spatial order).
    Negative indices count from the end. The arrays returned are new copies,
    never views of the world's memory: changing them changes nothing, and a
    step does not change them (copying a column of 10⁶ robots takes about a
    millisecond; see the README). Stepping does not depend on how steps are
    split: ``step(10)`` gives the same bits as ten ``step(1)``.

    With ``controller``, a Python object decides for every robot each tick
    in place of the aggregation controller (docs/guide/controllers.md): it
    has a ``name``, the ``sensors`` it reads and optional ``params``, and
    ``controller(observations)`` returns the wheel speeds of all robots.
    """

    def __new__(
        cls,
        *,
        arena: Optional[_Arena] = None,
        robots: Optional[int] = None,
        informed: Optional[float] = None,
        profile: Optional[str] = None,
        scenario: Optional[_Scenario] = None,
        seed: Optional[int] = None,
        ticks: Optional[int] = None,
        sample_every: Optional[int] = None,
        params: Optional[Mapping[str, Any]] = None,
        threads: int = 0,
        controller: Optional[Any] = None,
    ) -> World: ...
    def step(self, n: int = 1) -> None:
        """Advances ``n`` ticks of 0.1 s, with the GIL released. Ctrl-C
        raises KeyboardInterrupt between ticks (within tens of ms)."""
    @property
    def tick(self) -> int:
        """Ticks stepped so far."""
    @property
    def time(self) -> float:
        """Simulated time, s (tick × 0.1)."""
    @property
    def robots(self) -> int:
        """Number of robots N."""
    def __len__(self) -> int: ...
    @property
    def seed(self) -> int:
        """The run's seed."""
    @property
    def scenario_toml(self) -> str:
        """The scenario, as the text of a scenario file."""
    @property
    def arena_radius(self) -> float:
        """Wall radius, m."""
    @property
    def wheel_speed(self) -> float:
        """Cruise wheel speed s, m/s (0.1 in both profiles): what
        :meth:`drive` accepts."""
    @property
    def sites(self) -> List[Dict[str, Any]]:
        """The sites: dicts with colour ("black"/"white"), x, y, radius (m)."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Robot centres, m: a new array of shape (N, 2)."""
    @property
    def headings(self) -> npt.NDArray[np.float64]:
        """Headings, rad in (−π, π]: a new array of shape (N,)."""
    @property
    def states(self) -> npt.NDArray[np.uint8]:
        """Controller states: 0 random walk, 1 stay (walk-in included),
        2 leave; a new array of shape (N,)."""
    @property
    def informed(self) -> npt.NDArray[np.bool_]:
        """Which robots are informed: a new array of shape (N,)."""
    @property
    def ids(self) -> npt.NDArray[np.uint32]:
        """The identity of the robot in each slot: a new array of shape (N,)."""
    def place(self, i: int, x: float, y: float) -> None:
        """Moves robot ``i`` to (x, y), m (the viewer's drag). A point
        outside the wall is moved onto it; one more than 100 arena radii
        out, or not finite, raises ValueError. Overlaps are resolved."""
    def set_heading(self, i: int, theta: float) -> None:
        """Turns robot ``i`` to heading ``theta``, rad (finite)."""
    def set_informed(self, i: int, informed: bool) -> None:
        """Makes robot ``i`` informed (it never rests on white) or not."""
    def drive(self, i: int, left: float, right: float) -> None:
        """Overrides robot ``i``'s controller with wheel speeds, m/s, until
        :meth:`release`: (0, 0) still, (s, s) forward (1 cm a tick), (−s, s)
        turn left (counter-clockwise), (s, −s) turn right, with s =
        :attr:`wheel_speed`. Other speeds raise ValueError: the foot-bot's
        controller has only these four motions."""
    def release(self, i: int) -> None:
        """Hands robot ``i`` back to its controller."""
    def site_counts(self) -> npt.NDArray[np.uint32]:
        """Robots aggregated on each site now (in Stay, centre on the site)."""
    def phi(self) -> Tuple[float, float]:
        """(Φ_b, Φ_w): the largest aggregate on a black and on a white site,
        as fractions of N."""
    def snapshot(self) -> Snapshot:
        """Saves the whole state (tick, robots, controllers, random streams)."""
    def restore(self, snapshot: Snapshot) -> None:
        """Returns to a saved state; stepping on from it gives the same bits
        as stepping on from where it was taken."""
    def copy(self) -> World:
        """An independent copy of this world."""
    def __copy__(self) -> World: ...
    def __deepcopy__(self, _memo: Optional[Dict[int, Any]] = None) -> World: ...

def _run(
    *,
    arena: Optional[_Arena] = None,
    robots: Optional[int] = None,
    informed: Optional[float] = None,
    profile: Optional[str] = None,
    scenario: Optional[_Scenario] = None,
    seed: Optional[int] = None,
    ticks: Optional[int] = None,
    sample_every: Optional[int] = None,
    params: Optional[Mapping[str, Any]] = None,
    threads: int = 0,
    controller: Optional[Any] = None,
) -> Dict[str, Any]: ...
def _scenario_toml(
    *,
    arena: Optional[_Arena] = None,
    robots: Optional[int] = None,
    informed: Optional[float] = None,
    profile: Optional[str] = None,
    scenario: Optional[_Scenario] = None,
    ticks: Optional[int] = None,
    sample_every: Optional[int] = None,
    params: Optional[Mapping[str, Any]] = None,
) -> str: ...
_Observer = Callable[[str, Any], Any]

def _sweep(
    plan: Any,
    *,
    store: _Path,
    profile: Optional[str] = None,
    quick: bool = False,
    jobs: int = 0,
    shard: Optional[Tuple[int, int]] = None,
    observer: Optional[_Observer] = None,
    command: Optional[str] = None,
    controller: Optional[Any] = None,
) -> Dict[str, Any]: ...
def _plan_info(plan: Any, *, profile: Optional[str] = None, quick: bool = False) -> Dict[str, Any]: ...
def _store_info(path: _Path) -> Dict[str, Any]: ...
def _store_runs(path: _Path) -> Dict[str, Any]: ...
def _store_table(path: _Path) -> List[Tuple[str, str, Any]]: ...
def _store_series(path: _Path, run_ids: Optional[List[int]] = None) -> Dict[str, Any]: ...
def _report(
    store: _Path,
    out: _Path,
    *,
    time_course_arena: Optional[_Arena] = None,
    time_course_robots: int = 100,
    ode: bool = True,
    ode_bootstrap: int = 200,
    observer: Optional[_Observer] = None,
    command: Optional[str] = None,
) -> Dict[str, Any]: ...
def _paper(
    *,
    out: _Path,
    quick: bool = False,
    profile: Optional[str] = None,
    jobs: int = 0,
    report_only: bool = False,
    ode_bootstrap: int = 200,
    runs: Optional[int] = None,
    ticks: Optional[int] = None,
    observer: Optional[_Observer] = None,
    command: Optional[str] = None,
) -> Dict[str, Any]: ...
def _study(
    plan: Any,
    *,
    out: _Path,
    quick: bool = False,
    jobs: int = 0,
    report_only: bool = False,
    observer: Optional[_Observer] = None,
    command: Optional[str] = None,
) -> Dict[str, Any]: ...
def _calibrate(
    *,
    out: _Path,
    target: Optional[_Path] = None,
    screen_runs: int = 20,
    refine_runs: int = 40,
    confirm_runs: int = 60,
    refine_factors: int = 4,
    reading: str = "drawn",
    ticks: int = 100000,
    jobs: int = 0,
    observer: Optional[_Observer] = None,
    command: Optional[str] = None,
) -> Dict[str, Any]: ...
def _score_stores(
    stores: List[_Path],
    *,
    target: Optional[_Path] = None,
) -> Dict[str, Any]: ...
def _compare(
    store: _Path,
    references: List[_Path],
    *,
    out: Optional[_Path] = None,
    observer: Optional[_Observer] = None,
) -> Dict[str, Any]: ...
def _ode_bifurcation(
    *,
    model: str = "paper",
    mu: Optional[float] = None,
    eps: Optional[float] = None,
    gamma: Optional[float] = None,
    sigma: Optional[float] = None,
    rho_min: float = 0.0,
    rho_max: float = 1.0,
    out: Optional[_Path] = None,
) -> List[Dict[str, Any]]: ...
def _ode_equilibria(
    rho: float,
    *,
    model: str = "paper",
    mu: Optional[float] = None,
    eps: Optional[float] = None,
    gamma: Optional[float] = None,
    sigma: Optional[float] = None,
) -> List[Dict[str, Any]]: ...
def _ode_integrate(
    rho: float,
    from_: Tuple[float, float],
    until: float,
    *,
    model: str = "paper",
    mu: Optional[float] = None,
    eps: Optional[float] = None,
    gamma: Optional[float] = None,
    sigma: Optional[float] = None,
    rtol: float = 1e-7,
    atol: float = 1e-10,
    max_steps: int = 1000000,
) -> Dict[str, Any]: ...
def _ode_fold_curve(
    vary: str,
    from_: float,
    to: float,
    *,
    points: int = 200,
    model: str = "paper",
    mu: Optional[float] = None,
    eps: Optional[float] = None,
    gamma: Optional[float] = None,
    sigma: Optional[float] = None,
    out: Optional[_Path] = None,
) -> Dict[str, Any]: ...
def _ode_master(
    *,
    arena: str = "I",
    profile: str = "paper",
    robots: int = 20,
    informed: float = 0.0,
    duration: float = 10000.0,
    grid: int = 200,
    pool: str = "both",
    packing: str = "turnover",
    seed: int = 1,
) -> Dict[str, Any]: ...
def _ode_master_store(
    store: _Path,
    *,
    pool: str = "both",
    grid: int = 200,
    bootstrap: int = 2000,
    seed: int = 1,
    packing: str = "turnover",
    measure: int = 0,
    arenas: Optional[List[str]] = None,
    max_states: int = 3000000,
) -> Dict[str, Any]: ...
def _ode_existence(
    store: _Path,
    *,
    pool: str = "exact",
    grid: int = 200,
    seed: int = 1,
    packing: str = "turnover",
    measure: int = 0,
) -> Dict[str, Any]: ...
