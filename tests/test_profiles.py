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
from mounttune.road.spectrum import ISO_CLASSES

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


def test_random_road_variance_matches_spectrum() -> None:
    # E[mean square] = Σ Gd(n_k)Δn ≈ ∫ Gd dn over the band; each component's share is Exp(1), so
    # the relative std of the mean square is s = √Σ(Gd Δn)² / Σ Gd Δn. Accept 4 s (≥ 99.99 %,
    # normal approximation) + 1 % for the grid sum against the integral.
    road = RandomRoad.iso("D", seed=11)
    t = np.arange(40000) * DT
    h = road.wheel_inputs(t, V, L)
    lo, hi = road.band
    exact = ISO_CLASSES["D"] * 0.1**2 * (1 / lo - 1 / hi)  # ∫ Gd(n0)(n/n0)^-2 dn, closed form
    comp = road.components(t.size, DT, V)
    n = comp["n"][(comp["n"] >= lo) & (comp["n"] <= hi)]
    w = road.spectrum(V).spatial_psd(n) * float(comp["dn"])
    s = np.sqrt(np.sum(w**2)) / np.sum(w)
    for row in range(4):
        assert abs(np.mean(h[row] ** 2) / exact - 1) <= 4 * s + 0.01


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
        ("0,0\n1,0.1\n1,0.2\n", r"profile distance must be strictly increasing \(m\), got '1.0 after 1.0 at row 3'"),
        ("0,0\n2,0.1\n1,0.2\n", "profile distance must be strictly increasing"),
        ("0,0\n1,nan\n2,0\n", r"profile left height must be finite \(m\), got 'nan at row 2'"),
        ("0,0\n", "hold at least 2 rows"),
        ("d,h\n0,0\n1,x\n", "row 3 must hold numbers"),
        ("0,0\n1,2,3\n", "have 2 columns"),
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
