"""Whole-vehicle model: structure, statics, modes, decoupling against the quarter car, validation."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mounttune.errors import InputError
from mounttune.metrics.response import modes as quarter_modes
from mounttune.models.quarter import PRESETS, G, preset
from mounttune.models.vehicle import (
    CORNERS,
    VehicleSpec,
    decoupled_body,
    load_vehicle,
    vehicle_preset,
)
from mounttune.simulate.engine import displacement_response, output_map

MOTORS = ("integral", "detached", "suspended")


@pytest.mark.parametrize("motor, dof", [("integral", 7), ("detached", 7), ("suspended", 11)])
def test_degrees_of_freedom(motor: str, dof: int) -> None:
    spec = vehicle_preset("small-ev", "seed-low", motor)
    assert len(spec.network(motor).coordinates) == dof


@pytest.mark.parametrize("motor", MOTORS)
def test_static_loads_equal_corner_weight(motor: str) -> None:
    # lf = lr and equal corners: each wheel carries exactly its quarter car, (m1 + m2 [+ m3])·g
    # (quarter.static_load). Tolerance 1e-9 relative: a linear solve of a well-conditioned K.
    spec = vehicle_preset("small-ev", "seed-low", motor)
    q = preset("seed-low", motor)
    for c, load in spec.static_wheel_loads(motor).items():
        assert load == pytest.approx(q.static_load, rel=1e-9), c


def test_static_loads_lever_rule() -> None:
    # lf ≠ lr, integral motor: front axle carries m·g·lr/L from the body plus its unsprung weight
    # (statics of a beam on two supports; left/right symmetric, so each wheel half of the axle).
    base = vehicle_preset("small-ev", "seed-low", "integral")
    spec = base.with_(lf=1.1, lr=1.6)
    loads = spec.static_wheel_loads("integral")
    m, L, unsprung = spec.sprung_mass, 2.7, spec.m_wheel + spec.m_motor
    assert loads["fl"] == pytest.approx(m * G * 1.6 / L / 2 + unsprung * G, rel=1e-9)
    assert loads["rr"] == pytest.approx(m * G * 1.1 / L / 2 + unsprung * G, rel=1e-9)
    assert sum(loads.values()) == pytest.approx((m + 4 * unsprung) * G, rel=1e-12)


def test_detached_motor_moves_mass_centre() -> None:
    # Motors of 30 kg on the body at the axles; body 1320 kg with lf = 1.1, lr = 1.6:
    # x_c = 2·30·(1.1 − 1.6)/1440 = −0.0208 m (hand calculation); loads then follow the lever rule.
    spec = vehicle_preset("small-ev", "seed-low", "detached").with_(lf=1.1, lr=1.6)
    b = spec.body("detached")
    xc = 2 * 30 * (1.1 - 1.6) / 1440
    assert b["mass"] == pytest.approx(1440.0)
    assert b["lf"] == pytest.approx(1.1 - xc) and b["lr"] == pytest.approx(1.6 + xc)
    loads = spec.static_wheel_loads("detached")
    assert loads["fl"] == pytest.approx(1440 * G * b["lr"] / 2.7 / 2 + 30 * G, rel=1e-9)


# A body with lf ≠ lr and heavy motors, so that the detached motors move the mass centre by
# 0.115 m and add a third to the pitch inertia: body 800 kg, Iy 1000 kg·m², Ix 400 kg·m²,
# lf 0.9 m, lr 1.9 m, track 1.5 m; motors 60 kg each; corners of seed Table I/III (wheel 30 kg,
# k1 180000, c1 50, k2 16000, c2 1496). Our choice of numbers, for the test only.
_BODY = {"sprung_mass": 800.0, "pitch_inertia": 1000.0, "roll_inertia": 400.0, "lf": 0.9, "lr": 1.9, "track": 1.5}
_CORNER = {"m_wheel": 30.0, "m_motor": 60.0, "k1": 180000.0, "c1": 50.0, "k2": 16000.0, "c2": 1496.0}


def _composite_body() -> dict[str, float]:
    """Sprung body + four point-mass motors at the wheel positions, from first principles.

    Points (mass, x forward, y left) about the body's own mass centre: the body (800, 0, 0) with
    its own inertias, motors (60, +lf, ±t/2) and (60, −lr, ±t/2). Mass centre X = Σ m x / Σ m,
    Y = Σ m y / Σ m; inertias about it by the parallel-axis theorem, I = Σ (I_own + m·d²), with d
    the x (pitch) or y (roll) distance from the new centre.
    """
    b, mm = _BODY, _CORNER["m_motor"]
    half = b["track"] / 2.0
    points = [(b["sprung_mass"], 0.0, 0.0, b["pitch_inertia"], b["roll_inertia"])]
    points += [(mm, x, y, 0.0, 0.0) for x in (b["lf"], -b["lr"]) for y in (half, -half)]
    total = sum(p[0] for p in points)
    X = sum(p[0] * p[1] for p in points) / total
    Y = sum(p[0] * p[2] for p in points) / total
    iy = sum(p[3] + p[0] * (p[1] - X) ** 2 for p in points)
    ix = sum(p[4] + p[0] * (p[2] - Y) ** 2 for p in points)
    return {"mass": total, "x": X, "y": Y, "pitch_inertia": iy, "roll_inertia": ix, "lf": b["lf"] - X, "lr": b["lr"] + X}


def test_detached_motor_composite_body_from_point_masses() -> None:
    # Reference: _composite_body (point masses, parallel-axis theorem). By hand: X = 60·2·(0.9 −
    # 1.9)/1040 = −0.11538 m; Iy = 1000 + 800·X² + 120·((0.9 − X)² + (1.9 + X)²) = 1516.56 kg·m²;
    # Ix = 400 + 240·0.75² = 535 kg·m². The package's formula must match to rounding (1e-13):
    # without the body's own m·X² term Iy is 0.7 % low, with (lf² + lr²) for the motors 1.6 % high.
    ref = _composite_body()
    assert ref["x"] == pytest.approx(-120.0 / 1040.0, rel=1e-15) and ref["y"] == 0.0
    assert ref["pitch_inertia"] == pytest.approx(1516.56, abs=0.01)
    assert ref["roll_inertia"] == pytest.approx(535.0, rel=1e-15)
    spec = VehicleSpec(**_BODY, **_CORNER)
    got = spec.body("detached")
    for key in ("mass", "pitch_inertia", "roll_inertia", "lf", "lr"):
        assert float(got[key]) == pytest.approx(ref[key], rel=1e-13), key
    assert spec.body("integral") == {"mass": 800.0, "pitch_inertia": 1000.0, "roll_inertia": 400.0, "lf": 0.9, "lr": 1.9}


def test_detached_vehicle_modes_match_hand_built_matrices() -> None:
    # Independent 7-DOF model, q = [z, θ, φ, w_fl, w_fr, w_rl, w_rr] (ISO 8855: θ nose down, so the
    # body point above a front wheel moves z − lf·θ, a rear one z + lr·θ; φ lifts the left side,
    # ± t/2·φ). Each suspension element acts on w_c − (z + a_c θ + s_c φ) and each tyre on w_c
    # (road fixed), so K = Σ_c k2·g_c g_cᵀ + k1·e_c e_cᵀ with g_c = e_c − (1, a_c, s_c, 0…), and C
    # alike; M = diag(composite mass, Iy, Ix, 4 × m_wheel) from the point-mass reference. The
    # eigenvalues of [[0, I], [−M⁻¹K, −M⁻¹C]] must equal the package's (1e-9 relative: two
    # eigen-solves of well-conditioned 14 × 14 matrices), and the package's "body pitch" mode the
    # one whose kinetic energy is mostly in θ. Dropping m·X² moves the pitch mode by ~0.1 %.
    body = _composite_body()
    half = _BODY["track"] / 2.0
    n = 7
    K, C = np.zeros((n, n)), np.zeros((n, n))
    for i, (a, s) in enumerate([(-body["lf"], half), (-body["lf"], -half), (body["lr"], half), (body["lr"], -half)]):
        g = np.zeros(n)
        g[3 + i], g[:3] = 1.0, [-1.0, -a, -s]
        e = np.zeros(n)
        e[3 + i] = 1.0
        K += _CORNER["k2"] * np.outer(g, g) + _CORNER["k1"] * np.outer(e, e)
        C += _CORNER["c2"] * np.outer(g, g) + _CORNER["c1"] * np.outer(e, e)
    mdiag = np.array([body["mass"], body["pitch_inertia"], body["roll_inertia"]] + [_CORNER["m_wheel"]] * 4)
    minv = np.diag(1.0 / mdiag)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ C]])
    lam, vec = np.linalg.eig(A)
    up = np.imag(lam) > 0
    lam, vec = lam[up], vec[:, up]
    spec = VehicleSpec(**_BODY, **_CORNER)
    pkg = np.linalg.eigvals(spec.network("detached").state_space([]).A)
    pkg = pkg[np.imag(pkg) > 0]
    assert lam.size == pkg.size == 7
    def by_frequency(z: complex) -> tuple[float, float]:
        return (float(np.imag(z)), float(np.real(z)))

    for mine, theirs in zip(sorted(lam, key=by_frequency), sorted(pkg, key=by_frequency), strict=True):
        assert abs(mine - theirs) <= 1e-9 * abs(mine)
    energy = mdiag[:, None] * np.abs(vec[n:]) ** 2
    pitch = lam[np.argmax(energy[1] / energy.sum(axis=0))]
    modes = [m for m in spec.modes("detached") if m.label == "body pitch"]
    assert len(modes) == 1
    assert modes[0].frequency_hz == pytest.approx(abs(pitch) / (2 * math.pi), rel=1e-9)
    assert modes[0].damping_ratio == pytest.approx(-np.real(pitch) / abs(pitch), rel=1e-9)


def _responses(spec, q, motor, f):
    """Displacement gains (F, outputs, inputs) of the vehicle and (F, outputs) of the quarter car."""
    net, outs, ss = spec.state_space(motor)
    om = output_map(net, outs, ss)
    qnet = q.network()
    qouts = q.outputs(qnet)
    qss = qnet.state_space(qouts)
    qom = output_map(qnet, qouts, qss)
    return displacement_response(ss, om, f), om.names, displacement_response(qss, qom, f)[..., 0], qom.names


def _quarter_equivalent(motor: str):
    spec = vehicle_preset("decoupled", "seed-low", motor)
    q = preset("seed-low", motor)
    return spec, q


@pytest.mark.parametrize("motor", MOTORS)
@pytest.mark.parametrize(
    "pattern",
    [(1, 1, 1, 1), (1, 1, -1, -1), (1, -1, 1, -1)],  # heave, pitch, roll road inputs: no warp
    ids=["heave", "pitch", "roll"],
)
def test_decoupled_corners_equal_quarter_car(motor: str, pattern: tuple[int, ...]) -> None:
    # Decoupled body (lf = lr, I = m·l², m·(t/2)²) is four corner masses m/4; for a road input with
    # no warp each corner is exactly its quarter car. Exact responses on both sides, so the only
    # error is rounding: 1e-8 relative to the largest gain over the sweep.
    spec, q = _quarter_equivalent(motor)
    hv, vnames, hq, qnames = _responses(spec, q, motor, np.geomspace(0.3, 40.0, 300))
    hv = hv @ np.array(pattern, float)  # (F, outputs)
    pairs = {"contact_force": "contact_force", "contact_force_total": "contact_force_total", "body_accel": "body_accel", "wheel_accel": "wheel_accel",
             "suspension_travel": "suspension_travel"}
    if motor == "suspended":
        pairs["motor_rattle"] = "motor_rattle"
    for i, c in enumerate(CORNERS):
        for vname, qname in pairs.items():
            a = hv[:, vnames.index(f"{vname}_{c}")]
            b = pattern[i] * hq[:, qnames.index(qname)]
            assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(b)), (c, vname)


def test_warp_input_is_not_a_quarter_car() -> None:
    # The rigid body cannot warp: under a warp input the corners differ from the quarter car
    # (checks that the decoupling test above can fail). Body acceleration differs by > 10 %.
    spec, q = _quarter_equivalent("integral")
    hv, vnames, hq, qnames = _responses(spec, q, "integral", np.array([1.2]))
    hv = hv @ np.array([1.0, -1.0, -1.0, 1.0])
    a = abs(hv[0, vnames.index("body_accel_fl")])
    b = abs(hq[0, qnames.index("body_accel")])
    assert abs(a / b - 1) > 0.1


@pytest.mark.parametrize("motor", ["integral", "detached"])
def test_decoupled_body_modes_equal_quarter_car(motor: str) -> None:
    # Heave, pitch and roll of the decoupled car are each the quarter car's body mode, and the
    # heave/pitch/roll wheel hops its wheel mode (eigenvalues: rounding-level agreement, 1e-9
    # relative). The warp wheel hop differs: the rigid body cannot follow a warp.
    spec, q = _quarter_equivalent(motor)
    fq, zq = quarter_modes(q)
    vm = spec.modes(motor)
    assert sum("warp" in m.label for m in vm) == 1
    warp = next(m for m in vm if "warp" in m.label)
    assert warp.frequency_hz > fq[1] * 1.001
    for m in vm:
        if "warp" in m.label:
            continue
        ref = 0 if m.label.startswith("body") else 1
        assert m.frequency_hz == pytest.approx(fq[ref], rel=1e-9), m.label
        assert m.damping_ratio == pytest.approx(zq[ref], rel=1e-9), m.label


def test_small_ev_modes_are_plausible() -> None:
    # Body modes of a passenger car lie near 1–1.5 Hz and wheel hop near 9–13 Hz (Gillespie ch. 5);
    # the small-EV preset with seed-low corners must fall in those bands.
    for motor in MOTORS:
        for m in vehicle_preset("small-ev", "seed-low", motor).modes(motor):
            if m.label.startswith("body"):
                assert 0.8 < m.frequency_hz < 1.8
            elif m.label.startswith("wheel"):
                assert 8.0 < m.frequency_hz < 14.0


def test_batch_of_designs() -> None:
    spec = vehicle_preset("small-ev", "seed-low", "suspended").with_(k3=np.array([1e4, 3.2e4, 1e5]))
    _, _, ss = spec.state_space("suspended")
    assert ss.A.shape == (3, 22, 22)
    single = vehicle_preset("small-ev", "seed-low", "suspended").state_space("suspended")[2]
    assert np.allclose(ss.A[1], single.A, rtol=1e-14, atol=0)


@pytest.mark.parametrize(
    "change, match",
    [
        ({"sprung_mass": -1.0}, r"sprung_mass must be a finite number in \[0.001, 1e6\] kg, got -1.0"),
        ({"track": 0.0}, r"track must be a finite number in \[0.001, 1000\] m, got 0.0"),
        ({"c2": -5.0}, r"c2 must be a finite number in \[0, 1e8\] N·s/m, got -5.0"),
        ({"k1": math.nan}, r"k1 must be a finite number in \[1, 1e10\] N/m"),
        ({"lf": np.array([1.0, 1.2])}, r"lf must be a scalar"),
        ({"k1": 1e300}, r"k1 must be a finite number in \[1, 1e10\] N/m, got 1e\+300"),
        ({"k3": np.array([1.0, 2.0j])}, r"k3 must be an array of real numbers"),
        # a NaN or inf inside a batch array is not rejected: tests/test_batches.py checks NaN for that design only
    ],
)
def test_validation(change: dict, match: str) -> None:
    spec = vehicle_preset("small-ev", "seed-low", "integral")
    with pytest.raises(InputError, match=match):
        replace(spec, **change)


def test_unknown_preset_and_field() -> None:
    with pytest.raises(InputError, match="vehicle must be one of small-ev, decoupled, got 'truck'"):
        vehicle_preset("truck", "seed-low", "integral")
    with pytest.raises(InputError, match="vehicle field must be one of"):
        vehicle_preset("small-ev", "seed-low", "integral").with_(mass=3.0)


def test_vehicle_file(tmp_path) -> None:
    good = tmp_path / "car.toml"
    good.write_text('[vehicle]\npreset = "small-ev"\ncar = "seed-high"\nlf = 1.2\nlr = 1.5\n')
    spec = load_vehicle(good, "integral")
    assert (spec.lf, spec.lr, spec.k1) == (1.2, 1.5, PRESETS["seed-high"]("integral").k1)
    full = tmp_path / "full.toml"
    fields = dict(decoupled_body(1000.0), m_wheel=25.0, m_motor=20.0, k1=2e5, c1=0.0, k2=2e4, c2=1500.0)
    full.write_text("[vehicle]\n" + "\n".join(f"{k} = {v}" for k, v in fields.items()) + "\n")
    assert load_vehicle(full, "suspended").sprung_mass == 1000.0
    bad = {
        '[vehicle]\npreset = "small-ev"\nmass = 3\n': "vehicle field must be one of",
        '[vehicle]\npreset = "small-ev"\nk2 = "soft"\n': "k2 must be a number",
        '[vehicle]\npreset = "small-ev"\nk2 = -1\n': "k2 must be a finite number in \\[1, 1e10\\] N/m",
        "[vehicle]\nlf = 1.0\n": "missing sprung_mass",
        "[car]\n": "have a \\[vehicle\\] table",
        "[vehicle\n": "be valid TOML",
    }
    for text, match in bad.items():
        p = tmp_path / "bad.toml"
        p.write_text(text)
        with pytest.raises(InputError, match=match):
            load_vehicle(p, "integral")
    with pytest.raises(InputError, match="vehicle file must exist"):
        load_vehicle(tmp_path / "none.toml", "integral")
