"""Python controllers: the tutorial's code runs (docs/guide/controllers.md),
one object serves roost.World, roost.run and roost.sweep, its name and
parameters are the run's identity, and every bad reply stops the run with
a ValueError naming the controller and the field, keeping stored runs."""

from __future__ import annotations

import pathlib
import re
import sqlite3
import sys

import numpy as np
import pytest

import roost

ROOT = pathlib.Path(__file__).resolve().parents[2]


def tutorial_blocks() -> list:
    text = (ROOT / "docs" / "guide" / "controllers.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_tutorials_python_runs(tmp_path, monkeypatch) -> None:
    blocks = tutorial_blocks()
    assert blocks, "the tutorial has Python blocks"
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    for block in blocks:
        exec(compile(block, "controllers.md", "exec"), scope)
    assert scope["summary"].done_now == 4
    # The runs it stored record the controller.
    con = sqlite3.connect(tmp_path / "roost-out" / "settle.sqlite")
    (plan,) = con.execute("SELECT plan_toml FROM sweep").fetchone()
    assert "python:settle" in plan


class Forward:
    name = "forward"
    sensors = ("proximity",)

    def __init__(self, reply=None):
        self.reply = reply
        self.calls = 0

    def __call__(self, obs):
        self.calls += 1
        if self.reply is not None:
            return self.reply(obs)
        s = obs["wheel_speed"]
        wheels = np.tile(np.array([s, s]), (len(obs["informed"]), 1))
        wheels[obs["obstacle"]] = (s, -s)
        return wheels


def test_one_call_per_tick_and_the_same_bits_in_world_and_run() -> None:
    c = Forward()
    w = roost.World(arena=1, robots=30, seed=5, controller=c)
    w.step(300)
    assert c.calls == 300
    assert "python:forward" in w.scenario_toml
    r = roost.run(arena=1, robots=30, seed=5, ticks=300, controller=Forward())
    assert r.final_counts == list(w.site_counts())
    again = roost.run(arena=1, robots=30, seed=5, ticks=300, controller=Forward())
    assert again.to_dict()["sites"] == r.to_dict()["sites"]
    # It moved the robots (a controller that did nothing would not).
    still = roost.World(arena=1, robots=30, seed=5)
    assert not np.allclose(w.positions, still.positions)


def test_observations_carry_the_declared_sensors_only() -> None:
    seen = {}

    class Look:
        name = "look"
        sensors = ("ground", "rab")

        def __call__(self, obs):
            seen.update(obs)
            return np.zeros((len(obs["informed"]), 2))

    roost.World(arena=1, robots=12, seed=1, controller=Look()).step(1)
    assert seen["ground"].shape == (12, 4) and seen["ground"].dtype == np.float64
    assert seen["on_site"].shape == (12, 4) and seen["on_site"].dtype == np.bool_
    assert seen["stay_messages"].shape == (12,)
    assert "proximity" not in seen and "obstacle" not in seen
    assert seen["tick"] == 0


@pytest.mark.parametrize(
    "reply, field, words",
    [
        (lambda o: np.zeros((len(o["informed"]) - 1, 2)), "wheels", "shape [11, 2]: expected (12, 2)"),
        (lambda o: np.zeros((len(o["informed"]), 2), dtype=np.int64), "wheels", "dtype int64: expected float64"),
        (lambda o: np.full((len(o["informed"]), 2), np.nan), "wheels", "row 0 = (NaN, NaN): expected finite"),
        (lambda o: np.full((len(o["informed"]), 2), 0.15), "wheels", "row 0 = (0.15, 0.15) m/s: expected wheel speeds whose mean is at most the cruise speed, 0.1 m/s"),
        (lambda o: [[0.0, 0.0]] * len(o["informed"]), "wheels", "a list: expected a numpy float64 array"),
        (lambda o: 1 / 0, "__call__", "raised ZeroDivisionError"),
        (lambda o: (np.zeros((len(o["informed"]), 2)), np.ones(3, dtype=bool)), "resting", "shape [3]"),
        (lambda o: np.full((len(o["informed"]), 2), 0.2), "wheels", "row 0 = (0.2, 0.2) m/s: expected wheel speeds whose mean is at most the cruise speed"),
        (lambda o: {"wheels": np.zeros((len(o["informed"]), 2)), "led": 1}, "reply", "a dict with key 'led': expected the keys wheels, resting and leds"),
        (lambda o: {"resting": np.zeros(len(o["informed"]), dtype=bool)}, "reply", "a dict without `wheels`"),
        (lambda o: {"wheels": np.zeros((len(o["informed"]), 2)), "leds": [1, 2]}, "leds", "2 entries: expected 12, one per robot"),
        (lambda o: {"wheels": np.zeros((len(o["informed"]), 2)), "leds": [7] * len(o["informed"])}, "leds", "row 0 = 7: expected an index in roost.LED_COLOURS, 0 to 5"),
        (lambda o: {"wheels": np.zeros((len(o["informed"]), 2)), "leds": "red"}, "leds", "a str: expected 12 integers"),
    ],
)
def test_a_bad_reply_is_a_value_error_naming_controller_and_field(reply, field, words) -> None:
    with pytest.raises(ValueError) as e:
        roost.run(arena=1, robots=12, ticks=50, controller=Forward(reply))
    msg = str(e.value)
    assert msg.startswith(f"controller python:forward: {field}: "), msg
    assert words in msg, msg
    w = roost.World(arena=1, robots=12, controller=Forward(reply))
    with pytest.raises(ValueError, match=f"controller python:forward: {re.escape(field)}"):
        w.step(5)


def test_bad_objects_are_refused_naming_the_attribute() -> None:
    class NoName:
        def __call__(self, obs):
            return None

    with pytest.raises(ValueError, match="controller.name = \\(missing\\)"):
        roost.run(ticks=10, controller=NoName())

    class BadSensor(Forward):
        sensors = ("sonar",)

    with pytest.raises(ValueError, match="controller.sensors = \"sonar\": expected sensor names among proximity, ground, rab"):
        roost.run(ticks=10, controller=BadSensor())
    with pytest.raises(ValueError, match="controller.object"):
        roost.run(ticks=10, controller=42)


def test_a_failing_sweep_keeps_its_stored_runs_and_parameters_are_identity(tmp_path) -> None:
    plan = {"version": 1, "name": "fwd", "master_seed": 1, "replicates": 3,
            "base": {"robots": 12, "ticks": 200}, "axes": {"informed": [0.0, 0.5]}}
    store = tmp_path / "s.sqlite"
    s = roost.sweep(plan, store=store, controller=Forward(), progress=False, jobs=1)
    assert s.done_now == 6

    def late(o):
        if o["tick"] == 150 and o["informed"].any():
            raise RuntimeError("late")
        return np.zeros((len(o["informed"]), 2))

    failing = tmp_path / "t.sqlite"
    with pytest.raises(ValueError, match="controller python:forward: __call__: raised RuntimeError: late"):
        roost.sweep(plan, store=failing, controller=Forward(late), progress=False, jobs=1)
    # The runs of rho_I = 0 that finished before the failure stay stored.
    kept = sqlite3.connect(failing).execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    assert kept >= 1
    # A controller with other parameters is another plan: refused, not merged.
    class Other(Forward):
        params = {"gain": 2.0}

    with pytest.raises(ValueError, match="another plan"):
        roost.sweep(plan, store=store, controller=Other(), progress=False, jobs=1)
    con = sqlite3.connect(store)
    assert con.execute("SELECT COUNT(*) FROM runs").fetchone() == (6,)


def test_ctrl_c_during_a_python_controller_raises_keyboard_interrupt() -> None:
    import signal
    import time

    from conftest import interrupt_after

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        pytest.skip("SIGINT is ignored in this process (started in the background)")

    class Slow(Forward):
        def __call__(self, obs):
            time.sleep(0.001)
            return super().__call__(obs)

    # 20,000 ticks of at least 1 ms: the run would take 20 s uninterrupted.
    interrupt_after(0.3)
    t = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        roost.run(arena=1, robots=10, ticks=20_000, controller=Slow())
    assert time.monotonic() - t < 5.0
    interrupt_after(0.3)
    w = roost.World(arena=1, robots=10, controller=Slow())
    with pytest.raises(KeyboardInterrupt):
        w.step(20_000)
    assert 0 < w.tick < 20_000


FLOCKING = ROOT / "scenarios" / "flocking.toml"
sys.path.insert(0, str(ROOT / "examples"))
from flock import Flock  # noqa: E402


class RecordingFlock(Flock):
    def __init__(self) -> None:
        super().__init__()
        self.seen: list = []

    def __call__(self, obs):
        self.seen.append(obs)
        return super().__call__(obs)


def test_a_python_flocking_controller_sees_lights_and_leds_and_reaches_the_light() -> None:
    c = RecordingFlock()
    w = roost.World(scenario=str(FLOCKING), seed=3, controller=c)
    p0, h0 = w.positions, w.headings
    w.step(1)
    # The poses the next tick's observations are made in.
    p, h = w.positions, w.headings
    w.step(1)
    first, second = c.seen
    assert first["light"].shape == (10, 24)
    assert ((first["light"] >= 0) & (first["light"] <= 1)).all()
    # The light is 4.4 m away; in the packed start a few robots stand in
    # others' shadow. Those that read it point their light vector at it.
    lit = first["light"].max(axis=1) > 0
    assert lit.sum() >= 5
    angles = np.pi / 24 + np.arange(24) * np.pi / 12
    sensed = np.arctan2(first["light"] @ np.sin(angles), first["light"] @ np.cos(angles)) + h0
    true = np.arctan2(2.7 - p0[:, 1], 8.9 - p0[:, 0])
    assert (np.abs(np.angle(np.exp(1j * (sensed - true))))[lit] < 0.15).all()
    # LEDs start off: no camera sees a robot before its first reply.
    assert len(first["blob_robot"]) == 0
    # A tick later every lit robot within the camera's square is a blob,
    # with its floor distance and bearing from the observer's heading;
    # the observer's blobs come in the seen robots' identity order.
    half = 0.288699733 * np.tan(np.radians(80.0))
    ids = w.ids
    for i in range(10):
        mine = second["blob_robot"] == i
        seen = second["blob_seen"][mine]
        assert list(ids[seen]) == sorted(ids[seen])
        dx, dy = p[:, 0] - p[i, 0], p[:, 1] - p[i, 1]
        expect = [j for j in range(10) if j != i and abs(dx[j]) < half and abs(dy[j]) < half]
        assert sorted(seen) == expect
        assert np.allclose(second["blob_distance"][mine], np.hypot(dx[seen], dy[seen]), atol=1e-12)
        bearing = np.angle(np.exp(1j * (np.arctan2(dy[seen], dx[seen]) - h[i])))
        assert np.allclose(second["blob_angle"][mine], bearing, atol=1e-9)
    assert set(second["blob_colour"]) == {roost.LED_COLOURS.index("red")}
    # The whole run: the numpy flock reaches the light as the built-in one
    # does (flocking.argos's ten robots: 200 to 250 s in ARGoS).
    built_in = roost.run(scenario=str(FLOCKING), seed=3)
    python = roost.run(scenario=str(FLOCKING), seed=3, controller=Flock())
    assert python.flock is not None and built_in.flock is not None
    assert python.flock["reach_tick"] is not None
    assert abs(python.flock["reach_tick"] - built_in.flock["reach_tick"]) <= 0.1 * built_in.flock["reach_tick"]
    assert python.flock["lights"][0]["distance"] < 0.5


def test_any_wheel_speeds_within_cruise_drive_a_python_robot() -> None:
    # A slow arc: neither still, forward nor a turn in place.
    arc = Forward(lambda o: np.tile([0.04, 0.06], (len(o["informed"]), 1)))
    w = roost.World(arena=1, robots=3, seed=2, controller=arc)
    before, h0 = w.positions.copy(), w.headings.copy()
    w.step(10)
    moved = np.hypot(*(w.positions - before).T)
    # Ten ticks at a mean 5 cm/s, less a chord's shortfall (no wall met).
    assert np.allclose(moved, 0.05, atol=2e-4), moved
    turned = np.angle(np.exp(1j * (w.headings - h0)))
    assert np.allclose(turned, 10 * 0.02 / 0.14 * 0.1, atol=1e-6), turned
    with pytest.raises(ValueError, match="controller.params.camera_aperture = 95"):
        roost.run(ticks=10, controller=type("Wide", (Flock,), {"params": {"camera_aperture": 95.0}})())
