"""roost.run: the same bits as `roost run --json --series`, the result's
fields and arrays, bad input with the command line's messages, the GIL
released and Ctrl-C."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import roost
from conftest import Cli, interrupt_after, series_csv

# Fields of `roost run --json` that are the run's identity (not its timing).
IDENTITY = [
    "roost_version", "phi_b", "phi_w", "sites", "kinds", "winner", "groups", "ticks",
    "sample_every", "seed", "robots", "informed", "informed_fraction", "profile", "arena", "arena_radius", "first_tick_over_90",
]

SCENARIO_TOML = """version = 1
profile = "argos-2018"
robots = 30
informed = 0.5
ticks = 4000
sample_every = 70
[arena]
radius = 4.0
[[arena.sites]]
colour = "black"
x = 0.0
y = 1.5
radius = 1.0
[[arena.sites]]
colour = "white"
x = 0.0
y = -1.5
radius = 0.7
[params.controller]
a = 3.0
"""

SCENARIO_DICT: Dict[str, Any] = {
    "profile": "argos-2018",
    "robots": 30,
    "informed": 0.5,
    "ticks": 4000,
    "sample_every": 70,
    "arena": {
        "radius": 4.0,
        "sites": [
            {"colour": "black", "x": 0.0, "y": 1.5, "radius": 1.0},
            {"colour": "white", "x": 0.0, "y": -1.5, "radius": 0.7},
        ],
    },
    "params": {"controller": {"a": 3.0}},
}


def cli_args(kw: Dict[str, Any]) -> List[str]:
    args: List[str] = []
    for k, v in kw.items():
        if k == "params":
            for pk, pv in v.items():
                args += ["--set", f"{pk}={pv}"]
        else:
            args += [f"--{k.replace('_', '-')}", str(v)]
    return args


def assert_same_as_cli(cli: Cli, tmp_path: Path, kw: Dict[str, Any], args: List[str]) -> roost.RunResult:
    csv = tmp_path / "series.csv"
    j = cli.json("run", *args, "--json", "--series", str(csv))
    r = roost.run(**kw)
    d = r.to_dict()
    for key in IDENTITY:
        assert d[key] == j[key], (key, d[key], j[key])
    assert set(d) == set(j)
    rows = series_csv(csv)
    assert rows[0] == ["tick", "phi_b", "phi_w"] + [f"site_{k}" for k in range(len(r.sites))]
    body = rows[1:]
    assert r.series.shape == (len(body), len(r.sites))
    assert r.series_ticks.tolist() == [int(x[0]) for x in body]
    assert r.series.tolist() == [[int(c) for c in x[3:]] for x in body]
    phi_b, phi_w = r.phi_series()
    # The CSV holds the shortest decimal that reads back to the same bits.
    assert phi_b.tolist() == [float(x[1]) for x in body]
    assert phi_w.tolist() == [float(x[2]) for x in body]
    assert r.series[-1].tolist() == r.final_counts
    return r


@pytest.mark.parametrize(
    "kw",
    [
        dict(arena=1, robots=20, informed=0.2, ticks=6000, seed=3),
        dict(arena=2, robots=50, informed=0.6, ticks=3000, seed=11, sample_every=250),
        dict(arena=3, robots=100, informed=0.7, ticks=2000, seed=7, profile="argos-2018"),
        dict(arena=1, robots=33, ticks=2500, seed=2**64 - 1, sample_every=7),
        dict(arena=1, robots=20, informed=0.3, ticks=3000, params={"controller.a": 2.6, "rab.range": 1.5}),
        dict(robots=10_000, informed=0.1, ticks=20, sample_every=5),  # stepped in parallel
    ],
    ids=["arena1", "arena2", "arena3-argos", "max-seed", "params", "parallel"],
)
def test_bit_identical_to_the_cli(cli: Cli, tmp_path: Path, kw: Dict[str, Any]) -> None:
    assert_same_as_cli(cli, tmp_path, kw, cli_args(kw))


def test_a_scenario_file_and_the_same_dict_give_the_cli_bits(cli: Cli, tmp_path: Path) -> None:
    f = tmp_path / "arena.toml"
    f.write_text(SCENARIO_TOML)
    r = assert_same_as_cli(cli, tmp_path, dict(scenario=f, seed=5), ["--scenario", str(f), "--seed", "5"])
    assert r.arena is None and r.profile == "argos-2018" and r.informed == 15
    # str and os.PathLike paths, and the dict in the file's layout.
    assert roost.run(scenario=str(f), seed=5).to_dict()["sites"] == r.sites
    d = roost.run(scenario=SCENARIO_DICT, seed=5)
    assert d.series.tolist() == r.series.tolist()
    assert (d.phi_b, d.phi_w, d.first_tick_over_90) == (r.phi_b, r.phi_w, r.first_tick_over_90)
    # Options override the file, as on the command line.
    o = assert_same_as_cli(
        cli, tmp_path, dict(scenario=f, robots=40, ticks=1000),
        ["--scenario", str(f), "--robots", "40", "--ticks", "1000"],
    )
    assert o.robots == 40


def test_defaults_are_the_command_lines(cli: Cli) -> None:
    toml = roost.scenario_toml()
    assert "robots = 20" in toml and "ticks = 100000" in toml and "sample_every = 100" in toml
    r = roost.run(ticks=500)
    assert (r.arena, r.robots, r.informed, r.profile, r.seed) == ("I", 20, 0, "paper", 1)


def test_result_fields_and_arrays() -> None:
    r = roost.run(arena=2, robots=20, informed=0.25, ticks=1050, sample_every=100, seed=4)
    assert r.series.dtype == np.uint32 and r.series.shape == (11, 3)
    assert r.series_ticks.dtype == np.uint64
    assert r.series_ticks.tolist() == list(range(100, 1001, 100)) + [1050]
    assert r.colours == ("black", "white", "white")
    assert r.informed == 5 and r.informed_fraction == 0.25
    assert r.wall_seconds > 0 and r.robot_ticks_per_second > 0
    assert "version = 1" in r.scenario_toml


def test_the_resolved_scenario_reads_back_to_the_same_run() -> None:
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    r = roost.run(arena=2, robots=20, informed=0.25, ticks=1050, seed=4, params={"controller.b": 1.5})
    again = roost.run(scenario=tomllib.loads(r.scenario_toml), seed=4)
    assert again.series.tolist() == r.series.tolist()
    assert again.to_dict()["sites"] == r.sites


def test_to_pandas_has_the_series_csv_columns() -> None:
    pd = pytest.importorskip("pandas")
    r = roost.run(arena=3, robots=20, informed=0.5, ticks=2000, seed=9)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["tick", "phi_b", "phi_w", "site_0", "site_1", "site_2", "site_3"]
    assert df.tick.tolist() == r.series_ticks.tolist()
    assert df[["site_0", "site_1", "site_2", "site_3"]].to_numpy().tolist() == r.series.tolist()


def test_to_pandas_without_pandas_says_what_to_install(no_pandas: None) -> None:
    r = roost.run(ticks=200)
    with pytest.raises(ImportError, match="needs pandas.*pip install pandas"):
        r.to_pandas()


@pytest.mark.parametrize(
    "kw,args",
    [
        (dict(informed=1.5), ["--informed", "1.5"]),
        (dict(informed=float("nan")), ["--informed", "NaN"]),
        (dict(robots=0), ["--robots", "0"]),
        (dict(ticks=0), ["--ticks", "0"]),
        (dict(sample_every=0), ["--sample-every", "0"]),
        (dict(robots=5000, arena=1, informed=0.0, params={"controller.a": -1.0}),
         ["--robots", "5000", "--set", "controller.a=-1.0"]),
        (dict(params={"controller.nope": 1}), ["--set", "controller.nope=1"]),
        (dict(params={"rab.range": "far"}), ["--set", "rab.range=far"]),
    ],
)
def test_bad_values_raise_value_error_with_the_cli_message(cli: Cli, kw: Dict[str, Any], args: List[str]) -> None:
    # Short runs: only the message matters.
    if "ticks" not in kw:
        kw, args = dict(kw, ticks=10), ["--ticks", "10", *args]
    expected = cli.error("run", *args)
    with pytest.raises(ValueError) as e:
        roost.run(**kw)
    assert str(e.value) == expected


def test_bad_scenario_files_raise_with_the_cli_message(cli: Cli, tmp_path: Path) -> None:
    cases = {
        "unknown.toml": "version = 1\nrobots = 20\nspeed = 3\n",
        "crowded.toml": "version = 1\nrobots = 500\n[arena]\nradius = 2.0\n",
        "version.toml": "version = 2\n",
        "syntax.toml": "version = 1\nrobots = [\n",
    }
    for name, text in cases.items():
        f = tmp_path / name
        f.write_text(text)
        expected = cli.error("run", "--scenario", str(f))
        with pytest.raises(ValueError) as e:
            roost.run(scenario=f)
        assert str(e.value) == expected, name
    missing = tmp_path / "missing.toml"
    expected = cli.error("run", "--scenario", str(missing))
    with pytest.raises(FileNotFoundError) as e:
        roost.run(scenario=missing)
    assert str(e.value) == expected


def test_bad_arguments_name_the_argument() -> None:
    with pytest.raises(ValueError, match=r'^arena = 4: expected an arena "I", "II", "III" \(or 1, 2, 3\), "best-of-n"'):
        roost.run(arena=4)
    with pytest.raises(ValueError, match=r'^arena = "IV": expected an arena "I", "II", "III"'):
        roost.run(arena="IV")
    with pytest.raises(ValueError, match=r'^profile = "fast": expected "paper" or "argos-2018"'):
        roost.run(profile="fast")
    with pytest.raises(ValueError, match=r"^robots = -1: expected an integer in 1..=4294967295"):
        roost.run(robots=-1)
    with pytest.raises(ValueError, match=r"^robots = 4294967296"):
        roost.run(robots=2**32)
    with pytest.raises(ValueError, match=r"^seed = -1: expected an integer in 0..="):
        roost.run(seed=-1)
    with pytest.raises(ValueError, match=r"^ticks = -5: expected an integer ≥ 1"):
        roost.run(ticks=-5)
    with pytest.raises(ValueError, match=r"^arena = I: expected no arena with a scenario"):
        roost.run(arena=1, scenario={"robots": 20})
    with pytest.raises(ValueError, match=r"^profile = paper: expected no profile with a scenario"):
        roost.run(profile="paper", scenario={"robots": 20})
    with pytest.raises(TypeError, match="robots: expected an int, got str"):
        roost.run(robots="20")
    with pytest.raises(TypeError):
        roost.run(informed="0.2")
    with pytest.raises(TypeError, match="params: expected a dict"):
        roost.run(params=[("controller.a", 2.0)])
    with pytest.raises(TypeError, match=r"controller.a: expected a number, str, bool, list or dict, got NoneType"):
        roost.run(params={"controller.a": None})
    with pytest.raises(TypeError, match="scenario: expected a str or os.PathLike path"):
        roost.run(scenario=3)
    with pytest.raises(TypeError):
        roost.run(1)  # type: ignore[misc]  # keyword-only


def test_numpy_scalars_are_accepted() -> None:
    a = roost.run(robots=np.int64(20), informed=np.float64(0.2), ticks=np.uint32(500), seed=np.int32(2))
    b = roost.run(robots=20, informed=0.2, ticks=500, seed=2)
    assert a.series.tolist() == b.series.tolist()


def test_the_gil_is_released_while_it_runs() -> None:
    done = threading.Event()
    out: List[roost.RunResult] = []

    def work() -> None:
        out.append(roost.run(arena=1, robots=100, ticks=60_000, seed=1))
        done.set()

    t = threading.Thread(target=work)
    t.start()
    spins = 0
    while not done.is_set():
        spins += 1
    t.join()
    # Holding the GIL, the run would have starved this loop; released, the
    # loop spins the whole time (about 10^6 times a second).
    assert out and out[0].ticks == 60_000
    assert spins > 1000, spins


def test_ctrl_c_raises_keyboard_interrupt_promptly() -> None:
    interrupt_after(0.3)
    t = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        roost.run(arena=1, robots=100, ticks=100_000_000)
    assert time.monotonic() - t < 5.0


def test_sizes_beyond_their_bounds_raise_value_errors_not_panics() -> None:
    # u64::MAX ticks or sampling period: a ValueError naming the field, as
    # `roost run` exits 2 (it used to raise PanicException).
    with pytest.raises(ValueError, match=r"^sample_every = 18446744073709551615: expected at most"):
        roost.run(arena=1, robots=5, ticks=10, sample_every=2**64 - 1)
    with pytest.raises(ValueError, match=r"^ticks = 1000000000001: expected at most"):
        roost.run(arena=1, robots=5, ticks=10**12 + 1)
    # Threads: the command line's bound, checked before any is started.
    for threads in (2000, 100000):
        with pytest.raises(ValueError, match=rf"^threads = {threads}: expected at most"):
            roost.run(arena=1, robots=5, ticks=10, threads=threads)
        with pytest.raises(ValueError, match=rf"^threads = {threads}: expected at most"):
            roost.World(arena=1, robots=5, threads=threads)


def test_a_flocking_run_carries_the_flocking_metrics_as_the_cli_does(cli: Cli) -> None:
    scenario = Path(__file__).resolve().parents[2] / "scenarios" / "flocking.toml"
    j = cli.json("run", "--scenario", str(scenario), "--seed", "3", "--json")
    r = roost.run(scenario=str(scenario), seed=3)
    assert r.flock == j["flock"]
    assert r.to_dict()["flock"] == j["flock"]
    # flocking.argos's ten robots reach the light in 200 to 250 s in ARGoS.
    assert 1500 <= r.flock["reach_tick"] <= 2500
    assert r.flock["lights"][0]["distance"] < 0.5
    # A run without lights has none.
    assert roost.run(robots=5, ticks=100).flock is None
    assert "flock" not in roost.run(robots=5, ticks=100).to_dict()



@pytest.mark.parametrize(
    "kw, args",
    [
        (dict(arena="flocking", seed=3), ["--arena", "flocking", "--seed", "3"]),
        (
            dict(arena="conflict-90", robots=20, informed=0.5, ticks=500),
            ["--arena", "conflict-90", "--robots", "20", "--informed", "0.5", "--ticks", "500"],
        ),
        (dict(arena="best-of-3", robots=20, ticks=500), ["--arena", "best-of-3", "--robots", "20", "--ticks", "500"]),
    ],
)
def test_every_arena_preset_runs_as_the_cli_runs_it(cli: Cli, kw: Dict[str, Any], args: List[str]) -> None:
    j = cli.json("run", *args, "--json")
    d = roost.run(**kw).to_dict()
    for key in IDENTITY + ["controller", "flock"]:
        assert d.get(key) == j.get(key), key
    assert set(d) == set(j)
