"""One run: :func:`run` and its :class:`RunResult`."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _optional, _roost

#: A scenario: a scenario file's path, or a dict in the layout of one
#: (``{"robots": 30, "arena": {"preset": 2}, "params": {...}}``; ``version``
#: may be left out).
ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
#: A preset arena, as `roost run --arena`: 1, 2, 3 or "I", "II", "III", "best-of-n",
#: "flocking", "conflict-θ".
ArenaLike = Union[int, str]


@dataclass(frozen=True)
class RunResult:
    """The outcome of one run: the fields of ``roost run --json`` and the
    sampled time course.

    ``series`` holds the robots aggregated on each site (in Stay with the
    centre on the site) at each sampled tick: an array of shape
    (samples, sites), uint32. ``series_ticks`` holds the sampled ticks:
    ``sample_every, 2·sample_every, …`` and the last tick.
    """

    phi_b: float
    """Largest aggregate on a black site at the last tick, fraction of N."""
    phi_w: float
    """Largest aggregate on a white site at the last tick, fraction of N."""
    sites: List[Dict[str, Any]]
    """Per site: colour (its kind's name), x and y of the centre (m), radius
    (m), final count."""
    kinds: List[Dict[str, Any]]
    """Per kind of the arena, in its order: name, reading (ground sensor
    value), largest (its largest aggregate at the last tick, robots) and phi
    (largest / N)."""
    winner: Optional[str]
    """The kind of a > 90 % aggregate at the last tick, or None."""
    groups: List[Dict[str, Any]]
    """Per informed group (the ``informed`` shorthand first): name,
    proportion, robots and accepts (the kinds its robots rest on)."""
    ticks: int
    """Run length, ticks of 0.1 s."""
    sample_every: int
    """Sampling period of the series, ticks."""
    seed: int
    """The run's seed (the run is a pure function of scenario and seed)."""
    robots: int
    """Swarm size N."""
    informed: int
    """Number of informed robots, round(ρ_I N)."""
    informed_fraction: float
    """ρ_I, the proportion of informed robots."""
    profile: str
    """Parameter profile: "paper" or "argos-2018"."""
    controller: Dict[str, Any]
    """The controller the robots ran: ``{"name": ...}``, with ``params`` (a
    list of ``{name, value}``) for one that has them; ``aggregation`` is
    the built-in one."""
    arena: Optional[str]
    """The paper's arena "I", "II", "III", or None for a custom one."""
    arena_radius: float
    """Wall radius, m."""
    first_tick_over_90: Optional[int]
    """First sampled tick at which the largest aggregate held > 90 % of N."""
    wall_seconds: float
    """Wall time of the stepping alone, s (not part of the run's identity)."""
    robot_ticks_per_second: float
    """N × ticks / wall_seconds."""
    roost_version: str
    """The roost version that ran it."""
    series: np.ndarray = field(repr=False)
    """Per-site counts, shape (samples, sites), uint32."""
    series_ticks: np.ndarray = field(repr=False)
    """The sampled ticks, shape (samples,), uint64."""
    colours: Tuple[str, ...] = field(repr=False)
    """The kind (name) of each site, e.g. "black" or "white"."""
    scenario_toml: str = field(repr=False)
    """The resolved scenario, as a scenario file (reads back to the same run)."""
    flock: Optional[Dict[str, Any]] = field(default=None, repr=False)
    """The flocking metrics of a run with lights, as ``roost run --json``
    gives them (docs/MODEL.md §10.4): per light its final ``distance``,
    ``reached``, ``reach_tick``, ``bearing``, ``polarisation``,
    ``cohesion``, ``groups``, ``largest_group`` and their ``series``;
    None without lights."""

    @property
    def final_counts(self) -> List[int]:
        """Robots aggregated on each site at the last tick."""
        return [s["count"] for s in self.sites]

    def phi_series(self) -> Tuple[np.ndarray, np.ndarray]:
        """(Φ_b, Φ_w) at every sampled tick, as float64 arrays."""
        return _phis(self.series, self.colours, self.robots)

    def to_dict(self) -> Dict[str, Any]:
        """The object ``roost run --json`` prints, key for key."""
        return {
            "roost_version": self.roost_version,
            "phi_b": self.phi_b,
            "phi_w": self.phi_w,
            "sites": [dict(s) for s in self.sites],
            "kinds": [dict(k) for k in self.kinds],
            "winner": self.winner,
            "groups": [dict(g) for g in self.groups],
            "ticks": self.ticks,
            "sample_every": self.sample_every,
            "seed": self.seed,
            "robots": self.robots,
            "informed": self.informed,
            "informed_fraction": self.informed_fraction,
            "profile": self.profile,
            "controller": json.loads(json.dumps(self.controller)),
            "arena": self.arena,
            "arena_radius": self.arena_radius,
            "first_tick_over_90": self.first_tick_over_90,
            "wall_seconds": self.wall_seconds,
            "robot_ticks_per_second": self.robot_ticks_per_second,
            **({"flock": json.loads(json.dumps(self.flock))} if self.flock is not None else {}),
        }

    def to_pandas(self) -> Any:
        """The series as a DataFrame with the columns of ``roost run
        --series``: tick, phi_b, phi_w, site_0, site_1, … (needs pandas)."""
        pd = _optional.pandas("RunResult.to_pandas()")
        phi_b, phi_w = self.phi_series()
        data: Dict[str, Any] = {"tick": self.series_ticks, "phi_b": phi_b, "phi_w": phi_w}
        for k in range(self.series.shape[1]):
            data[f"site_{k}"] = self.series[:, k]
        return pd.DataFrame(data)


def _phis(counts: np.ndarray, colours: Sequence[str], robots: int) -> Tuple[np.ndarray, np.ndarray]:
    """Φ_b and Φ_w per sample: the largest count over black and over white
    sites, divided by N (the core's formula, bit for bit)."""
    out = []
    for colour in ("black", "white"):
        cols = [k for k, c in enumerate(colours) if c == colour]
        if cols:
            best = counts[:, cols].max(axis=1).astype(np.float64)
        else:
            best = np.zeros(counts.shape[0], dtype=np.float64)
        out.append(best / float(robots))
    return out[0], out[1]


def run(
    *,
    arena: Optional[ArenaLike] = None,
    robots: Optional[int] = None,
    informed: Optional[float] = None,
    profile: Optional[str] = None,
    scenario: Optional[ScenarioLike] = None,
    seed: int = 1,
    ticks: Optional[int] = None,
    sample_every: Optional[int] = None,
    params: Optional[Mapping[str, Any]] = None,
    threads: int = 0,
    controller: Optional[Any] = None,
) -> RunResult:
    """Simulates one run, exactly as ``roost run`` with the same options.

    Options left out take ``roost run``'s defaults (arena 1, 20 robots,
    ρ_I = 0, profile "paper", 100,000 ticks, sampled every 100) or, with a
    ``scenario``, the scenario's values.

    Args:
        arena: the paper's experiment, 1, 2 or 3 (or "I", "II", "III"): 2, 3
            or 4 sites. Not with ``scenario``.
        robots: swarm size N. With an arena, the arena is sized for N
            (the paper's Table 1; other N scale it by sqrt(N/20)).
        informed: ρ_I in [0, 1]; the first round(ρ_I N) robots are informed.
        profile: "paper" (the published text) or "argos-2018" (the
            authors' code). Not with ``scenario``.
        scenario: a scenario file's path, or a dict in its layout.
        seed: the seed, 0 ≤ seed < 2**64.
        ticks: run length in ticks of 0.1 s.
        sample_every: sampling period of the series, ticks.
        params: parameter overrides by dotted path, applied last, e.g.
            ``{"controller.a": 2.6, "rab.range": 1.5}`` (units as in
            roost-core's params.rs).
        threads: threads stepping the run (only swarms of 8,192 robots or
            more use more than one); 0 = all cores.
        controller: a Python controller object in place of the built-in
            aggregation controller (docs/guide/controllers.md): called once
            per tick with every robot's observations, it returns every
            robot's wheel speeds. Its ``name`` and ``params`` become the
            scenario's ``[controller]`` (``python:<name>``).

    The GIL is released while the run steps; Ctrl-C raises
    KeyboardInterrupt within a few tens of milliseconds.
    """
    raw = _roost._run(
        arena=arena,
        robots=robots,
        informed=informed,
        profile=profile,
        scenario=scenario,
        seed=seed,
        ticks=ticks,
        sample_every=sample_every,
        params=params,
        threads=threads,
        controller=controller,
    )
    j = json.loads(raw["json"])
    return RunResult(
        phi_b=j["phi_b"],
        phi_w=j["phi_w"],
        sites=j["sites"],
        kinds=j["kinds"],
        winner=j["winner"],
        groups=j["groups"],
        ticks=j["ticks"],
        sample_every=j["sample_every"],
        seed=j["seed"],
        robots=j["robots"],
        informed=j["informed"],
        informed_fraction=j["informed_fraction"],
        profile=j["profile"],
        controller=j["controller"],
        arena=j["arena"],
        arena_radius=j["arena_radius"],
        first_tick_over_90=j["first_tick_over_90"],
        wall_seconds=j["wall_seconds"],
        robot_ticks_per_second=j["robot_ticks_per_second"],
        roost_version=j["roost_version"],
        series=raw["counts"],
        series_ticks=raw["ticks"],
        colours=tuple(raw["colours"]),
        scenario_toml=raw["scenario_toml"],
        flock=j.get("flock"),
    )


def scenario_toml(
    *,
    arena: Optional[ArenaLike] = None,
    robots: Optional[int] = None,
    informed: Optional[float] = None,
    profile: Optional[str] = None,
    scenario: Optional[ScenarioLike] = None,
    ticks: Optional[int] = None,
    sample_every: Optional[int] = None,
    params: Optional[Mapping[str, Any]] = None,
) -> str:
    """The scenario these options describe (those of :func:`run`), as the
    text of a scenario file, without running it."""
    return _roost._scenario_toml(
        arena=arena,
        robots=robots,
        informed=informed,
        profile=profile,
        scenario=scenario,
        ticks=ticks,
        sample_every=sample_every,
        params=params,
    )
