"""Reading a results store: :func:`open_store` and :class:`Store`.

The tables are those of ``roost export`` (docs/guide/store.md): the
runs table has one row per finished run and the series table one row per
run × sample, with the sampled ticks decoded. Every read opens the file
read-only, so a store can be read while a sweep writes to it; each access
sees the runs committed so far.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterable, List, Optional, Union

import numpy as np

from . import _optional, _roost

PathLike = Union[str, "os.PathLike[str]"]

#: Axis values that are columns of their own in the runs table.
_FIXED = ("arena", "robots", "informed", "profile")


class Store:
    """A roost results store (SQLite), read-only. See :func:`open_store`."""

    def __init__(self, path: PathLike) -> None:
        self.path: str = os.fspath(path)
        # Refuses a missing file or one that is not a roost store at once.
        self._info = _roost._store_info(self.path)

    def __repr__(self) -> str:
        return f"roost.Store({self.path!r})"

    @property
    def info(self) -> Dict[str, Any]:
        """The sweep row (plan_toml, plan_hash, roost_version, git_commit,
        master_seed, total_runs, created_at, command) and ``cells``, the
        planned cells (a list of dicts)."""
        return _roost._store_info(self.path)

    @property
    def total_runs(self) -> int:
        """Runs in the plan."""
        return int(self._info["total_runs"])

    def __len__(self) -> int:
        """Finished runs stored so far."""
        return int(len(_roost._store_runs(self.path)["run_id"]))

    def runs_columns(self) -> Dict[str, Any]:
        """The runs table as a dict of columns (numpy arrays, or lists for
        text and values that may be missing), without pandas. Keys as in
        :attr:`runs`; ``final_counts`` and ``site_colours`` are lists per
        run, ``params`` the axis values of each run, ``winner`` its winning
        kind or None and ``kinds`` a list per run of dicts (name, reading,
        largest, phi), one per kind of its arena."""
        cols = dict(_roost._store_runs(self.path))
        return cols

    @property
    def runs(self) -> Any:
        """One row per finished run, in run-id order: run_id, run_key,
        cell, arena, robots, informed (ρ_I), informed_count, profile,
        replicate, seed (uint64), ticks, sample_every, one column per further
        plan axis, phi_b, phi_w, first_tick_over_90 (nullable), winner (the
        kind of a > 90 % aggregate at the end, None for none), phi_<kind>
        and largest_<kind> per kind met in the store (NaN/NA where a run's
        arena lacks the kind), site_0, … (final counts; nullable where an
        arena has fewer sites), site_colours (the kind of each site,
        "black;white;…") and wall_seconds (s). Needs pandas."""
        pd = _optional.pandas("Store.runs")
        # The tidy table of `roost export`: the same columns, the same order.
        data: Dict[str, Any] = {}
        n = 0
        for name, kind, values in _roost._store_table(self.path):
            n = len(values)
            if isinstance(values, list) and kind in ("u32", "u64"):
                values = pd.array(values, dtype="UInt32" if kind == "u32" else "Int64")
            data[name] = values
        df = pd.DataFrame(data, index=pd.RangeIndex(n))
        return df

    @property
    def series(self) -> Any:
        """The sampled time course of every finished run: one row per run ×
        sample with run_id, tick, phi_b, phi_w, phi_<kind> per kind met in
        the store (NaN where a run's arena lacks it), site_0, … (nullable
        where an arena has fewer sites). Needs pandas. For a large store, read a few
        runs with :meth:`read_series`."""
        return self.read_series(None)

    def read_series(self, run_ids: Optional[Iterable[int]] = None) -> Any:
        """The series table of the runs ``run_ids`` (in that order), or of
        every finished run if None. Needs pandas."""
        pd = _optional.pandas("Store.series")
        ids = None if run_ids is None else [int(i) for i in run_ids]
        c = _roost._store_series(self.path, ids)
        data: Dict[str, Any] = {
            "run_id": c["run_id"],
            "tick": c["tick"],
            "phi_b": c["phi_b"],
            "phi_w": c["phi_w"],
        }
        for j, name in enumerate(c["kind_names"]):
            data[f"phi_{name}"] = c["kind_phi"][:, j]
        counts = c["counts"]
        sites = c["sites"]
        for k in range(counts.shape[1]):
            col = counts[:, k]
            valid = sites > k
            data[f"site_{k}"] = col if valid.all() else _masked(pd, col, valid)
        return pd.DataFrame(data)

    @property
    def cells(self) -> Any:
        """The planned cells: cell, cell_index, arena, robots, informed,
        profile, replicates (runs planned), scenario_toml. Needs pandas."""
        pd = _optional.pandas("Store.cells")
        return pd.DataFrame(_roost._store_info(self.path)["cells"])


def _masked(pd: Any, values: np.ndarray, valid: np.ndarray) -> Any:
    """A nullable UInt32 array: values where valid, NA elsewhere."""
    return pd.arrays.IntegerArray(values.astype(np.uint32), ~valid)


def open_store(path: PathLike) -> Store:
    """Opens the results store at ``path`` read-only (safe while a sweep
    writes to it). Raises FileNotFoundError if there is none and ValueError
    if the file is not a roost store."""
    return Store(path)
