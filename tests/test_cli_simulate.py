"""``mounttune simulate`` through the installed command, parsing its JSON."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from mounttune.models.quarter import G


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "mounttune.cli", "simulate", *args], capture_output=True, text=True, timeout=120)


def test_json_suspended_jump() -> None:
    out = _run("--car", "seed-low", "--motor", "suspended", "--road", "jump", "--speed", "20", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    for key in ("cg_accel", "wheel_accel", "contact_force", "motor_rattle", "suspension_travel", "pitch", "roll"):
        assert {"peak", "rms"} <= set(data[key]), key
    assert set(data["per_wheel"]) == {"fl", "fr", "rl", "rr"}
    assert data["degrees_of_freedom"] == 11
    # Static load of a seed-low suspended corner: (30 + 330 + 20) kg · g (quarter.static_load).
    assert data["static_wheel_loads_N"]["fl"] == pytest.approx(380 * G, rel=1e-9)
    assert data["duration_s"] == pytest.approx(10.0)
    assert "exact" in data["method"]


def test_json_integral_has_no_rattle_and_overrides_apply() -> None:
    a = json.loads(_run("--motor", "integral", "--road", "sine15", "--duration", "1", "--json").stdout)
    b = json.loads(_run("--motor", "integral", "--road", "sine15", "--duration", "1", "--c2", "3000", "--json").stdout)
    assert "motor_rattle" not in a and a["degrees_of_freedom"] == 7
    assert a["cg_accel"]["peak"] != b["cg_accel"]["peak"]


def test_several_motors_and_plot(tmp_path) -> None:
    png = tmp_path / "traces.png"
    out = _run("--motor", "integral", "--motor", "detached", "--road", "sine10", "--duration", "1", "--json", "--plot", str(png))
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert set(data["configurations"]) == {"integral", "detached"}
    assert png.stat().st_size > 10_000


def test_table_output_and_csv_road(tmp_path) -> None:
    csv = tmp_path / "road.csv"
    csv.write_text("distance,height\n" + "\n".join(f"{i * 0.5},{0.01 * (i % 2)}" for i in range(200)) + "\n")
    out = _run("--motor", "detached", "--road", str(csv), "--speed", "10")
    assert out.returncode == 0, out.stderr
    assert "static wheel loads" in out.stdout and "cg_accel" in out.stdout and "body heave" in out.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["--road", "cobbles"], "--road must be jump, jump-left, sine10"),
        (["--speed", "-5"], "--speed must be a finite number > 0 m/s, got -5.0"),
        (["--road", "iso:Q"], "--road must be"),
        (["--motor", "hover"], "--motor must be one of"),
        (["--k3", "-1"], "--k3 must be a finite number in [1, 1e10] N/m"),
        (["--m1", "40"], "--m1 must not be given to simulate"),
        (["--duration", "0"], "--duration must be a finite number > 0 s"),
    ],
)
def test_bad_input_exit_2(args: list[str], message: str) -> None:
    out = _run(*args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr


@pytest.mark.parametrize(
    "text, message",
    [("0,0\n1,0\n0.5,0\n", "bad.csv line 3 must have a distance greater"), ("0,0\n1,nan\n2,0\n", "bad.csv line 2 must hold finite numbers")],
)
def test_bad_csv_exit_2(tmp_path, text: str, message: str) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(text)
    out = _run("--road", str(p))
    assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_iso_random_road_says_its_rms_is_band_limited() -> None:
    """An ISO random road converges to the band-limited spectrum's RMS, not ``mounttune rms``'s
    white-velocity value: simulate says so, and the 3.3 % it quotes for the seed-low suspended
    motor's contact force is checked here by direct quadrature of |H|² over the band, with the
    3-DOF transfer function written out in this test (seed Table I/III values, k3 32 kN/m, c3 1000 N·s/m)."""
    from scipy.integrate import quad

    out = _run("--road", "iso:C", "--duration", "2", "--json")
    assert out.returncode == 0, out.stderr
    note = json.loads(out.stdout)["random_road_band"]
    assert "0.011–2.83 cycles/m" in note and "--iso-band" in note and "3.3 %" in note
    text = _run("--road", "iso:C", "--duration", "2")
    assert "note: the ISO random road is band-limited" in text.stdout
    assert "random_road_band" not in json.loads(_run("--road", "jump", "--duration", "7", "--json").stdout)

    m1, m2, m3, k1, c1, k2, c2, k3, c3 = 30.0, 330.0, 20.0, 180000.0, 50.0, 16000.0, 1496.0, 32000.0, 1000.0

    def tyre_force_per_road_velocity(f: float) -> float:
        s = 2j * np.pi * f
        M = np.diag([m1, m2, m3]).astype(complex) * s**2
        K = np.array([[k1 + k2 + k3, -k2, -k3], [-k2, k2, 0.0], [-k3, 0.0, k3]], dtype=complex)
        C = np.array([[c1 + c2 + c3, -c2, -c3], [-c2, c2, 0.0], [-c3, 0.0, c3]], dtype=complex)
        x = np.linalg.solve(M + C * s + K, np.array([k1 + c1 * s, 0.0, 0.0]))  # per unit road displacement
        return abs(k1 * (1.0 - x[0])) / abs(s)  # contact_force = k1·(x0 − x1), the tyre spring's force, per unit road velocity

    # ISO C at 20 m/s, w = 2: single-sided road-velocity PSD (2π n0)² Gd(n0) v, constant in f
    psd = (2 * np.pi * 0.1) ** 2 * 256e-6 * 20.0
    band = quad(lambda f: tyre_force_per_road_velocity(f) ** 2 * psd, 0.011 * 20, 2.83 * 20, limit=400, epsabs=0)[0]
    whole = band + quad(lambda f: tyre_force_per_road_velocity(f) ** 2 * psd, 2.83 * 20, np.inf, limit=400)[0] \
        + quad(lambda f: tyre_force_per_road_velocity(f) ** 2 * psd, 0.0, 0.011 * 20, limit=400)[0]
    assert 100 * (1 - np.sqrt(band / whole)) == pytest.approx(3.3, abs=0.05)
