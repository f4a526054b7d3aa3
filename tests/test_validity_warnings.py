"""Validity warnings of the linear spectral result (issue 11 item 3): thresholds, `mounttune rms`, the study output.

References are independent of the code under test: the Gaussian tail is scipy.stats.norm.sf, the
limits are the numbers stated in the issue (1e-3, 3σ against 0.08 m and 0.015 m).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm

from mounttune.metrics.validity import spectral_warnings

W = 3800.0  # N, a static wheel load
CLEARANCE, RATTLE = 0.08, 0.015  # m, models/nonsmooth.NonSmooth defaults (stated in the issue)


def _rules(ws) -> list[str]:
    return [w.rule for w in ws]


# ----- thresholds at and across their edges --------------------------------------------------------
def test_lift_off_edge_is_probability_1e_3() -> None:
    edge = W / norm.isf(1e-3)  # σ with Φ(−W/σ) = 1e-3, i.e. W = 3.09σ
    assert norm.isf(1e-3) == pytest.approx(3.0902, abs=1e-4)
    below = spectral_warnings({"contact_force": edge * (1 - 1e-9)}, W)
    above = spectral_warnings({"contact_force": edge * (1 + 1e-9)}, W)
    assert below == []
    assert _rules(above) == ["lift_off"]
    w = above[0]
    assert w.quantity == "contact_force" and w.limit == 1e-3 and w.design is None
    assert w.value == pytest.approx(norm.sf(W / (edge * (1 + 1e-9))), rel=1e-9)
    assert w.value > 1e-3
    # well across: σ = W/2 → Φ(−2) = 2.3 %
    far = spectral_warnings({"contact_force": W / 2}, W)[0]
    assert far.value == pytest.approx(norm.sf(2.0), rel=1e-12)
    assert "lift-off" in far.message and f"{norm.sf(2.0):.3g}" in far.message


def test_travel_and_rattle_edges_are_3_sigma_at_the_clearance() -> None:
    at_travel, at_rattle = CLEARANCE / 3, RATTLE / 3
    assert 3 * at_travel == CLEARANCE and 3 * at_rattle == RATTLE  # the edge is exactly representable
    at = spectral_warnings({"contact_force": 100.0, "suspension_travel": at_travel, "motor_rattle": at_rattle}, W)
    assert at == []  # at the limit: no warning
    up_t = np.nextafter(at_travel, 1.0) * (1 + 1e-12)
    up_r = np.nextafter(at_rattle, 1.0) * (1 + 1e-12)
    ws = spectral_warnings({"contact_force": 100.0, "suspension_travel": up_t, "motor_rattle": up_r}, W)
    assert _rules(ws) == ["travel", "rattle"]
    assert ws[0].quantity == "suspension_travel" and ws[0].limit == CLEARANCE and ws[0].value == pytest.approx(3 * up_t)
    assert ws[1].quantity == "motor_rattle" and ws[1].limit == RATTLE and ws[1].value == pytest.approx(3 * up_r)
    # just below either: nothing
    assert spectral_warnings({"suspension_travel": at_travel * (1 - 1e-9), "motor_rattle": at_rattle * (1 - 1e-9)}, W) == []
    # limits are parameters
    assert _rules(spectral_warnings({"suspension_travel": 0.03}, W, clearance=0.1)) == []
    assert _rules(spectral_warnings({"suspension_travel": 0.03}, W)) == ["travel"]


def test_vectorised_over_designs_nan_and_inf() -> None:
    edge = W / norm.isf(1e-3)
    sigma = np.array([edge * 0.99, edge * 1.01, np.inf, np.nan])
    travel = np.array([0.02, 0.02, 0.02, 0.03])  # 3σ: 0.06, 0.06, 0.06, 0.09
    ws = spectral_warnings({"contact_force": sigma, "suspension_travel": travel}, W)
    assert [(w.design, w.rule) for w in ws] == [(1, "lift_off"), (2, "lift_off"), (3, "travel")]
    assert ws[0].value == pytest.approx(norm.sf(W / sigma[1]), rel=1e-9)
    assert ws[1].value == 0.5  # unbounded spread: one half
    # per-design static loads broadcast too
    ws = spectral_warnings({"contact_force": np.array([1000.0, 1000.0])}, np.array([5000.0, 2000.0]))
    assert [(w.design, w.rule) for w in ws] == [(1, "lift_off")]
    assert ws[0].value == pytest.approx(norm.sf(2.0), rel=1e-12)


# ----- mounttune rms ------------------------------------------------------------------------------
def _check_against_detail(data: dict) -> list[tuple[str, float]]:
    """The warnings an independent reading of the --detail numbers predicts: (rule, value)."""
    r, load = data["rms"], data["road_holding"]["static_load"]
    out = []
    p = norm.sf(load / r["contact_force"])
    if p > 1e-3:
        out.append(("lift_off", p))
    if 3 * r["suspension_travel"] > CLEARANCE:
        out.append(("travel", 3 * r["suspension_travel"]))
    if "motor_rattle" in r and 3 * r["motor_rattle"] > RATTLE:
        out.append(("rattle", 3 * r["motor_rattle"]))
    return out


def test_rms_rough_road_warns_of_lift_off_for_the_integral_motor(cli) -> None:
    res = cli("rms", "--motor", "integral", "--road-class", "E", "--json", "--detail")
    assert res.returncode == 0, res.stderr
    data = res.json()
    sigma, load = data["rms"]["contact_force"], data["road_holding"]["static_load"]
    p = norm.sf(load / sigma)
    assert p > 1e-3  # ISO E at 20 m/s: Φ(−W/σ) ≈ 0.13
    got = [(w["rule"], w["value"]) for w in data["validity"]]
    want = _check_against_detail(data)
    assert [g[0] for g in got] == [w[0] for w in want] and "lift_off" in [g[0] for g in got]
    for (_, gv), (_, wv) in zip(got, want):
        assert gv == pytest.approx(wv, rel=1e-9)
    for w in data["validity"]:
        assert set(w) >= {"quantity", "value", "limit", "rule", "message"}
    # text mode: the warnings follow the table
    txt = cli("rms", "--motor", "integral", "--road-class", "E")
    assert txt.returncode == 0, txt.stderr
    lines = txt.stdout.splitlines()
    i_table = max(i for i, line in enumerate(lines) if line.startswith("lift_off_probability"))
    warn = [i for i, line in enumerate(lines) if line.startswith("WARNING (integral)")]
    assert len(warn) == len(want) and min(warn) > i_table
    assert f"{p:.3g}" in lines[warn[0]]


def test_rms_plain_json_is_unchanged(cli) -> None:
    from mounttune.models.quarter import preset

    for motor in ("integral", "suspended"):
        res = cli("rms", "--motor", motor, "--road-class", "E", "--json")
        assert res.returncode == 0, res.stderr
        data = res.json()
        assert set(data) == set(preset("seed-low", motor).output_names()) | {"body_accel_wk"}
        assert all(v is None or isinstance(v, float) for v in data.values())
    both = cli("rms", "--motor", "integral", "--motor", "suspended", "--json").json()
    assert set(both) == {"integral", "suspended"} and "validity" not in both["integral"]


# ----- the default study: knee and integral baseline on ISO C at 20 m/s ---------------------------
def _pareto(cli, tmp_path: Path, *args: str):
    """Run a study; (the CLI result, front.json)."""
    out = tmp_path / "out"
    res = cli("pareto", *args, "--out", str(out), "--no-plot", timeout=300)
    assert res.returncode == 0, res.stderr
    return res, json.loads((out / "front.json").read_text())


def test_default_study_knee_and_integral_baseline_hold_on_iso_c(cli, tmp_path) -> None:
    res, rep = _pareto(cli, tmp_path, "--no-report")
    assert rep["road"] == {"class": "C", "speed": 20.0}
    knee = rep["knee"]
    assert set(knee) == {"index", "k3", "c3", "contact_force", "body_accel", "constraints", "status", "validity"}
    # the knee through `mounttune rms`
    kd = cli("rms", "--motor", "suspended", "--k3", repr(knee["k3"]), "--c3", repr(knee["c3"]), "--json", "--detail").json()
    assert kd["rms"]["contact_force"] == pytest.approx(knee["contact_force"], rel=1e-9)
    assert _check_against_detail(kd) == [] and kd["validity"] == [] and knee["validity"] == []
    assert norm.sf(kd["road_holding"]["static_load"] / kd["rms"]["contact_force"]) < 1e-3
    # the integral baseline: the study's wheel carries the motor, m1 + m3 = 30 + 20 kg
    base = rep["baselines"]["integral"]
    bd = cli("rms", "--motor", "integral", "--m1", "50", "--json", "--detail").json()
    assert bd["rms"]["contact_force"] == pytest.approx(base["contact_force"], rel=1e-9)
    assert _check_against_detail(bd) == [] and bd["validity"] == [] and base["validity"] == []
    assert all(b["validity"] == [] for b in rep["baselines"].values())
    assert "linear model: ok for the knee and every baseline" in res.stdout


def test_rough_study_warns_in_front_json_summary_and_html(cli, tmp_path) -> None:
    from mounttune.commands.pareto import default_study_path

    text = default_study_path().read_text()
    text = text.replace('class = "C"', 'class = "E"').replace("points = 400", "points = 20")
    text = re.sub(r"\[constraints\.(rattle_space|suspension_travel|road_holding)\]\n(?:.+\n)*", "", text)
    study = tmp_path / "rough.toml"
    study.write_text(text)
    res, rep = _pareto(cli, tmp_path, str(study))
    base = rep["baselines"]["integral"]
    bd = cli("rms", "--motor", "integral", "--m1", "50", "--road-class", "E", "--json", "--detail").json()
    assert bd["rms"]["contact_force"] == pytest.approx(base["contact_force"], rel=1e-9)
    p = norm.sf(bd["road_holding"]["static_load"] / bd["rms"]["contact_force"])
    assert p > 1e-3
    lift = [w for w in base["validity"] if w["rule"] == "lift_off"]
    assert len(lift) == 1 and lift[0]["value"] == pytest.approx(p, rel=1e-9)
    assert [(w["rule"], pytest.approx(w["value"], rel=1e-9)) for w in base["validity"]] == _check_against_detail(bd)
    assert rep["knee"]["validity"]  # the knee is questionable on ISO E too
    assert any(line.startswith("WARNING (integral)") and f"{p:.3g}" in line for line in res.stdout.splitlines())
    html = (tmp_path / "out" / "report.html").read_text()
    cells = re.findall(r'data-quantity="linear_model"[^>]*>([^<]*)<', html)
    assert cells and all(c.startswith("warning: lift_off") for c in cells)
