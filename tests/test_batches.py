"""A bad design inside a batch spoils nothing but itself, on every batched entry point (issue 13, item 3).

Each test evaluates one batch that mixes good designs with

* unstable ones (negative mount damping c3 or stiffness k3: a root of the characteristic
  polynomial in the right half plane, so no steady state and no finite variance),
* singular ones (k3 = 0: the motor has no static position, det K = 0; m3 = 0: the mass matrix is
  singular and the order of the network drops),
* non-finite ones (NaN, inf),

and checks that (a) every good design gives the value it gives when evaluated alone (rtol 1e-12;
the reference is the same code on a batch of one, so a batch-wide failure, a poisoned stationarity
test or a whole-batch fallback shows as a mismatch or an exception), (b) each bad design gives inf
(unstable) or NaN (cannot be computed) as documented, and (c) no exception and no numpy
RuntimeWarning escapes (everything runs under ``warnings.simplefilter("error")``).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.metrics.response import frequency_response
from mounttune.metrics.rms import rms
from mounttune.models.quarter import preset
from mounttune.models.vehicle import vehicle_preset
from mounttune.road.profiles import Sine
from mounttune.road.spectrum import RoadSpectrum
from mounttune.simulate.engine import (
    displacement_response,
    output_map,
    simulate_network,
)
from mounttune.simulate.vehicle_run import simulate_vehicle

DEFAULT = Path(__file__).resolve().parents[1] / "studies" / "default.toml"
WHITE = RoadSpectrum.iso("C", 20.0)
BAND = RoadSpectrum.iso("C", 20.0, band=(0.011, 2.83))

# (k3 N/m, c3 N·s/m, m3 kg, expected): "good", "inf" (unstable) or "nan" (cannot be computed)
DESIGNS = [
    (32000.0, 1000.0, 20.0, "good"),
    (32000.0, -2000.0, 20.0, "inf"),  # negative mount damping
    (60000.0, 400.0, 20.0, "good"),
    (-5000.0, 1000.0, 20.0, "inf"),  # negative mount stiffness: det K < 0
    (0.0, 1000.0, 20.0, "nan"),  # k3 = 0: det K = 0, no static motor position
    (32000.0, 1000.0, 0.0, "nan"),  # m3 = 0: singular mass matrix
    (np.nan, 1000.0, 20.0, "nan"),
    (np.inf, 1000.0, 20.0, "nan"),
    (32000.0, np.nan, 20.0, "nan"),
    (15000.0, 2500.0, 25.0, "good"),
]
K3, C3, M3 = (np.array([d[i] for d in DESIGNS]) for i in range(3))
KIND = np.array([d[3] for d in DESIGNS])
GOOD = np.flatnonzero(KIND == "good")
OUTPUTS = ["contact_force", "body_accel", "motor_rattle", "body_accel_wk"]


@pytest.fixture(autouse=True)
def _warnings_are_errors() -> Iterator[None]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def _car(i: int | None = None):  # type: ignore[no-untyped-def]
    if i is None:
        return preset("seed-low", "suspended", k3=K3, c3=C3, m3=M3)
    return preset("seed-low", "suspended", k3=K3[i], c3=C3[i], m3=M3[i])


def _check_kinds(values: np.ndarray, axis_tail: int = 0) -> None:
    """Row i of ``values`` (designs first) is inf / NaN everywhere for the bad designs."""
    for i, kind in enumerate(KIND):
        v = values[i]
        if kind == "inf":
            assert np.all(np.isposinf(v)), (i, v)
        elif kind == "nan":
            assert np.all(np.isnan(v)), (i, v)
        else:
            assert np.all(np.isfinite(v)), (i, v)


@pytest.mark.parametrize("spectrum", [WHITE, BAND], ids=["exact", "quadrature"])
def test_rms_batch(spectrum: RoadSpectrum) -> None:
    batch = rms(_car(), spectrum, OUTPUTS, chunk=4)  # chunks of 4: bad designs in several chunks
    for name in OUTPUTS:
        _check_kinds(batch.values[name])
        for i in GOOD:
            alone = rms(_car(i), spectrum, OUTPUTS)
            np.testing.assert_allclose(batch.values[name][i], alone.values[name], rtol=1e-12, atol=0)
    if spectrum is BAND:  # the error bound comes from the good designs only and stays tight
        assert max(batch.rel_error.values()) < 1e-6


def test_seed_example_of_the_issue() -> None:
    """Issue 13's example: the band-limited (quadrature) path gave 1003 N for an unstable c3 = −2000."""
    res = rms(preset("seed-low", "suspended", c3=np.array([1000.0, -2000.0])), BAND, ["contact_force"])
    assert np.isfinite(res.values["contact_force"][0]) and np.isposinf(res.values["contact_force"][1])


def test_first_design_bad_does_not_decide_stationarity() -> None:
    """Stationarity (finite variance under white road velocity) is topological; a NaN or singular
    first design must not make every output of the batch infinite."""
    order = [6, 4, 0, 2]  # NaN first, then k3 = 0, then good ones
    car = preset("seed-low", "suspended", k3=K3[order], c3=C3[order], m3=M3[order])
    res = rms(car, WHITE, ["contact_force"])
    assert np.isnan(res.values["contact_force"][:2]).all()
    for j, i in enumerate(order[2:], start=2):
        np.testing.assert_allclose(res.values["contact_force"][j], rms(_car(i), WHITE, ["contact_force"]).values["contact_force"], rtol=1e-12)


def test_frequency_response_and_peaks_batch() -> None:
    f = np.geomspace(0.5, 30.0, 200)
    names = ["contact_force", "body_accel", "motor_rattle", "body_accel_wk"]
    batch = frequency_response(_car(), f, outputs=names)
    peaks = batch.peaks()
    for name in names:
        _check_kinds(batch.amplitude[name])
        _check_kinds(peaks[name].value)
        assert np.all(np.isnan(peaks[name].frequency_hz[KIND != "good"]))  # no steady state: no resonance
        for i in GOOD:
            alone = frequency_response(_car(i), f, outputs=names)
            np.testing.assert_allclose(batch.amplitude[name][i], alone.amplitude[name], rtol=1e-12, atol=0)
            pk = alone.peaks()[name]
            np.testing.assert_allclose(peaks[name].value[i], pk.value, rtol=1e-12)
            np.testing.assert_allclose(peaks[name].frequency_hz[i], pk.frequency_hz, rtol=1e-12)


def test_state_space_frequency_responses_batch() -> None:
    """models.network.StateSpace.frequency_response and simulate.engine.displacement_response."""
    f = np.array([1.0, 5.0, 12.0])
    car = _car()
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in ("contact_force", "body_accel")]
    ss = net.state_space(outs)
    hv = ss.frequency_response(f)  # (designs, F, outputs, inputs)
    hd = displacement_response(ss, output_map(net, outs, ss), f)
    _check_kinds(np.abs(hv))
    _check_kinds(np.abs(hd))
    for i in GOOD:
        one = _car(i)
        n1 = one.network()
        o1 = [o for o in one.outputs(n1) if o.name in ("contact_force", "body_accel")]
        s1 = n1.state_space(o1)
        np.testing.assert_allclose(hv[i], s1.frequency_response(f), rtol=1e-12, atol=0)
        np.testing.assert_allclose(hd[i], displacement_response(s1, output_map(n1, o1, s1), f), rtol=1e-12, atol=0)


def _sim_kinds(stable: np.ndarray, peak: np.ndarray) -> None:
    # a simulation cannot tell 'unstable' from 'singular' by value: both are NaN with stable False
    for i, kind in enumerate(KIND):
        assert bool(stable[i]) == (kind == "good"), i
        assert np.all(np.isfinite(peak[i])) == (kind == "good"), i
        if kind != "good":
            assert np.all(np.isnan(peak[i]))


def test_simulate_network_batch() -> None:
    t = np.arange(0, 1501) * 1e-3
    road = (0.005 * np.sin(2 * np.pi * 8.0 * t))[None, :]
    car = _car()
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in ("contact_force", "body_accel", "motor_rattle")]
    res = simulate_network(net, outs, t, road)
    _sim_kinds(res.stable, res.peak)
    for i in GOOD:
        one = _car(i)
        n1 = one.network()
        alone = simulate_network(n1, [o for o in one.outputs(n1) if o.name in res.names], t, road)
        np.testing.assert_allclose(res.peak[i], alone.peak, rtol=1e-12, atol=0)
        np.testing.assert_allclose(res.rms[i], alone.rms, rtol=1e-12, atol=0)


def test_simulate_vehicle_batch_with_corner_arrays() -> None:
    """Issue 13's example: one k3 = 0 made the whole vehicle batch NaN; a NaN k3 raised."""
    base = vehicle_preset("small-ev", "seed-low", "suspended")
    spec = base.with_(k3=K3, c3=C3, m_motor=np.where(M3 == 0.0, 0.0, 20.0))
    run = simulate_vehicle(spec, "suspended", Sine(10.0), 20.0, duration=0.5)
    _sim_kinds(run.result.stable, run.result.peak)
    loads = spec.static_wheel_loads("suspended")
    for i in GOOD:
        alone = simulate_vehicle(base.with_(k3=K3[i], c3=C3[i]), "suspended", Sine(10.0), 20.0, duration=0.5).result
        np.testing.assert_allclose(run.result.peak[i], alone.peak, rtol=1e-12, atol=0)
        np.testing.assert_allclose(run.result.rms[i], alone.rms, rtol=1e-12, atol=0)
        one = base.with_(k3=K3[i], c3=C3[i]).static_wheel_loads("suspended")
        for c in loads:
            np.testing.assert_allclose(loads[c][i], one[c], rtol=1e-12)
    # static loads need only a regular K: NaN for k3 = 0 and the non-finite k3, finite otherwise
    for c in loads:
        assert np.isnan(loads[c][[4, 6, 7]]).all()


def test_problem_evaluate_batch() -> None:
    problem = QuarterCarProblem(load_study(DEFAULT))
    names = [v.name for v in problem.variables]
    assert names == ["k3", "c3"]
    X = np.column_stack([K3, C3])
    rows = [i for i in range(len(DESIGNS)) if M3[i] == 20.0]  # the study's car fixes m3
    ev = problem.evaluate(X[rows])
    for j, i in enumerate(rows):
        if KIND[i] == "good":
            alone = problem.evaluate(X[i : i + 1])
            np.testing.assert_allclose(ev.F[j], alone.F[0], rtol=1e-12, atol=0)
            np.testing.assert_allclose(ev.C[j], alone.C[0], rtol=1e-12, atol=0)
        else:
            assert np.all(np.isposinf(ev.F[j])), (i, ev.F[j])  # objectives: inf for any bad design
