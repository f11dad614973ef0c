"""The macroscopic ODE model of aggregation with informed robots
(docs/MODEL.md §7, docs/ODE.md), as ``roost ode`` analyses it.

The model is in fractions of the swarm: Φ_b and Φ_w, the fractions resting
on black and white. Its parameters are the joining rate ``mu`` (1/s,
default 0.001), the leaving rate ``eps`` (1/s, default 0.01), the cohesion
``gamma`` (dimensionless, default 1667) and the site capacity ``sigma`` =
S/N (default 2). ``model`` is "paper" (the paper's model) or
"two-population" (informed and non-informed robots tracked apart). Time is
in seconds. Results are dicts of floats and numpy arrays.

Bad values raise ValueError with the library's message, e.g.
``rho = 1.5: must be in [0, 1]`` (the command line prints it after the
flag: ``--rho: rho = 1.5: ...``).
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from . import _roost

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["bifurcation", "equilibria", "fold_curve", "existence", "integrate", "master", "master_against"]


def bifurcation(
    *,
    model: str = "paper",
    mu: Optional[float] = None,
    eps: Optional[float] = None,
    gamma: Optional[float] = None,
    sigma: Optional[float] = None,
    rho_min: float = 0.0,
    rho_max: float = 1.0,
    out: Optional[PathLike] = None,
) -> List[Dict[str, Any]]:
    """Bifurcation diagrams of Φ_b against ρ_I in [rho_min, rho_max]: the
    paper's six panels if no parameter is given, else one panel for these
    parameters (the others at their defaults).

    Each panel is a dict: model, mu, eps, gamma, sigma, rho_min, rho_max,
    branches (a list of dicts of arrays rho, phi_b, phi_w and stable, in
    arclength order) and folds (a list of dicts rho, phi_b, phi_w: the
    saddle-node points, by ρ). With ``out``, also draws
    ``out/bifurcation.svg`` and ``.png``.
    """
    return list(
        _roost._ode_bifurcation(
            model=model, mu=mu, eps=eps, gamma=gamma, sigma=sigma,
            rho_min=rho_min, rho_max=rho_max,
            out=None if out is None else os.fspath(out),
        )
    )


def equilibria(
    rho: float,
    *,
    model: str = "paper",
    mu: Optional[float] = None,
    eps: Optional[float] = None,
    gamma: Optional[float] = None,
    sigma: Optional[float] = None,
) -> List[Dict[str, Any]]:
    """Every equilibrium in the simplex at ρ_I = ``rho``: dicts with rho,
    phi_b, phi_w, state (the full state, an array), eigenvalues (complex
    array, 1/s, largest real part first), stability ("stable" or
    "unstable") and residual (max-norm of the right-hand side, 1/s)."""
    return list(
        _roost._ode_equilibria(rho, model=model, mu=mu, eps=eps, gamma=gamma, sigma=sigma)
    )


def integrate(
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
    max_steps: int = 1_000_000,
) -> Dict[str, Any]:
    """The time course from (Φ_b, Φ_w) = ``from_`` at t = 0 to t = ``until``
    seconds (``roost ode integrate --from PHI_B,PHI_W --until T``), with the
    stiff Rosenbrock 2(3) integrator. Returns a dict: model, rho, t (s, at
    each accepted step), phi_b, phi_w and state (steps × the model's
    dimension)."""
    start = tuple(from_)
    if len(start) != 2:
        raise ValueError(f"from_ = {from_!r}: expected a pair (phi_b, phi_w)")
    return dict(
        _roost._ode_integrate(
            rho, (start[0], start[1]), until, model=model, mu=mu, eps=eps, gamma=gamma,
            sigma=sigma, rtol=rtol, atol=atol, max_steps=max_steps,
        )
    )


def fold_curve(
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
    out: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """The critical ρ_I of the saddle-node against ``vary`` ("gamma", "mu"
    with eps fixed, or "sigma"), over ``points`` values geometrically spaced
    from ``from_`` to ``to`` (like numpy.geomspace). Returns a dict: model,
    vary, from, to, base (the fixed parameters) and curves (the continuous
    pieces, each a dict of arrays value, mu_over_eps, rho, phi_b, phi_w).
    With ``out``, also draws ``out/fold-curve-VARY.svg`` and ``.png``."""
    return dict(
        _roost._ode_fold_curve(
            vary, from_, to, points=points, model=model, mu=mu, eps=eps, gamma=gamma,
            sigma=sigma, out=None if out is None else os.fspath(out),
        )
    )


def master(
    *,
    arena: str = "I",
    profile: str = "paper",
    robots: int = 20,
    informed: float = 0.0,
    duration: float = 10_000.0,
    grid: int = 200,
    pool: str = "both",
    packing: str = "turnover",
    seed: int = 1,
) -> Dict[str, Any]:
    """The master equation of the FSM model (docs/ODE.md §13) for ``arena``
    ("I", "II" or "III") with ``robots`` robots, a share ``informed`` of them informed, from an
    empty arena over ``duration`` seconds (``roost ode master --json``
    without a store). ``pool`` is "mixed" (white recruits the share
    1 − ρ_I of every free robot, the ODE's approximation), "exact" (the
    informed counted apart) or "both".

    Returns a dict: scenario (arena, profile, robots, informed,
    informed_count, duration) and forecasts, one per pool, each with pool, states,
    p_black, p_white, p_consensus (probabilities of a > 90 % aggregate at
    the end), mean_phi, largest (P(the largest site holds k robots),
    k = 0..N), t90_quartiles (s, None where fewer runs get there), times
    and reached (the distribution function of the time to 90 %)."""
    return dict(
        _roost._ode_master(
            arena=arena, profile=profile, robots=robots, informed=informed,
            duration=duration, grid=grid, pool=pool, packing=packing, seed=seed,
        )
    )


def master_against(
    store: PathLike,
    *,
    pool: str = "both",
    grid: int = 200,
    bootstrap: int = 2000,
    seed: int = 1,
    packing: str = "turnover",
    measure: int = 0,
    arenas: Optional[Sequence[str]] = None,
    max_states: int = 3_000_000,
) -> Dict[str, Any]:
    """The master equation of the FSM model against every cell of
    ``store`` in ``arenas`` (default: every arena it has; ``roost ode
    master --store``: the same numbers as its master.json). With
    ``measure`` > 0 also the semi-empirical model, its rates measured in
    that many runs per condition. A condition whose chain would have more
    than ``max_states`` states is returned unsolved, with the reason.

    Returns a dict with conditions: one per condition, model and pool,
    each with condition, model, pool, profile, robots, sites (kind and
    rates index per site), rates (per site geometry), unsolved, cells (per ρ_I: the
    shares black, white, consensus and white_eligible as runs, of,
    interval, model and the binomial p; the KS distances largest and time
    with their bootstrap p; sim_median and model_median, s) and targets."""
    return dict(
        _roost._ode_master_store(
            os.fspath(store), pool=pool, grid=grid, bootstrap=bootstrap, seed=seed,
            packing=packing, measure=measure,
            arenas=None if arenas is None else list(arenas), max_states=max_states,
        )
    )


def existence(
    store: PathLike,
    *,
    pool: str = "exact",
    grid: int = 200,
    seed: int = 1,
    packing: str = "turnover",
    measure: int = 0,
) -> Dict[str, Any]:
    """Where the white state exists (``roost ode existence --store``; the
    same numbers as its existence.json): ``store`` must hold runs with the
    resting start (``resting_on = "white"``, plans/existence.toml).

    Returns a dict with conditions, each with condition, robots, cells (per
    ρ_I: survived of runs, the Wilson interval, the Kaplan–Meier median
    lifetime in s or None, and each master equation's probability that the
    white aggregate lasts), bracket (last, next: the runs' existence
    bracket) and models (each model's limit, bracket and error)."""
    return dict(
        _roost._ode_existence(
            os.fspath(store), pool=pool, grid=grid, seed=seed, packing=packing,
            measure=measure,
        )
    )
