"""``mounttune simulate`` with a seat: the seat's outputs in its JSON and table.

References are independent of the seat outputs under test:

* physics of a very stiff cushion: the occupant then moves with the body point under the seat, so
  its acceleration is the body's ``cg_accel − x·pitch_accel + y·roll_accel`` (ISO 8855 axes, the
  seat at (x, y) from the mass centre; :mod:`mounttune.models.vehicle`), computed here from the
  body's own traces, and the cushion travel is ``−(m/k)·seat_accel`` (Newton on the occupant,
  the damper's share ``c·ω/k`` small below the cushion's 184 Hz);
* the exact whole-vehicle RMS (:func:`mounttune.metrics.vehicle_rms.vehicle_rms`, Gramian with the
  wheelbase delay under white road velocity), which ``rms --vehicle --seat driver`` prints, against
  the simulated RMS on long ISO 8608 random roads (a different method: a time simulation of a
  band-limited sum of sinusoids).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mounttune.metrics.comfort import WE, WK, comfort_reaction, weighting_gain
from mounttune.metrics.vehicle_rms import vehicle_rms
from mounttune.models.vehicle import SEAT_PRESETS, vehicle_preset
from mounttune.road.spectrum import RoadSpectrum

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = {"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "mounttune", "simulate", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=300)


def _stiff_vehicle(tmp_path: Path, k: float) -> tuple[Path, float, float, float, float]:
    """A small-EV vehicle file with a seat of cushion stiffness k (N/m), ζ = 0.3, 75 kg at (0.1, 0.37) m."""
    mass, x, y = 75.0, 0.1, 0.37
    c = 2.0 * 0.3 * math.sqrt(k * mass)
    path = tmp_path / f"stiff-{k:g}.toml"
    path.write_text(f'[vehicle]\npreset = "small-ev"\n\n[seat]\nk = {k!r}\nc = {c!r}\nmass = {mass!r}\nx = {x!r}\ny = {y!r}\n')
    return path, k, mass, x, y


def _traces(path: Path) -> dict[str, np.ndarray]:
    with path.open() as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {h.split(" [")[0]: data[:, i] for i, h in enumerate(rows[0])}


def test_stiff_cushion_seat_values_are_the_body_point_under_the_seat(tmp_path: Path) -> None:
    rel = {}
    for k in (1e6, 1e8):  # cushion at 18 Hz and 184 Hz
        vehicle, k, mass, x, y = _stiff_vehicle(tmp_path, k)
        out = tmp_path / f"out-{k:g}"
        # the left track only: the jump pitches and rolls the body, so x and y both matter
        p = _run("--vehicle", str(vehicle), "--motor", "suspended", "--road", "jump-left", "--json", "--out", str(out))
        assert p.returncode == 0, p.stderr
        doc = json.loads(p.stdout)
        tr = _traces(out / "traces_suspended.csv")
        body = tr["cg_accel"] - x * tr["pitch_accel"] + y * tr["roll_accel"]
        body_peak, body_rms = float(np.max(np.abs(body))), float(np.sqrt(np.mean(body**2)))
        seat = doc["seat_accel"]
        assert seat["unit"] == "m/s²" and doc["seat_travel"]["unit"] == "m"
        assert doc["seat"]["k_N_m"] == k and doc["seat"]["mass_kg"] == mass
        rel[k] = (abs(seat["peak"] / body_peak - 1.0), abs(seat["rms"] / body_rms - 1.0),
                  abs(doc["seat_travel"]["rms"] / (mass / k * seat["rms"]) - 1.0))
    # 184 Hz cushion: within 1 % (observed 0.06 % peak, 0.08 % RMS, 0.01 % travel); the 18 Hz cushion
    # is measurably off (observed 9.3 % RMS), so the check can tell the seat from the body point
    assert rel[1e8][0] < 0.01 and rel[1e8][1] < 0.01 and rel[1e8][2] < 0.01, rel
    assert rel[1e6][1] > 0.05, rel


def test_seat_rms_on_long_random_roads_matches_the_exact_rms(tmp_path: Path) -> None:
    spec = vehicle_preset("small-ev", "seed-low", "suspended").with_(seat=SEAT_PRESETS["driver"])
    names = ["seat_accel", "seat_travel", "seat_accel_wk", "pitch_accel_we", "roll_accel_we", "seat_comfort_av"]
    exact = vehicle_rms(spec, "suspended", RoadSpectrum.iso("C", 20.0), names).values
    ratios: dict[str, list[float]] = {n: [] for n in names}
    for seed in (1, 2, 3, 4):
        p = _run("--seat", "driver", "--motor", "suspended", "--road", f"iso:C:{seed}", "--speed", "20",
                 "--duration", "200", "--from", "5", "--json")
        assert p.returncode == 0, p.stderr
        doc = json.loads(p.stdout)
        assert doc["seat"]["name"] == SEAT_PRESETS["driver"].name
        for name in ratios:
            ratios[name].append(doc[name]["rms"] / float(exact[name]))
    # one 195 s window scatters about the exact value by σ ≈ 0.9-1.5 % (roll_accel_we 2.4 %; seeds 1-8,
    # measured); the mean of four by half that: 3 % (roll 5 %) is > 4σ, and the road's band
    # (0.011-2.83 cycles/m) removes < 0.5 % here (mean over the 8 seeds 0.999-1.002, roll 0.989)
    for name, r in ratios.items():
        assert abs(np.mean(r) - 1.0) < (0.05 if name == "roll_accel_we" else 0.03), (name, r)
    assert doc["seat_comfort_av"]["comfort"] == comfort_reaction(doc["seat_comfort_av"]["rms"])


def test_weighted_seat_traces_have_the_weighting_gain_on_a_sine_road() -> None:
    # steady state on a sine road: a weighted output is the unweighted one times |W(j2πf)|, the
    # weighting's gain from its sections (metrics.comfort.weighting_gain: the product of the section
    # transfer functions, not the state space the simulation runs; Wk is checked against the
    # ISO 2631-1 table for Wk in tests/test_comfort.py); observed agreement ~1e-5
    for f in (1.0, 8.0):
        p = _run("--seat", "driver", "--motor", "suspended", "--road", f"sine:{f:g}", "--duration", "12", "--from", "8", "--json")
        assert p.returncode == 0, p.stderr
        doc = json.loads(p.stdout)
        for w, src, weighting in (("seat_accel_wk", "seat_accel", WK), ("pitch_accel_we", "pitch_accel", WE),
                                  ("roll_accel_we", "roll_accel", WE)):
            gain = float(weighting_gain(weighting, f))
            assert doc[w]["peak"] / doc[src]["peak"] == pytest.approx(gain, rel=1e-3), (f, w)
            assert doc[w]["rms"] / doc[src]["rms"] == pytest.approx(gain, rel=1e-3), (f, w)


def test_seat_flag_none_removes_a_file_seat_and_bad_value_is_one_line(tmp_path: Path) -> None:
    vehicle = _stiff_vehicle(tmp_path, 1e6)[0]
    p = _run("--vehicle", str(vehicle), "--motor", "integral", "--seat", "none", "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert not {"seat", "seat_accel", "seat_travel", "seat_accel_wk", "seat_comfort_av"} & set(doc)
    p = _run("--seat", "passenger", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and p.stdout == "" and "Traceback" not in p.stderr
    assert p.stderr.strip() == "mounttune: error: --seat must be one of none, driver, got 'passenger'"
    assert not (tmp_path / "o").exists()
    # the table lists the seat and its two rows
    p = _run("--seat", "driver", "--motor", "integral", "--road", "sine:2", "--duration", "1")
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert any(line.startswith("seat: ") for line in lines)
    assert [line.split()[:2] for line in lines if line.startswith(("seat_", "pitch_accel_we", "roll_accel_we"))] == [
        ["seat_accel", "m/s²"], ["seat_travel", "m"], ["seat_accel_wk", "m/s²"], ["pitch_accel_we", "rad/s²"], ["roll_accel_we", "rad/s²"]]
    assert sum(line.startswith("ISO 2631-1 comfort at the seat (integral; simulated): a_v = ") for line in lines) == 1


def test_a_run_of_some_outputs_equals_those_rows_of_the_full_run_and_names_an_unknown_one() -> None:
    """``simulate_vehicle(..., outputs=...)`` (what a report draws: 3 of the outputs) gives the same
    traces as the full run with the seat's weighting filters in its state, to rounding: the filters
    are driven by the car and never drive it back, so leaving them out changes no other output."""
    from mounttune.errors import InputError
    from mounttune.road.profiles import Jump
    from mounttune.simulate.vehicle_run import simulate_vehicle

    from dataclasses import replace

    spec = replace(vehicle_preset("small-ev", "seed-low", "suspended", k3=np.array([20000.0, 40000.0])), seat=SEAT_PRESETS["driver"])
    full = simulate_vehicle(spec, "suspended", Jump(), 20.0, duration=2.0).result
    names = ["motor_rattle_fl", "cg_accel", "contact_force_fl"]
    some = simulate_vehicle(spec, "suspended", Jump(), 20.0, duration=2.0, outputs=names).result
    assert some.names == tuple(names) and "seat_accel_wk" in full.names
    for name in names:
        ref = full.trace(name)
        assert np.allclose(some.trace(name), ref, rtol=0.0, atol=1e-10 * float(np.max(np.abs(ref))))
        assert np.allclose(some.peak[:, some.index(name)], full.peak[:, full.index(name)], rtol=1e-10)
    with pytest.raises(InputError, match="outputs must be one of the car's outputs .*got 'motor_rattle'"):
        simulate_vehicle(spec, "suspended", Jump(), 20.0, duration=0.1, outputs=["motor_rattle"])
