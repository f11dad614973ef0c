"""The study's commands from Python are the command line's: the same library
call (roost-pipeline) behind `roost paper`/`roost.paper`, `roost study`/
`roost.study`, `roost report`/`roost.report` and `roost calibrate`/
`roost.calibrate`. Each pair runs the same small job into two folders, and
every file it writes must be the same, but for the command line each
records and the run times."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path
from typing import Dict, List, Tuple

import pytest

import roost
from conftest import Cli

STUDY_PLAN = """version = 1
name = "pipeline"
replicates = 2
[base]
robots = 20
ticks = 1200
[axes]
arena = ["I", "II"]
informed = [0.0, 0.5]
"""

# The command that made a file, and times, differ by design.
VOLATILE = [
    re.compile(r"(command</dt><dd><code>)[^<]*(</code>)"),
    re.compile(r"()python: roost\.[a-z]+\(.*?\)()"),
    re.compile(r"()\S*roost (?:paper|study|report|calibrate|sweep)[^\n<\"]*()"),
    re.compile(r"()\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ()"),
    re.compile(r"(\b)\d+(?:\.\d+)? s\b()"),
]


def masked(text: str) -> str:
    for v in VOLATILE:
        text = v.sub(r"\1…\2", text)
    return text


def files(root: Path) -> Dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        # Stores hold their own command and times: compared by stored_runs.
        if p.is_file() and ".sqlite" not in p.name
    }


def assert_same_outputs(a: Path, b: Path) -> None:
    fa, fb = files(a), files(b)
    assert sorted(fa) == sorted(fb), "the two calls wrote different files"
    for name in fa:
        if name.endswith((".png", ".gif")):
            continue  # rasters of the same SVGs; compared through the SVGs
        x, y = fa[name], fb[name]
        if name.endswith((".html", ".txt", ".svg", ".csv", ".toml")):
            xs, ys = masked(x.decode()).splitlines(), masked(y.decode()).splitlines()
            first = next((k for k, (p, q) in enumerate(zip(xs, ys)) if p != q), min(len(xs), len(ys)))
            assert xs == ys, f"{name} differs at line {first + 1}: {xs[first:first + 1]} != {ys[first:first + 1]}"
        else:
            assert x == y, f"{name} differs"


def stored_runs(store: Path) -> List[Tuple]:
    with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
        return db.execute(
            "SELECT run_id, run_key, seed, phi_b, phi_w, first_tick_over_90, final_counts, kinds_json "
            "FROM runs ORDER BY run_id"
        ).fetchall()


def test_study_is_the_command_lines(cli: Cli, tmp_path: Path) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text(STUDY_PLAN)
    cli.run("study", "--plan", str(plan), "--out", str(tmp_path / "cli"), "--quiet")
    r = roost.study(plan, tmp_path / "py", progress=False, quiet=True)
    assert r["sweep"]["done_now"] == 8 and r["report"]["runs"] == 8
    assert stored_runs(tmp_path / "cli" / "roost.sqlite") == stored_runs(tmp_path / "py" / "roost.sqlite")
    assert_same_outputs(tmp_path / "cli", tmp_path / "py")
    # Rerunning resumes: nothing left to run.
    again = roost.study(plan, tmp_path / "py", progress=False, quiet=True)
    assert again["sweep"]["done_now"] == 0 and again["sweep"]["already_present"] == 8


def test_paper_is_the_command_lines(cli: Cli, tmp_path: Path) -> None:
    trial = ["--quick", "--runs", "1", "--ticks", "400", "--ode-bootstrap", "2"]
    cli.run("paper", *trial, "--out", str(tmp_path / "cli"), "--quiet")
    r = roost.paper(tmp_path / "py", quick=True, runs=1, ticks=400, ode_bootstrap=2,
                    progress=False, quiet=True)
    assert r["sweep"]["total"] == 99 and r["report"]["runs"] == 99
    assert (tmp_path / "py" / "ode" / "bifurcation.svg").exists()
    assert stored_runs(tmp_path / "cli" / "roost.sqlite") == stored_runs(tmp_path / "py" / "roost.sqlite")
    assert_same_outputs(tmp_path / "cli", tmp_path / "py")


def test_report_with_its_ode_page_is_the_command_lines(cli: Cli, tmp_path: Path) -> None:
    store = tmp_path / "s.sqlite"
    roost.sweep({"replicates": 3, "base": {"robots": 20, "ticks": 3000},
                 "axes": {"informed": [0.0, 0.2, 0.5, 0.8]}}, store=store, progress=False)
    cli.run("report", "--store", str(store), "--out", str(tmp_path / "cli"), "--ode-bootstrap", "3", "--quiet")
    roost.report(store, tmp_path / "py", ode_bootstrap=3, quiet=True)
    assert_same_outputs(tmp_path / "cli", tmp_path / "py")


def test_calibrate_is_the_command_lines(cli: Cli, tmp_path: Path) -> None:
    small = dict(screen_runs=1, refine_runs=1, confirm_runs=1, refine_factors=1, ticks=200)
    flags = [x for k, v in small.items() for x in (f"--{k.replace('_', '-')}", str(v))]
    p = cli.run("calibrate", *flags, "--out", str(tmp_path / "cli"), "--quiet")
    c = roost.calibrate(tmp_path / "py", progress=False, quiet=True, **small)
    assert c["summary"] == p.stdout and "Best configuration" in c["summary"]
    # Ranked by the figures' reading by default, both readings scored.
    assert c["summary"].startswith("Ranked by the drawn reading")
    header = (tmp_path / "py" / "configurations.csv").read_text().splitlines()[0].split(",")
    assert {"strict_deviance", "drawn_deviance", "drawn_claims_reproduced"} <= set(header)
    assert_same_outputs(tmp_path / "cli", tmp_path / "py")
    for stage in ("screen", "refine", "confirm", "held-out"):
        name = f"{stage}.sqlite"
        assert stored_runs(tmp_path / "cli" / name) == stored_runs(tmp_path / "py" / name), name
    # A rerun with other settings is refused before it writes anything,
    # naming the option.
    before = files(tmp_path / "py")
    with pytest.raises(ValueError, match=r"^refine_runs = 2: expected 1, the runs per cell"):
        roost.calibrate(tmp_path / "py", progress=False, quiet=True, **dict(small, refine_runs=2))
    assert files(tmp_path / "py") == before
    msg = cli.error("calibrate", *flags[:2], "--refine-runs", "2", *flags[4:], "--out", str(tmp_path / "cli"))
    assert msg.startswith("refine_runs = 2: expected 1, the runs per cell"), msg
    with pytest.raises(ValueError, match=r'^reading = "sideways": expected "drawn" or "strict"'):
        roost.calibrate(tmp_path / "py", progress=False, quiet=True, reading="sideways", **small)
    assert files(tmp_path / "py") == before


def test_the_limits_are_the_command_lines(cli: Cli, tmp_path: Path) -> None:
    msg = cli.error("sweep", "--preset", "quick", "--store", str(tmp_path / "s.sqlite"), "--jobs", "100000")
    with pytest.raises(ValueError) as e:
        roost.sweep("quick", store=tmp_path / "s.sqlite", jobs=100000, progress=False)
    assert str(e.value) == msg and msg.startswith("jobs = 100000: expected at most")
    assert not (tmp_path / "s.sqlite").exists()


def test_score_stores_is_the_command_lines(cli: Cli, tmp_path: Path) -> None:
    store = tmp_path / "s.sqlite"
    roost.sweep({"replicates": 3, "base": {"robots": 20, "ticks": 2000},
                 "axes": {"informed": [0.0, 0.2]}}, store=store, progress=False)
    p = cli.run("calibrate", "--score", str(store))
    s = roost.score_stores([store])
    assert s["text"] == p.stdout
    (row,) = s["scores"]
    assert row["runs"] == (3, 3) and row["store"] == str(store)
    lo, hi = row["drawn"]["interval"]
    assert lo <= row["drawn"]["deviance"] <= hi
    # A store without the fit's cells (N = 30) is refused by name.
    other = tmp_path / "n30.sqlite"
    roost.sweep({"replicates": 1, "base": {"robots": 30, "ticks": 200}}, store=other, progress=False)
    with pytest.raises(ValueError, match=r"^score = .*n30.sqlite: expected a store with the fit's cells"):
        roost.score_stores([other])
