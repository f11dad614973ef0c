"""Tests of the ARGoS comparison scripts' arithmetic on hand-made histories
(`python3 -m pytest scripts/argos`; standard library and pytest only)."""

import collections
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import leaves  # noqa: E402
import nuclei  # noqa: E402


def rows(*sites):
    """Per-site count histories to (tick, counts) rows, one every 100 ticks."""
    return [(100 * (j + 1), list(c)) for j, c in enumerate(zip(*sites))]


def test_an_excursion_ends_grown_dissolved_or_censored():
    # h = 10. Site 0: a nucleus of 2 dissolves, then one grows to 10 (the
    # window's end). Site 1: one robot from sample 3 on, censored there.
    t = nuclei.tally(rows([0, 1, 2, 0, 0, 3, 5, 10, 12],
                          [0, 0, 0, 1, 1, 1, 1, 1, 1]), 10)
    assert t["reached"][1] == 2 and t["grown"][1] == 1  # the censored one is left out
    assert t["reached"][2] == 2 and t["grown"][2] == 1
    assert t["reached"][3] == 1 and t["grown"][3] == 1
    assert t["reached"][9] == 1 and t["grown"][9] == 1
    # Lives from first reaching k to the end, censored ones included:
    # size 1 reached at samples 1, 5 (site 0) and 3 (site 1), ending at 3, 7, 7.
    assert (t["life"][1], t["lives"][1]) == (2 + 2 + 4, 3)
    # Intervals at size 1: 1 -> 2 (site 0) and four 1 -> 1 (site 1).
    assert (t["time"][1], t["joins"][1], t["leaves"][1]) == (5, 1, 0)
    # At size 2, 2 -> 0; at size 5, 5 -> 10 (the last interval in the window).
    assert (t["time"][2], t["leaves"][2]) == (1, 2)
    assert (t["time"][5], t["joins"][5]) == (1, 5)
    # Nothing after the window: the 10 -> 12 interval is not counted.
    # 0->1, 1->2, 0->3, 3->5, 5->10 on site 0, 0->1 on site 1
    assert sum(t["joins"]) == 1 + 1 + 3 + 2 + 5 + 1


def test_a_run_that_never_reaches_half_censors_every_open_excursion():
    t = nuclei.tally(rows([0, 4, 4, 4], [2, 2, 0, 0]), 10)
    assert t["reached"][4] == 0 and t["lives"][4] == 1  # site 0 open at the end
    assert t["reached"][2] == 1 and t["grown"][2] == 0  # site 1 dissolved


def run(cells):
    """A leaves run from {(k, n, ground): (ticks, leaves)}, all before half."""
    c = collections.Counter()
    for (k, n, g), (t, l) in cells.items():
        c[(1, k, n * leaves.GROUND + g, 0)] += t
        c[(1, k, n * leaves.GROUND + g, 1)] += l
    return c


def test_the_split_puts_a_difference_in_what_is_heard_into_the_situation():
    # Same response (1 % per tick at n = 1, 0.1 % at n = 3), ARGoS's robots
    # hear n = 1 half the time, roost's a quarter of it.
    a = [run({(5, 1, 4): (1000, 10), (5, 3, 4): (1000, 1)})]
    r = [run({(5, 1, 4): (1000, 10), (5, 3, 4): (3000, 3)})]
    ma, mr, cells = leaves.matrices(a, r, [1], [5], by_k=True)
    ratio, mix, situation, response = leaves.factors(leaves.summed(ma), leaves.summed(mr), cells)
    assert math.isclose(response, 1.0) and math.isclose(mix, 1.0)
    assert math.isclose(ratio, (13 / 4000) / (11 / 2000))
    assert math.isclose(situation, ratio)


def test_the_split_puts_a_difference_in_the_draw_into_the_response():
    a = [run({(5, 1, 4): (1000, 10), (6, 3, 3): (1000, 4)})]
    r = [run({(5, 1, 4): (1000, 20), (6, 3, 3): (1000, 8)})]
    ma, mr, cells = leaves.matrices(a, r, [1], [5, 6], by_k=True)
    ratio, mix, situation, response = leaves.factors(leaves.summed(ma), leaves.summed(mr), cells)
    assert math.isclose(ratio, 2.0) and math.isclose(response, 2.0)
    assert math.isclose(situation, 1.0) and math.isclose(mix, 1.0)


def test_the_split_puts_more_time_at_small_sizes_into_the_k_mix():
    # The same rates (2 % per tick at k = 3, 0.5 % at k = 6), ARGoS three
    # quarters of its time at k = 3, roost a quarter.
    a = [run({(3, 2, 4): (3000, 60), (6, 4, 4): (1000, 5)})]
    r = [run({(3, 2, 4): (1000, 20), (6, 4, 4): (3000, 15)})]
    ma, mr, cells = leaves.matrices(a, r, [1], [3, 6], by_k=True)
    ratio, mix, situation, response = leaves.factors(leaves.summed(ma), leaves.summed(mr), cells)
    assert math.isclose(ratio, (35 / 4000) / (65 / 4000))
    assert math.isclose(mix, ratio)
    assert math.isclose(situation, 1.0) and math.isclose(response, 1.0)


def test_the_permutation_test_finds_a_real_difference_and_not_a_false_one():
    rng = random.Random(3)
    def runs(p, count):
        return [run({(5, 1, 4): (1000, sum(rng.random() < p for _ in range(1000)))})
                for _ in range(count)]
    same_a, same_r = runs(0.01, 20), runs(0.01, 20)
    diff_a, diff_r = runs(0.01, 20), runs(0.02, 20)
    for a, r, far in ((same_a, same_r, False), (diff_a, diff_r, True)):
        ma, mr, _ = leaves.matrices(a, r, [1], [5])
        value, lo, hi, p = leaves.boot_and_perm(ma, mr, leaves.rate_ratio, 500, random.Random(1))
        assert lo < value < hi
        assert (p < 0.01) == far
        assert (lo > 1) == far


def test_a_file_says_which_events_it_counts(tmp_path):
    joins = tmp_path / "run-7.txt.joins"
    joins.write_text("pre k n ground ticks joins\n1 3 2 4 100 5\n")
    event, runs = leaves.read_runs(str(joins))
    assert event == "joins" and [seed for seed, _ in runs] == [7]
    assert runs[0][1][(1, 3, 2 * leaves.GROUND + 4, 0)] == 100
    assert runs[0][1][(1, 3, 2 * leaves.GROUND + 4, 1)] == 5
    other = tmp_path / "bad.txt"
    other.write_text("seed pre k n ground ticks stays\n1 1 3 2 4 100 5\n")
    try:
        leaves.read_runs(str(other))
    except SystemExit as e:
        assert "leaves|joins" in str(e)
    else:
        raise AssertionError("an unknown event was read")
