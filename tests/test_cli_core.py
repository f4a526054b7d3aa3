"""`mounttune response` and `mounttune rms` through the installed command, as users call them."""

from __future__ import annotations

import math

import pytest

from mounttune.metrics.response import frequency_response
from mounttune.metrics.rms import rms
from mounttune.models.quarter import preset
from mounttune.road.spectrum import RoadSpectrum


def test_response_json_acceptance_interface(cli) -> None:
    res = cli("response", "--car", "seed-high", "--motor", "suspended", "--k3", "40000", "--c3", "800",
              "--fmin", "0.5", "--fmax", "30", "--amplitude", "0.005", "--json")
    assert res.returncode == 0, res.stderr
    data = res.json()
    assert data["params"] == {"m1": 30.0, "m2": 330.0, "m3": 20.0, "k1": 360000.0, "c1": 50.0,
                              "k2": 32000.0, "c2": 1496.0, "k3": 40000.0, "c3": 800.0}
    ref = frequency_response(preset("seed-high", "suspended", k3=40000.0, c3=800.0)).peaks()
    for name in ("contact_force", "body_accel", "body_force"):
        assert data["peaks"][name]["value"] == pytest.approx(float(ref[name].value), rel=1e-12)
        assert data["peaks"][name]["frequency_hz"] == pytest.approx(float(ref[name].frequency_hz), rel=1e-12)
    assert data["plot"] and data["plot"].endswith(".png")


def test_response_writes_overlaid_plot(cli, tmp_path) -> None:
    out = tmp_path / "fig" / "r.png"
    res = cli("response", "--car", "seed-low", "--plot", str(out))
    assert res.returncode == 0, res.stderr
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for motor in ("integral", "detached", "suspended"):
        assert f"[{motor}]" in res.stdout


def test_rms_json_acceptance_interface(cli) -> None:
    res = cli("rms", "--car", "seed-low", "--motor", "suspended", "--k3", "25000", "--c3", "1200",
              "--road-class", "C", "--speed", "20", "--json")
    assert res.returncode == 0, res.stderr
    data = res.json()
    ref = rms(preset("seed-low", "suspended", k3=25000.0, c3=1200.0), RoadSpectrum.iso("C", 20.0))
    for name in ("body_accel", "body_accel_wk", "contact_force", "suspension_travel", "motor_rattle"):
        assert data[name] == pytest.approx(float(ref.values[name]), rel=1e-12)
    assert data["contact_force_total"] is None  # infinite under white road velocity: strict JSON null


def test_rms_detail_and_table(cli) -> None:
    res = cli("rms", "--motor", "integral", "--iso-band", "--json", "--detail")
    data = res.json()
    assert data["method"]["body_accel"] == "quadrature" and data["rel_error_bound"]["body_accel"] < 1e-8
    assert math.isfinite(data["rms"]["contact_force_total"])
    assert 0 < data["road_holding"]["lift_off_probability"] < 1
    table = cli("rms", "--road-class", "D", "--speed", "25")
    assert table.returncode == 0 and "exact H2" in table.stdout and "ISO 2631-1 comfort" in table.stdout


def test_rms_iso_band_is_the_explicit_iso_8608_band(cli) -> None:
    # --iso-band must mean ISO 8608's 0.011-2.83 cycles/m (written out here): the same JSON as
    # --band 0.011 2.83, and not the unbanded result (where the tyre damper makes the total tyre
    # force infinite: null), so that the equality is not vacuous.
    common = ("rms", "--car", "seed-low", "--motor", "suspended", "--json", "--detail")
    iso = cli(*common, "--iso-band")
    explicit = cli(*common, "--band", "0.011", "2.83")
    unbanded = cli(*common)
    assert iso.returncode == explicit.returncode == unbanded.returncode == 0, iso.stderr + explicit.stderr
    assert iso.json()["road"]["band"] == [0.011, 2.83]
    assert iso.json() == explicit.json()
    assert unbanded.json()["rms"]["contact_force_total"] is None
    assert math.isfinite(iso.json()["rms"]["contact_force_total"])
    assert iso.json()["rms"]["body_accel"] != unbanded.json()["rms"]["body_accel"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["rms", "--car", "seed-medium"], "car must be one of seed-high, seed-low"),
        (["rms", "--motor", "hub"], "--motor must be one of integral, detached, suspended, all, got 'hub'"),
        (["rms", "--k3", "-1"], "k3 must be a finite number in [1, 1e10] N/m, got -1.0"),
        (["rms", "--m1", "0"], "m1 must be a finite number in [0.001, 1e6] kg, got 0.0"),
        (["rms", "--c2", "-3"], "c2 must be a finite number in [0, 1e8]"),
        (["rms", "--c3", "nan"], "c3 must be a finite number in [0, 1e8] N·s/m, got nan"),
        (["rms", "--road-class", "Q"], "--road-class must be one of A, B, C, D, E, F, G, H, got 'Q'"),
        (["rms", "--speed", "-5"], "speed must be a finite number in [0.001, 1000] m/s, got -5.0"),
        (["rms", "--band", "2", "1"], "band must have lower < upper limit"),
        (["rms", "--k3", "stiff"], "expected a number, got 'stiff'"),
        (["response", "--fmin", "30", "--fmax", "3"], "--fmin must be < --fmax (3.0 Hz), got 30.0"),
        (["response", "--amplitude", "0"], "--amplitude must be a finite number > 0 m, got 0.0"),
        (["response", "--colour", "red"], "unrecognized arguments: --colour red"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
    ],
)
def test_bad_input_is_one_line_exit_2(cli, tmp_path, args: list[str], message: str) -> None:
    res = cli(*args)
    assert res.returncode == 2
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "results").exists()  # nothing half-written
