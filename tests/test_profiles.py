"""Road profiles: the seed's jump and sine roads, the ISO 8608 random road, measured CSV profiles."""

from __future__ import annotations

import numpy as np
import pytest

from mounttune.errors import InputError
from mounttune.road.profiles import (
    JUMP_RAMP,
    SINE_AMPLITUDE,
    Jump,
    MeasuredRoad,
    RandomRoad,
    Sine,
    parse_road,
)

L, V, DT = 2.7, 20.0, 1e-3  # wheelbase (m), speed (m/s), step (s): the delay L/V is 135 samples


def test_jump_shape_and_rear_delay() -> None:
    # Seed §V.C: 0.1 m from 6 s, back to 0 from 6.5 s; our ramps are 0.05 s (linear).
    assert JUMP_RAMP == 0.05
    j = Jump()
    assert j.track([5.99, 6.025, 6.05, 6.3, 6.5, 6.525, 6.6]).tolist() == pytest.approx([0, 0.05, 0.1, 0.1, 0.1, 0.05, 0])
    t = np.arange(0, 10001) * DT
    h = j.wheel_inputs(t, V, L)
    assert np.array_equal(h[0], h[1]) and np.array_equal(h[2], h[3])
    assert np.allclose(h[2, 135:], h[0, :-135], atol=1e-15)
    left = Jump(tracks="left").wheel_inputs(t, V, L)
    assert np.all(left[1] == 0) and np.all(left[3] == 0) and left[0].max() == pytest.approx(0.1)


def test_sine_roads() -> None:
    # Amplitude 5 mm (seed §III; §V gives none), flat before the start.
    assert SINE_AMPLITUDE == 0.005
    for name, f in (("sine10", 10.0), ("sine15", 15.0)):
        road = parse_road(name)
        assert isinstance(road, Sine) and road.frequency == f
        t = np.arange(0, 2001) * DT
        h = road.wheel_inputs(t, V, L)
        assert np.max(np.abs(h[0])) == pytest.approx(0.005, rel=1e-3)  # sampled peak, ≥ cos(π f Δt)
        assert np.all(h[2, :135] == 0)  # rear wheels reach the sine road L/V later
        assert np.allclose(h[2, 135:], h[0, :-135], atol=1e-15)


def test_random_road_variance_is_parseval_exact() -> None:
    # Over one period the mean square of the samples equals Σ|a_k|²/2 (discrete Parseval: exact).
    road = RandomRoad.iso("C", seed=3)
    t = np.arange(20000) * DT
    h = road.wheel_inputs(t, V, L)
    comp = road.components(t.size, DT, V)
    for row, key in ((0, "left"), (1, "right")):
        assert np.mean(h[row] ** 2) == pytest.approx(np.sum(np.abs(comp[key]) ** 2) / 2, rel=1e-10)


def test_random_road_variance_matches_iso_8608_integral() -> None:
    # Expected mean square: ISO 8608's closed form for w = 2 over the band [n1, n2] (cycles/m),
    #   ∫ Gd(n0)·(n/n0)^-2 dn = Gd(n0)·n0²·(1/n1 − 1/n2),  Gd(n0) = 256e-6 m³ (class C), n0 = 0.1,
    # written out here (not the package's spectrum code). The period is chosen so that the
    # components' cells [n_k ± Δn/2], Δn = 1/Lp, tile the band from its lower edge: Lp = 75000
    # samples × 0.02 m = 1500 m puts n1 = 0.011 = 16.5·Δn on a cell edge. The generator's sum
    # Σ Gd(n_k)Δn then differs from the integral by the midpoint rule's bias ≈ Δn²/(12 n1²) =
    # 3.1e-4 (relative; Gd is convex) plus < 1e-5 at the upper edge: bounded by BIAS = 5e-4 below.
    # Statistics: 200 seeds × 2 independent tracks (left, right; the rear rows are delayed copies)
    # give N = 400 independent one-period mean squares. Their standard error SE = std/√N is
    # estimated from the sample; we require SE < 2 % of the expected value (each mean square alone
    # has a relative std of ≈ 14 %, so one realisation cannot resolve a few percent) and
    # |mean − expected| < 4 SE + BIAS·expected: a false failure has probability ≈ 6e-5 under the
    # normal approximation of the mean of 400 values. A generator with half (or twice) the
    # variance misses by 50 % (100 %), > 20 SE.
    n1, n2, gd_n0, n0 = 0.011, 2.83, 256e-6, 0.1
    expected = gd_n0 * n0**2 * (1.0 / n1 - 1.0 / n2)  # 2.3182e-4 m², i.e. an RMS of 15.2 mm
    period = 75000
    t = np.arange(period) * DT  # V·DT = 0.02 m per sample, the sampling limit 25 cycles/m ≫ n2
    values = []
    for seed in range(200):
        road = RandomRoad(gd_n0, band=(n1, n2), seed=seed)
        h = road.wheel_inputs(t, V, L)
        values += [np.mean(h[0] ** 2), np.mean(h[1] ** 2)]
    ms = np.array(values)
    se = np.std(ms, ddof=1) / np.sqrt(ms.size)
    assert se / expected < 0.02, se / expected
    bias = 5e-4
    assert abs(np.mean(ms) - expected) < 4.0 * se + bias * expected, (np.mean(ms) / expected - 1.0, se / expected)


def test_random_road_rear_delay_seed_and_coherence() -> None:
    t = np.arange(20000) * DT
    road = RandomRoad.iso("C", seed=5)
    h = road.wheel_inputs(t, V, L)
    # L/V = 135 samples exactly: the rear track is the front one shifted (periodic profile).
    assert np.allclose(h[2], np.roll(h[0], 135), atol=1e-12 * np.max(np.abs(h)))
    assert np.array_equal(h, RandomRoad.iso("C", seed=5).wheel_inputs(t, V, L))
    assert not np.allclose(h, RandomRoad.iso("C", seed=6).wheel_inputs(t, V, L))
    # Uncorrelated tracks vs a coherence cut-off far above the band (γ ≈ 1: identical tracks).
    same = RandomRoad.iso("C", seed=5, coherence_cutoff=1e9).wheel_inputs(t, V, L)
    assert np.allclose(same[0], same[1], atol=1e-3 * np.max(np.abs(same)))  # √(1−γ²) ≤ 1e-4
    assert abs(np.corrcoef(h[0], h[1])[0, 1]) < 0.5


def _csv(tmp_path, text: str):
    p = tmp_path / "road.csv"
    p.write_text(text)
    return p


def test_measured_profile(tmp_path) -> None:
    p = _csv(tmp_path, "distance_m,height_m\n0,0\n10,0.01\n20,0\n")
    road = parse_road(str(p))
    assert isinstance(road, MeasuredRoad)
    t = np.array([0.0, 0.1, 0.2])
    h = road.wheel_inputs(t, 10.0, 2.0)  # front starts at 2 m, rear at 0 m
    assert h[0].tolist() == pytest.approx([0.002, 0.003, 0.004])
    assert h[2].tolist() == pytest.approx([0.0, 0.001, 0.002])
    three = MeasuredRoad.from_csv(_csv(tmp_path, "0,0,0\n5,0.01,-0.01\n"))
    assert three.right.tolist() == [0.0, -0.01]
    assert road.default_duration(10.0, 2.0) == pytest.approx(1.8)


@pytest.mark.parametrize(
    "text, match",
    [
        # file line numbers in every message: header and blank lines count
        ("0,0\n1,0.1\n1,0.2\n", r"road.csv line 3 must have a distance greater than the previous row's 1 m \(line 2\)"),
        ("d,h\n0,0\n\n2,0.1\n1,0.2\n", r"road.csv line 5 must have a distance greater than .* \(line 4\).*, got '1,0.2'"),
        ("0,0\n1,nan\n2,0\n", r"road.csv line 2 must hold finite numbers \(m\), got '1,nan'"),
        ("0,0\n", "hold at least 2 rows"),
        ("d,h\n0,0\n1,x\n", "road.csv line 3 must hold numbers"),
        ("d,h\n\n0,0\n1,x\n", "road.csv line 4 must hold numbers"),
        ("0,0\n1,2,3\n", "road.csv line 2 must have 2 columns"),
    ],
)
def test_measured_profile_bad(tmp_path, text: str, match: str) -> None:
    with pytest.raises(InputError, match=match):
        MeasuredRoad.from_csv(_csv(tmp_path, text))


def test_parse_road_errors(tmp_path) -> None:
    with pytest.raises(InputError, match="--road must be jump, jump-left, sine10"):
        parse_road("bumpy")
    with pytest.raises(InputError, match="road class must be one of"):
        RandomRoad.iso("Z")
    with pytest.raises(InputError, match="road file must exist"):
        parse_road(str(tmp_path / "missing.csv"))
    with pytest.raises(InputError, match="sine frequency must be a finite number > 0 Hz"):
        parse_road("sine:-3")
    assert parse_road("iso:b:4").seed == 4
