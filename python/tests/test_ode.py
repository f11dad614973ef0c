"""roost.ode: the numbers of `roost ode ... --json`, as dicts of numpy
arrays; bad values with the library's message (the command line prints it
after the flag)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import roost
from conftest import Cli


def test_equilibria_are_the_cli_ones(cli: Cli) -> None:
    for args, kw in [
        (["--rho", "0.3"], dict()),
        (["--rho", "0.05", "--gamma", "500"], dict(gamma=500.0)),
        (["--rho", "0.2", "--model", "two-population", "--mu", "0.002"], dict(model="two-population", mu=0.002)),
    ]:
        j = cli.json("ode", "equilibria", *args, "--json")
        eq = roost.ode.equilibria(float(args[1]), **kw)
        assert len(eq) == len(j["equilibria"]) >= 1
        for e, c in zip(eq, j["equilibria"]):
            assert (e["rho"], e["phi_b"], e["phi_w"], e["residual"]) == (c["rho"], c["phi_b"], c["phi_w"], c["residual"])
            assert e["state"].tolist() == c["state"]
            assert e["eigenvalues"].dtype == np.complex128
            assert [[z.real, z.imag] for z in e["eigenvalues"]] == c["eigenvalues"]
            assert e["stability"] == c["stability"]


def test_bifurcation_panels_are_the_cli_ones(cli: Cli, tmp_path: Path) -> None:
    j = cli.json("ode", "bifurcation", "--json", "--out", str(tmp_path / "cli"))
    panels = roost.ode.bifurcation(out=tmp_path / "py")
    assert len(panels) == len(j["panels"]) == 6
    for p, c in zip(panels, j["panels"]):
        for k in ("model", "mu", "eps", "gamma", "sigma", "rho_min", "rho_max"):
            assert p[k] == c[k]
        assert p["folds"] == c["folds"]
        assert len(p["branches"]) == len(c["branches"])
        for b, cb in zip(p["branches"], c["branches"]):
            assert b["rho"].tolist() == [q["rho"] for q in cb]
            assert b["phi_b"].tolist() == [q["phi_b"] for q in cb]
            assert b["stable"].tolist() == [q["stability"] == "stable" for q in cb]
    assert (tmp_path / "py" / "bifurcation.svg").exists() and (tmp_path / "py" / "bifurcation.png").exists()
    one = roost.ode.bifurcation(gamma=800.0, rho_min=0.0, rho_max=0.5)
    assert len(one) == 1 and one[0]["gamma"] == 800.0 and one[0]["rho_max"] == 0.5


def test_integrate_is_the_cli_course(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "course.csv"
    cli.run("ode", "integrate", "--rho", "0.3", "--from", "0.1,0.1", "--until", "20000", "--out", str(out))
    rows = list(csv.DictReader(out.open()))
    tr = roost.ode.integrate(0.3, (0.1, 0.1), 20000.0)
    assert tr["t"].tolist() == [float(r["t"]) for r in rows]
    assert tr["phi_b"].tolist() == [float(r["phi_b"]) for r in rows]
    assert tr["phi_w"].tolist() == [float(r["phi_w"]) for r in rows]
    assert tr["state"].shape == (len(rows), 2)
    two = roost.ode.integrate(0.3, (0.1, 0.1), 100.0, model="two-population")
    assert two["state"].shape[1] == 3


def test_fold_curve_is_the_cli_one(cli: Cli, tmp_path: Path) -> None:
    j = cli.json("ode", "fold-curve", "--vary", "gamma", "--from", "200", "--to", "2000", "--points", "30", "--json", "--out", str(tmp_path))
    fc = roost.ode.fold_curve("gamma", 200.0, 2000.0, points=30, out=tmp_path / "py")
    assert (fc["model"], fc["vary"], fc["from"], fc["to"]) == (j["model"], j["vary"], j["from"], j["to"])
    assert fc["base"] == j["base"]
    assert len(fc["curves"]) == len(j["curves"])
    for c, cj in zip(fc["curves"], j["curves"]):
        for k in ("value", "mu_over_eps", "rho", "phi_b", "phi_w"):
            assert c[k].tolist() == [p[k] for p in cj]
    assert (tmp_path / "py" / "fold-curve-gamma.png").exists()


@pytest.mark.parametrize(
    "call,args",
    [
        (lambda: roost.ode.equilibria(1.5), ["equilibria", "--rho", "1.5"]),
        (lambda: roost.ode.equilibria(0.3, mu=-1.0), ["equilibria", "--rho", "0.3", "--mu", "-1"]),
        (lambda: roost.ode.integrate(0.3, (0.1, 0.1), -5.0), ["integrate", "--rho", "0.3", "--from", "0.1,0.1", "--until", "-5"]),
        (lambda: roost.ode.integrate(0.3, (0.8, 0.8), 10.0), ["integrate", "--rho", "0.3", "--from", "0.8,0.8", "--until", "10"]),
        (lambda: roost.ode.bifurcation(rho_min=0.5, rho_max=0.2), ["bifurcation", "--rho-min", "0.5", "--rho-max", "0.2"]),
        (lambda: roost.ode.fold_curve("gamma", -1.0, 10.0), ["fold-curve", "--vary", "gamma", "--from", "-1", "--to", "10"]),
        (lambda: roost.ode.fold_curve("gamma", 10.0, 10.0), ["fold-curve", "--vary", "gamma", "--from", "10", "--to", "10"]),
    ],
)
def test_bad_values_carry_the_cli_message(cli: Cli, tmp_path: Path, call, args) -> None:  # type: ignore[no-untyped-def]
    expected = cli.error("ode", *args, *(["--out", str(tmp_path / "o")] if args[0] != "equilibria" else []))
    with pytest.raises(ValueError) as e:
        call()
    # The command line names the flag first: `--rho: rho = 1.5: ...`.
    assert expected.endswith(str(e.value)), (expected, str(e.value))
    assert expected.startswith("--")


def test_bad_names() -> None:
    with pytest.raises(ValueError, match=r'^model = "logistic": expected "paper" or "two-population"'):
        roost.ode.equilibria(0.3, model="logistic")
    with pytest.raises(ValueError, match=r'^vary = "eps"'):
        roost.ode.fold_curve("eps", 1.0, 2.0)
    with pytest.raises(ValueError, match=r"^rtol = 0: expected a finite number > 0"):
        roost.ode.integrate(0.3, (0.1, 0.1), 10.0, rtol=0.0)
    with pytest.raises(TypeError):
        roost.ode.integrate(0.3, 0.1, 10.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^from_ = \(0.1, 0.1, 0.2\): expected a pair \(phi_b, phi_w\)"):
        roost.ode.integrate(0.3, (0.1, 0.1, 0.2), 10.0)  # type: ignore[arg-type]


def test_master_is_the_cli_forecast(cli: Cli) -> None:
    args = ["--robots", "20", "--informed", "0.3", "--profile", "argos-2018", "--grid", "50"]
    j = cli.json("ode", "master", *args, "--json")
    py = roost.ode.master(robots=20, informed=0.3, profile="argos-2018", grid=50)
    assert py["scenario"] == j["scenario"]
    assert [f["pool"] for f in py["forecasts"]] == ["mixed", "exact"]
    for a, b in zip(py["forecasts"], j["forecasts"]):
        assert a["states"] == b["states"]
        for k in ["p_black", "p_white", "p_consensus"]:
            assert a[k] == b[k]
        assert np.allclose(a["largest"], b["largest"], rtol=0, atol=0)
        assert sum(a["largest"]) == pytest.approx(1.0, abs=1e-9)
    # The exact pool: white cannot hold > 90 % of N with 6 informed robots.
    assert py["forecasts"][1]["p_white"] == 0.0


def test_master_takes_the_arena_like_the_cli(cli: Cli) -> None:
    args = ["--arena", "II", "--robots", "20", "--pool", "mixed", "--grid", "20"]
    j = cli.json("ode", "master", *args, "--json")
    py = roost.ode.master(arena="II", robots=20, pool="mixed", grid=20)
    assert py == j
    assert py["scenario"]["arena"] == "II"
    f = py["forecasts"][0]
    # No informed robot: two white sites win about twice as often as one black.
    assert f["p_white"] / f["p_black"] == pytest.approx(2.0, rel=0.05)
    with pytest.raises(ValueError, match='arena = "IV"'):
        roost.ode.master(arena="IV")


def test_master_refuses_bad_values_with_the_cli_message(cli: Cli) -> None:
    for call, args in [
        (lambda: roost.ode.master(informed=1.5), ["--informed", "1.5"]),
        (lambda: roost.ode.master(robots=3000, pool="mixed"), ["--robots", "3000", "--pool", "mixed"]),
    ]:
        expected = cli.error("ode", "master", *args)
        with pytest.raises(ValueError) as e:
            call()
        # The command line prints the library's message after the flag.
        assert expected.endswith(str(e.value)), (expected, str(e.value))
    with pytest.raises(ValueError, match="pool = odd: mixed, exact or both"):
        roost.ode.master(pool="odd")


def test_existence_is_the_cli_analysis(cli: Cli, tmp_path: Path) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text(
        "version = 1\nmaster_seed = 3\nreplicates = 2\n[base]\narena = \"I\"\nrobots = 20\n"
        "ticks = 2000\nsample_every = 100\nresting_on = \"white\"\n[axes]\ninformed = [0.3, 0.8]\n"
    )
    store = tmp_path / "s.sqlite"
    cli.run("sweep", "--plan", str(plan), "--store", str(store), "--quiet", "--jobs", "1")
    j = cli.json("ode", "existence", "--store", str(store), "--out", str(tmp_path / "o"), "--json")
    py = roost.ode.existence(store)
    assert py == j
    assert [c["rho"] for c in py["conditions"][0]["cells"]] == [0.3, 0.8]
