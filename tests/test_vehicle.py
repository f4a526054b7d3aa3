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
        ({"sprung_mass": -1.0}, r"sprung_mass must be a finite number > 0 kg, got -1.0"),
        ({"track": 0.0}, r"track must be a finite number > 0 m, got 0.0"),
        ({"c2": -5.0}, r"c2 must be a finite number >= 0 N·s/m, got -5.0"),
        ({"k1": math.nan}, r"k1 must be a finite number > 0 N/m"),
        ({"lf": np.array([1.0, 1.2])}, r"lf must be a scalar"),
        ({"k3": np.array([1.0, np.inf])}, r"k3 must be finite for every design"),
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
        '[vehicle]\npreset = "small-ev"\nk2 = -1\n': "k2 must be a finite number > 0 N/m",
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
