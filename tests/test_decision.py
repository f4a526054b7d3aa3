"""The decision stage (mounttune.review.decision) and decision.json, through the installed command.

References independent of the decision code: ``mounttune rms`` of the rounded design (a separate
command and code path: the car's exact H2 RMS, not the study problem), front.json's numbers (written
by the report stage) for the gains, and studies built so that each warning must fire or must not.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mounttune.review.decision import (
    WARNING_KINDS,
    Decision,
    DecisionWarning,
    TransientPeak,
    decide,
    gains_percent,
    unlike_designs,
    worst_margin,
)
from mounttune.models.quarter import G  # standard gravity (ISO 80000-3), m/s²
from mounttune.review.numbers import percent, show, significant, specifiable
from test_report import STUDY

EXE = Path(sys.executable).parent / "mounttune"
ROOT = Path(__file__).resolve().parents[1]
SMALL = STUDY  # the report tests' study: seed-low car, suspended motor, ISO C at 20 m/s, 40 × 40 grid over k3, c3
# c3 searched from 2000 N·s/m only: the knee sits on that bound, and a soft, lightly damped baseline
# (the wide study's best-contact-force region) beats every front design on contact force
NARROW = (SMALL.replace('name = "small"', 'name = "narrow"')
          .replace("[variables.c3]\nlow = 10.0", "[variables.c3]\nlow = 2000.0")
          .replace('include = ["integral", "detached", "nominal"]',
                   'include = ["integral", "nominal"]\n\n[[baselines.designs]]\nname = "soft damper"\nk3 = 2.0e4\nc3 = 420.0'))
# no tolerance: every front design holds its constraints, so none breaks them over its (point) box
EXACT = SMALL.replace('name = "small"', 'name = "exact"') + "\n[report.tolerance]\nk3 = 0.0\nc3 = 0.0\n"


def mounttune(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    cmd = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "mounttune.cli"]
    return subprocess.run(cmd + list(args), capture_output=True, text=True, cwd=cwd, timeout=300)


def run_study(d: Path, text: str) -> tuple[Path, dict[str, Any], dict[str, Any], str]:
    name = text.split('"', 2)[1]
    (d / f"{name}.toml").write_text(text)
    out = d / name
    p = mounttune("pareto", f"{name}.toml", "--out", str(out), "--no-report", "--no-plot", cwd=d)
    assert p.returncode == 0, p.stderr
    return out, json.loads((out / "front.json").read_text()), json.loads((out / "decision.json").read_text()), p.stdout


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, dict[str, Any], dict[str, Any], str]]:
    d = tmp_path_factory.mktemp("decision")
    return {name: run_study(d, text) for name, text in (("small", SMALL), ("narrow", NARROW), ("exact", EXACT))}


def kinds(decision: dict[str, Any]) -> set[str]:
    return {w["kind"] for w in decision["warnings"]}


# ----- decision.json ---------------------------------------------------------------------------------
def test_decision_json_has_exactly_the_issue_layout(runs) -> None:
    _, front, decision, _ = runs["small"]
    assert set(decision) == {"recommended", "warnings", "rules"}
    rec = decision["recommended"]
    assert set(rec) == {"name", "design", "objectives", "constraints", "tolerance", "gains_percent"}
    assert set(rec["tolerance"]) == {"box", "holds", "worst"}
    assert set(rec["design"]) == {"k3", "c3"} and set(rec["objectives"]) == set(front["objectives"])
    assert set(rec["constraints"]) == set(rec["tolerance"]["worst"]) == set(front["constraints"])
    assert set(rec["gains_percent"]) == set(front["baselines"])
    for w in decision["warnings"]:
        assert set(w) == {"kind", "design", "message", "evidence"} and w["kind"] in WARNING_KINDS
        assert w["message"].count(". ") == 0 and w["message"].endswith(".")  # one sentence
        assert w["evidence"] and all(isinstance(v, (int, float)) for v in w["evidence"].values())
    assert len(decision["rules"]) >= 4 and all(r.endswith(".") for r in decision["rules"])


def test_the_knee_is_recommended_rounded_to_what_can_be_specified(runs) -> None:
    _, front, decision, _ = runs["small"]
    rec = decision["recommended"]
    assert rec["name"] == "knee"
    knee = front["knee"]
    for v in ("k3", "c3"):  # 2 significant figures (3 with a leading 1), within 2.5 % of the knee
        x, r = knee[v], rec["design"][v]
        digits = 3 if f"{x:e}"[0] == "1" else 2
        assert r == significant(x, digits) and abs(r / x - 1) <= 0.025, (v, x, r)


def test_the_rounded_design_equals_mounttune_rms(runs, tmp_path: Path) -> None:
    """The rounded design re-evaluated exactly: equal to ``mounttune rms`` of that design to 1e-9."""
    _, _, decision, _ = runs["small"]
    rec = decision["recommended"]
    k3, c3 = rec["design"]["k3"], rec["design"]["c3"]
    p = mounttune("rms", "--car", "seed-low", "--motor", "suspended", "--k3", repr(k3), "--c3", repr(c3), "--json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    ref = json.loads(p.stdout)
    for o in ("contact_force", "body_accel"):
        assert rec["objectives"][o] == pytest.approx(ref[o], rel=1e-9)
    assert rec["constraints"]["rattle_space"] == pytest.approx(3.0 * ref["motor_rattle"], rel=1e-9)
    assert rec["constraints"]["mount_sag"] == pytest.approx(G * 20.0 / k3, rel=1e-9)  # m3 g / k3, m3 = 20 kg


def test_gains_by_hand_from_front_json(runs) -> None:
    _, front, decision, _ = runs["small"]
    rec = decision["recommended"]
    for b, entry in front["baselines"].items():
        for o in front["objectives"]:
            by_hand = 100.0 * (entry[o] - rec["objectives"][o]) / entry[o]
            assert rec["gains_percent"][b][o] == pytest.approx(by_hand, rel=1e-12)
    # the seed mount: the knee beats it on both objectives, the integral motor by more than 10 %
    assert all(g > 0 for g in rec["gains_percent"]["nominal"].values())
    assert all(g > 10 for g in rec["gains_percent"]["integral"].values())


def test_tolerance_box_of_the_rounded_design(runs) -> None:
    _, front, decision, _ = runs["small"]
    tol = decision["recommended"]["tolerance"]
    k3, c3 = (decision["recommended"]["design"][v] for v in ("k3", "c3"))
    assert tol["box"]["k3"] == {"relative": 0.15, "low": pytest.approx(0.85 * k3), "high": pytest.approx(1.15 * k3)}
    assert tol["box"]["c3"] == {"relative": 0.2, "low": pytest.approx(0.8 * c3), "high": pytest.approx(1.2 * c3)}
    # the sag m3 g/k3 is worst at the box's softest corner, exactly
    assert tol["worst"]["mount_sag"] == pytest.approx(G * 20.0 / (0.85 * k3), rel=1e-12)
    limits = {c: d["max"] for c, d in front["constraints"].items()}
    assert tol["holds"] == all(tol["worst"][c] <= limits[c] for c in limits)
    for c, v in decision["recommended"]["constraints"].items():
        assert v <= tol["worst"][c]  # the nominal design is a sample of its box


# ----- warnings: each fires where it applies and stays silent elsewhere -----------------------------------
def test_tolerance_violation_fires_for_the_best_contact_force_design(runs) -> None:
    _, front, decision, _ = runs["small"]
    w = [w for w in decision["warnings"] if w["kind"] == "tolerance_violation"]
    assert [x["design"] for x in w] == ["best contact_force"]
    ev = w[0]["evidence"]
    assert ev["mount_sag_limit"] == front["constraints"]["mount_sag"]["max"] and ev["mount_sag_worst"] > ev["mount_sag_limit"]
    # the evidence is the sag at the softest corner of its box: m3 g / (0.85 k3)
    best = min(front["front"], key=lambda r: r["contact_force"])
    assert ev["mount_sag_worst"] == pytest.approx(G * 20.0 / (0.85 * best["k3"]), rel=1e-12)
    assert "mount_sag" in w[0]["message"] and "mm" in w[0]["message"]


def test_tolerance_violation_silent_without_tolerance(runs) -> None:
    _, _, decision, _ = runs["exact"]
    assert "tolerance_violation" not in kinds(decision) and decision["recommended"]["tolerance"]["holds"]
    assert decision["recommended"]["tolerance"]["box"] == {}


def test_baseline_better_fires_where_a_baseline_beats_the_front(runs) -> None:
    _, front, decision, _ = runs["narrow"]
    best = {o: min(r[o] for r in front["front"]) for o in front["objectives"]}
    expected = {(b, o) for b, e in front["baselines"].items() for o in front["objectives"] if e[o] is not None and e[o] < best[o]}
    found = [w for w in decision["warnings"] if w["kind"] == "baseline_better"]
    assert ("soft damper", "contact_force") in expected
    assert {(w["design"], next(o for o in front["objectives"] if o in w["message"])) for w in found} == expected
    for w in found:
        o = next(o for o in front["objectives"] if o in w["message"])
        assert w["evidence"]["baseline"] == front["baselines"][w["design"]][o] and w["evidence"]["best_front"] == best[o]
        assert w["evidence"]["difference_percent"] == pytest.approx(100 * (best[o] / w["evidence"]["baseline"] - 1), rel=1e-12)


def test_baseline_better_silent_when_the_front_beats_every_baseline(runs) -> None:
    _, _, decision, _ = runs["small"]
    assert "baseline_better" not in kinds(decision)


def test_variable_bound_fires_on_a_bound_and_not_inside(runs) -> None:
    _, front, decision, _ = runs["narrow"]
    w = [w for w in decision["warnings"] if w["kind"] == "variable_bound"]
    assert len(w) == 1 and "c3" in w[0]["message"] and "lower bound" in w[0]["message"]
    assert w[0]["evidence"]["bound"] == 2000.0 and w[0]["evidence"]["value"] == pytest.approx(2000.0, rel=1e-6)
    assert front["knee"]["c3"] == pytest.approx(2000.0, rel=1e-6)
    _, _, inside, _ = runs["small"]
    assert "variable_bound" not in kinds(inside)


def test_transient_limit_fires_only_above_its_limit(runs) -> None:
    from mounttune.design.study import load_study
    from mounttune.design.vehicle_problem import problem_for
    from mounttune.review.results import load_results

    out, data, _, _ = runs["small"]
    res = load_results(out)
    study = load_study(out / "study.toml")
    problem = problem_for(study)
    over = TransientPeak("knee", "jump", "motor_rattle", 0.042, 0.015, "m")
    under = TransientPeak("knee", "jump", "motor_rattle", 0.010, 0.015, "m")
    fired = decide(study, problem, res.front, data, [over, under])
    w = [x for x in fired.warnings if x.kind == "transient_limit"]
    assert len(w) == 1 and w[0].evidence == {"peak": 0.042, "limit": 0.015} and "42.0 mm" in w[0].message
    silent = decide(study, problem, res.front, data, [under])
    assert not [x for x in silent.warnings if x.kind == "transient_limit"]
    # the decision computed in-process, with the recommended design's jump run, equals the one pareto wrote
    from mounttune.review.transients import decide_with_transients

    assert json.loads(json.dumps(decide_with_transients(study, problem, res.front, data))) == \
        json.loads((out / "decision.json").read_text())


def test_unlike_designs_fires_on_a_differing_fixed_parameter() -> None:
    w = unlike_designs({"integral": {"m3": 20.0, "k2": 22000.0}, "pareto knee": {"m3": 20.0, "k2": 22000.0}, "heavy": {"m3": 25.0}})
    assert len(w) == 1 and w[0].kind == "unlike_designs" and "m3" in w[0].message
    assert w[0].evidence == {"integral": 20.0, "pareto knee": 20.0, "heavy": 25.0}
    assert unlike_designs({"a": {"m3": 20.0}, "b": {"m3": 20.0}}) == []


# ----- the summary ------------------------------------------------------------------------------------
def test_pareto_prints_the_recommendation_and_warnings_first(runs) -> None:
    _, front, decision, stdout = runs["narrow"]
    lines = stdout.splitlines()
    rec = decision["recommended"]
    assert lines[0].startswith("Recommended: the knee, specified as k3 = ") and lines[0].endswith(".")
    assert f"k3 = {show(rec['design']['k3'], 'N/m')}" in lines[0] and f"c3 = {show(rec['design']['c3'], 'N·s/m')}" in lines[0]
    for b, by in rec["gains_percent"].items():
        assert f"contact_force {percent(by['contact_force'])}, body_accel {percent(by['body_accel'])} against {b}" in lines[0]
    c, m = worst_margin(rec["tolerance"]["worst"], {k: v["max"] for k, v in front["constraints"].items()}) or ("", 0.0)
    assert f"is {100 * m:.1f} % of the {c} limit" in lines[0]
    n = len(decision["warnings"])
    assert [line.removeprefix("WARNING ") for line in lines[1 : 1 + n]] == [f"{w['kind']} ({w['design']}): {w['message']}" for w in decision["warnings"]]
    assert lines[1 + n] == ""


# ----- numbers ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "x", "expected"), [
    ("k3", 33966.0, 34000.0), ("k3", 33671.0, 34000.0), ("k3", 19640.0, 19600.0), ("k3", 123456.0, 123000.0),
    ("c3", 533.67, 530.0), ("c3", 1234.0, 1230.0), ("c3_front", 987.0, 990.0), ("k3_rear", 23208.0, 23000.0),
    ("k2", 22222.0, 22200.0), ("m3", 20.04, 20.0), ("b3", 0.012345, 0.0123),
])
def test_specifiable(name: str, x: float, expected: float) -> None:
    assert specifiable(name, x) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize(("value", "unit", "text"), [
    (34000.0, "N/m", "34.0 kN/m"), (530.0, "N·s/m", "530 N·s/m"), (0.0146, "m", "14.6 mm"), (1.0734, "m/s²", "1.07 m/s²"),
    (662.53, "N", "663 N"), (0.1778, "–", "0.178"), (1.2e-9, "", "1.20e-09"), (math.nan, "N", "n/a"),
])
def test_show(value: float, unit: str, text: str) -> None:
    assert show(value, unit) == text


def test_gains_and_margin_helpers() -> None:
    g = gains_percent({"a": 90.0, "b": 2.0}, {"x": {"a": 100.0, "b": None}, "y": {"a": 0.0, "b": 1.0}})
    assert g["x"]["a"] == pytest.approx(10.0) and math.isnan(g["x"]["b"]) and math.isnan(g["y"]["a"]) and g["y"]["b"] == -100.0
    assert worst_margin({"s": 0.009, "r": 0.0146, "n": None}, {"s": 0.01, "r": 0.015, "n": 1.0}) == ("r", pytest.approx(0.0266666, rel=1e-5))
    assert worst_margin({}, {"s": 1.0}) is None


def test_decision_as_dict_is_plain() -> None:
    w = DecisionWarning("variable_bound", "knee", "It sits on a bound.", {"value": 1.0})
    d = Decision(None, (w,), ("A rule.",)).as_dict()
    assert d == {"recommended": None, "warnings": [{"kind": "variable_bound", "design": "knee", "message": "It sits on a bound.",
                                                    "evidence": {"value": 1.0}}], "rules": ["A rule."]}
    assert np.isfinite(list(d["warnings"][0]["evidence"].values())).all()


# ----- the report's first section, in the browser -------------------------------------------------------
@pytest.fixture(scope="module")
def reported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any], dict[str, Any]]:
    d = tmp_path_factory.mktemp("decision-report")
    (d / "narrow.toml").write_text(NARROW)
    out = d / "out"
    p = mounttune("pareto", "narrow.toml", "--out", str(out), "--no-plot", cwd=d)
    assert p.returncode == 0, p.stderr
    return out, json.loads((out / "front.json").read_text()), json.loads((out / "decision.json").read_text())


def test_summary_block_is_the_first_section_and_equals_decision_json(reported, chromium: str) -> None:
    from playwright.sync_api import sync_playwright

    out, front, decision = reported
    rec = decision["recommended"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto((out / "report.html").resolve().as_uri(), wait_until="load")
            order = page.evaluate("() => [...document.querySelectorAll('section, nav')].map(e => e.tagName + '#' + e.id)")
            top = page.evaluate("() => document.getElementById('summary').getBoundingClientRect().top")
            cells = page.eval_on_selector_all(
                "#summary td[data-value]",
                "els => els.map(e => [Object.keys(e.dataset).find(k => k !== 'value'), "
                "e.dataset[Object.keys(e.dataset).find(k => k !== 'value')], e.dataset.value, e.textContent.trim()])",
            )
            headers = page.eval_on_selector_all("#summary thead th", "els => els.map(e => e.textContent.trim())")
            wide = page.evaluate("() => [...document.querySelectorAll('#summary table')].map(t => t.getBoundingClientRect().right)")
            sentence = page.inner_text("#recommendation")
            warnings = page.eval_on_selector_all("#decision-warnings li", "els => els.map(e => [e.dataset.kind, e.dataset.design, e.innerText])")
            titled = page.eval_on_selector_all("#summary [title]", "els => els.length")
        finally:
            browser.close()
    assert order[0] == "SECTION#summary" and order[1] == "NAV#", order[:3]  # first section, before the contents
    assert top < 900 and max(wide) <= 1400  # on the first screen, no table wider than the page
    assert {"k3 (kN/m)", "c3 (N·s/m)", "contact_force (N)", "body_accel (m/s²)"} <= set(headers)
    assert any(h.startswith("worst margin, tolerance box") for h in headers)
    by = {(kind, key): (float(value) if value else math.nan, text) for kind, key, value, text in cells}
    # every number equals decision.json's, shown to 3 significant figures (k3 in kN/m), percentages to one decimal
    for v, factor in (("k3", 1e-3), ("c3", 1.0)):
        value, text = by[("var", v)]
        assert value == rec["design"][v] and float(text) == pytest.approx(significant(value * factor, 3), rel=1e-12)
    for o, x in rec["objectives"].items():
        value, text = by[("objective", o)]
        assert value == x and float(text) == pytest.approx(significant(x, 3), rel=1e-12)
    for b, gains in rec["gains_percent"].items():
        for o, g in gains.items():
            value, text = by[("gain", f"{b}/{o}")]
            assert value == g and text == f"{g:+.1f}"
    limits = {c: d["max"] for c, d in front["constraints"].items()}
    c, m = worst_margin(rec["tolerance"]["worst"], limits) or ("", math.nan)
    value, text = by[("margin", c)]
    assert value == pytest.approx(100 * m, rel=1e-15) and text.startswith(f"{100 * m:+.1f} ({c}")
    assert len(cells) == 2 + len(rec["objectives"]) + sum(len(g) for g in rec["gains_percent"].values()) + 1
    # the sentence and the warnings are written in the page (not in hover titles), as decision.json has them
    assert sentence.startswith("Recommended: the knee") and f"{show(rec['design']['k3'], 'N/m')}" in sentence
    assert [(k, d) for k, d, _ in warnings] == [(w["kind"], w["design"]) for w in decision["warnings"]]
    assert all(w["message"] in text for (_, _, text), w in zip(warnings, decision["warnings"])) and titled == 0
    assert {"baseline_better", "variable_bound", "tolerance_violation"} <= {k for k, _, _ in warnings}


# ----- the comparison's decision (review/compare.py) ---------------------------------------------------
def test_compare_decision_warns_of_unlike_masses_and_stays_silent_for_like_designs(tmp_path: Path) -> None:
    """studies/compare.toml carries a 30 kg motor in the integral and detached designs (seed Table I:
    m1 = 60 kg = wheel + motor; m2 = 360 kg = body + motor) and a 20 kg one on the mounts (§IV.B):
    unlike_designs fires on the motor mass; two mounts on the same car do not differ in anything fixed."""
    from mounttune.review.compare import compare_decision, load_designs, parse_designs, review_comparison

    d = compare_decision(review_comparison(load_designs(ROOT / "studies" / "compare.toml")))
    assert d["recommended"] is None and d["rules"][0].startswith("A comparison recommends no design")
    unlike = [w for w in d["warnings"] if w["kind"] == "unlike_designs"]
    motor = [w for w in unlike if "m_motor" in w["message"]]
    assert len(motor) == 1 and motor[0]["evidence"]["integral"] == 30.0 and motor[0]["evidence"]["seed §IV mount"] == 20.0
    like = parse_designs({"baselines": ["a"], "designs": [
        {"name": "a", "motor": "suspended", "k3": 32000.0, "c3": 1000.0},
        {"name": "b", "motor": "suspended", "k3": 20000.0, "c3": 500.0}]})
    assert [w for w in compare_decision(review_comparison(like))["warnings"] if w["kind"] == "unlike_designs"] == []


def test_compare_writes_decision_json_and_opens_with_the_decision(tmp_path: Path) -> None:
    p = subprocess.run([str(EXE), "compare", str(ROOT / "studies" / "compare.toml"), "--out", str(tmp_path / "c")],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    decision = json.loads((tmp_path / "c" / "decision.json").read_text())
    lines = p.stdout.splitlines()
    assert [line.removeprefix("WARNING ") for line in lines[: len(decision["warnings"])]] == \
        [f"{w['kind']} ({w['design']}): {w['message']}" for w in decision["warnings"]]
    html = (tmp_path / "c" / "compare.html").read_text()
    assert html.index('<section id="summary">') < html.index("<nav>")


# ----- the report's cells (report/html.py on review/numbers.py), expectations written by hand ---------
@pytest.mark.parametrize("p, text", [(9.3512e-09, "< 1e-06"), (1e-6, "1.00e-06"), (0.0123456, "0.0123"), (float("nan"), "n/a")])
def test_probability_cells(p: float, text: str) -> None:
    from mounttune.review.numbers import probability

    assert probability(p) == text


def test_a_simulated_value_carries_the_digits_its_error_earns() -> None:
    """±1σ to 2 significant figures and the value to the same decimal place: 658.2634 ± 0.9137 →
    658.26 ± 0.91; ± 12.3 → 658 ± 12; an exact value (error ≤ 1e-9 of it) keeps 3 figures."""
    from mounttune.report.html import _with_error

    cell = _with_error(658.2634, 0.9137, "N")
    assert (cell["value"]["text"], cell["error"]["text"], cell["exact"]) == ("658.26", "0.91", False)
    cell = _with_error(658.2634, 12.3, "N")
    assert (cell["value"]["text"], cell["error"]["text"]) == ("658", "12")
    cell = _with_error(0.0112, 0.00031, "m")  # shown in mm: 11.20 ± 0.31
    assert (cell["value"]["text"], cell["error"]["text"]) == ("11.20", "0.31")
    assert _with_error(658.2634, 0.0, "N")["exact"] and _with_error(658.2634, 0.0, "N")["value"]["text"] == "658"


def test_a_range_gets_the_digits_that_tell_its_ends_apart() -> None:
    """7.64812 / 7.64807 / 7.64815 read '7.65' three times at 3 figures; 6 figures tell them apart."""
    from mounttune.report.html import _spread

    cells = _spread(7.64812, 7.64807, 7.64815, "")
    assert [cells[k]["text"] for k in ("nominal", "best", "worst")] == ["7.64812", "7.64807", "7.64815"]
    cells = _spread(662.66, 650.1, 690.4, "N")
    assert [cells[k]["text"] for k in ("nominal", "best", "worst")] == ["663", "650", "690"]
