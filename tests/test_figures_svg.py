"""The report's hand-written SVG figures (report/svg.py, report/figures_svg.py), marching squares
(report/contours.py), the design-space grid (review/design_space.py) and the mount-only front
(review/overlay.py).

References are independent of the code: expected label strings are typed here, a circle's radius
and a plane's equation check the contours, the design-space values are re-evaluated design by
design, the mount-only front is re-run from a study file written here with only k3 and c3.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pytest

from mounttune import parse_study
from mounttune.design.problem import QuarterCarProblem
from mounttune.optimizers import optimize
from mounttune.optimizers.front import Front
from mounttune.report.contours import contour_lines
from mounttune.report.figures_svg import (
    axis_label,
    design_space_figure,
    pairs_figure,
    pareto_figure,
    response_figure,
    trace_figure,
)
from mounttune.report.svg import Canvas, LegendEntry
from mounttune.review.design_space import design_space
from mounttune.review.overlay import overlay_front

SVG = "{http://www.w3.org/2000/svg}"
STUDY: dict[str, Any] = {
    "objectives": ["contact_force", "body_accel"],
    "car": {"preset": "seed-low", "motor": "suspended"},
    "variables": {"k3": {"low": 5e3, "high": 5e5}, "c3": {"low": 10.0, "high": 1e4}},
    "constraints": {
        "rattle_space": {"metric": "motor_rattle", "sigma": 3.0, "max": 0.015},
        "mount_sag": {"metric": "mount_sag", "max": 0.010},
    },
    "optimizer": {"method": "grid", "grid": {"points": 40}},
}
# the labels a reader sees (typed here from units.py's titles, not computed by the code under test)
LABELS = {"contact_force": "RMS contact-force fluctuation, tyre spring (N)", "body_accel": "RMS body acceleration (m/s²)"}


@pytest.fixture(scope="module")
def problem() -> QuarterCarProblem:
    return QuarterCarProblem(parse_study(STUDY))


@pytest.fixture(scope="module")
def front(problem: QuarterCarProblem) -> Front:
    return optimize(problem, "grid", {"points": 40}, seed=0)


def _chosen(front: Front) -> dict[str, int]:
    return {"best contact_force": int(np.argmin(front.F[:, 0])), "best body_accel": int(np.argmin(front.F[:, 1]))}


BASELINES = {"integral": [800.0, 1.23], "nominal & <co>": [679.0, 1.076]}


def _root(svg: str) -> ET.Element:
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG}svg"
    return root


def _texts(root: ET.Element) -> list[str]:
    return ["".join(t.itertext()) for t in root.iter(f"{SVG}text")]


def _check_accessible(svg: str) -> ET.Element:
    root = _root(svg)
    assert root.get("role") == "img" and root.get("aria-label")
    title = root.find(f"{SVG}title")
    assert title is not None and title.text and title.text == root.get("aria-label")
    assert re.fullmatch(r"0 0 [\d.]+ [\d.]+", root.get("viewBox", ""))
    sizes = [float(e.get("font-size")) for e in root.iter() if e.get("font-size") is not None]
    assert sizes and min(sizes) >= 11.0
    return root


@pytest.fixture(scope="module")
def pareto(front: Front) -> tuple[str, dict[str, Any]]:
    chosen = _chosen(front)
    bands = {k: ((front.F[r] * 0.99).tolist(), (front.F[r] * 1.01).tolist()) for k, r in chosen.items()}
    return pareto_figure(front, LABELS, BASELINES, chosen, bands, [800.0, 1.23])


def test_pareto_figure_is_accessible_svg_with_named_axes(pareto) -> None:
    svg, _ = pareto
    root = _check_accessible(svg)
    texts = _texts(root)
    assert LABELS["contact_force"] in texts and LABELS["body_accel"] in texts
    # no code names on the axes
    assert "RMS contact_force (N)" not in svg


def test_axis_label_is_the_named_quantity_with_its_unit() -> None:
    assert axis_label("contact_force") == LABELS["contact_force"]
    assert axis_label("body_accel") == LABELS["body_accel"]
    assert axis_label("dynamic_load_ratio", "") == "Dynamic load ratio"  # dimensionless: no unit
    assert axis_label("no_such_metric") == "no_such_metric"


def test_pareto_data_equals_inputs(front: Front, pareto) -> None:
    _, data = pareto
    assert data["front"] == front.F.tolist()
    assert data["chosen"] == {k: front.F[r].tolist() for k, r in _chosen(front).items()}
    assert data["baselines"] == BASELINES
    assert data["reference_point"] == [800.0, 1.23]
    assert data["candidates"]["dominated"]["total"] == front.dominated_candidates().size
    assert data["candidates"]["infeasible"]["total"] == front.infeasible_candidates().size
    # the zoomed axes contain the whole front
    (x0, x1), (y0, y1) = data["zoom"]["x"], data["zoom"]["y"]
    assert x0 < front.F[:, 0].min() and front.F[:, 0].max() < x1 and y0 < front.F[:, 1].min() and front.F[:, 1].max() < y1


def test_pareto_names_every_chosen_design_and_baseline_in_the_figure(front: Front, pareto) -> None:
    svg, data = pareto
    root = _root(svg)
    texts = _texts(root)
    for name in _chosen(front):
        assert name in texts  # a callout beside the star, not only a legend entry
    for name in BASELINES:
        assert name in texts or f"{name} (off scale)" in texts
        assert f"baseline: {name}" in texts  # and its legend entry
    assert set(data["callouts"]) == set(_chosen(front)) | set(BASELINES)
    assert "nominal &amp; &lt;co&gt;" in svg  # text escaped


def test_pareto_legend_is_outside_the_data_area(pareto) -> None:
    svg, _ = pareto
    root = _root(svg)
    clip = root.find(f".//{SVG}clipPath/{SVG}rect")
    assert clip is not None
    right = float(clip.get("x")) + float(clip.get("width"))
    legend = [t for t in root.iter(f"{SVG}text") if re.match(r"baseline: |Pareto front \(\d+ designs\)", "".join(t.itertext()))]
    assert len(legend) == len(BASELINES) + 1
    assert all(float(t.get("x")) > right for t in legend)


def test_pareto_error_bars_visible_or_said_to_be_smaller_than_the_markers(front: Front) -> None:
    S = front.F[:: max(1, len(front) // 5)]
    for rel, visible in ((1e-7, False), (0.05, True)):
        svg, data = pareto_figure(front, LABELS, {}, {}, {}, None, semi_active=(S.tolist(), (S * rel).tolist(), "test"))
        note = "bars smaller than the markers" in svg
        assert note is not visible
        assert (data["semi_active"]["bars_visible"] == len(S)) is visible
        assert "semi-active (simulated" in svg


def test_pareto_figure_is_deterministic(front: Front, pareto) -> None:
    chosen = _chosen(front)
    bands = {k: ((front.F[r] * 0.99).tolist(), (front.F[r] * 1.01).tolist()) for k, r in chosen.items()}
    assert pareto_figure(front, LABELS, BASELINES, chosen, bands, [800.0, 1.23])[0] == pareto[0]


def test_other_figures_parse_and_keep_their_data(front: Front) -> None:
    three = Front.from_candidates(front.variables, ("contact_force", "body_accel", "motor_rattle"), front.constraints,
                                  front.limits, front.candidates.__class__(front.candidates.X, np.column_stack(
                                      [front.candidates.F, front.candidates.C[:, 0]]), front.candidates.C), front.provenance)
    svg, data = pairs_figure(three, {**LABELS, "motor_rattle": "RMS motor rattle (m)"})
    _check_accessible(svg)
    assert [p["objectives"] for p in data["pairs"]] == [["contact_force", "body_accel"], ["contact_force", "motor_rattle"],
                                                       ["body_accel", "motor_rattle"]]
    assert data["pairs"][0]["points"] == three.F[:, [0, 1]].tolist()

    f = np.geomspace(0.5, 30.0, 50)
    curves = [{"label": "knee", "kind": "chosen", "amplitude": {"body_accel": np.sin(f) ** 2 + 1}, "band": {"body_accel": (np.ones(50), np.full(50, 3.0))}},
              {"label": "integral", "kind": "baseline", "amplitude": {"body_accel": np.cos(f) ** 2}}]
    svg, data = response_figure(f, ["body_accel"], {"body_accel": "Amplitude of body acceleration (m/s²)"}, curves)
    root = _check_accessible(svg)
    assert "road frequency (Hz)" in _texts(root) and "10" in _texts(root)  # a log axis: decades labelled
    assert data["curves"]["knee"]["amplitude"]["body_accel"] == (np.sin(f) ** 2 + 1).tolist()
    assert data["curves"]["knee"]["band_max"]["body_accel"] == 3.0

    t = np.linspace(0.0, 10.0, 10001)
    road = np.vstack([np.where(t > 6, 0.1, 0.0)] * 4)
    traces = [{"label": "knee", "kind": "chosen", "trace": {"cg_accel": np.sin(t)}}]
    svg, data = trace_figure("fig-jump", "jump", t, (5.5, 8.5), ["cg_accel"], {"cg_accel": "Body acceleration (m/s²)"}, traces, road)
    _check_accessible(svg)
    assert 'id="fig-jump-title"' in svg
    inside = (t >= 5.5) & (t <= 8.5)
    assert data["peak_in_window"]["knee"]["cg_accel"] == float(np.max(np.abs(np.sin(t[inside]))))
    assert data["plotted_every_samples"] == 4  # 3001 samples in the window, at most 800 drawn


def test_canvas_escapes_text_and_titles() -> None:
    c = Canvas(300, 200, "x", 'a <b> & "c"')
    ax = c.axes(40, 10, 200, 150, (0.0, 1.0), (0.0, 1.0), xlabel="x < 1 & y")
    ax.callout(100.0, 80.0, "<knee>")
    c.legend([LegendEntry("m & n", marker="square")], 150, 10, 150)
    root = _check_accessible(c.svg())
    assert root.get("aria-label") == 'a <b> & "c"'
    assert {"x < 1 & y", "<knee>", "m & n"} <= set(_texts(root))


# ----- marching squares ---------------------------------------------------------------------------
@pytest.mark.parametrize("r", [0.7, 1.3])
def test_marching_squares_circle(r: float) -> None:
    """f = x² + y² = r²: every contour point at distance r (to the linear interpolation's error on a
    grid of step h: at most h²/(8r)·2 here), one closed curve."""
    h = 0.05
    t = np.arange(-2.0, 2.0 + h / 2, h)
    lines = contour_lines(t, t, np.add.outer(t**2, t**2), r * r)
    assert len(lines) == 1
    P = lines[0]
    assert np.array_equal(P[0], P[-1]) and len(P) > 40
    assert np.max(np.abs(np.hypot(P[:, 0], P[:, 1]) - r)) < h * h / (4 * r)
    # the curve goes once around the origin: its winding angle is 2π
    ang = np.unwrap(np.arctan2(P[:, 1], P[:, 0]))
    assert abs(abs(ang[-1] - ang[0]) - 2 * np.pi) < 1e-9


def test_marching_squares_plane_is_exact_and_uneven_grids_work() -> None:
    x = np.array([0.0, 0.3, 1.0, 1.7, 3.0])
    y = np.array([-1.0, 0.0, 0.5, 2.0])
    Z = 2.0 * x[None, :] - y[:, None]  # Z[j, i] = 2 x_i − y_j
    lines = contour_lines(x, y, Z, 1.0)
    assert len(lines) == 1
    P = lines[0]
    np.testing.assert_allclose(2.0 * P[:, 0] - P[:, 1], 1.0, atol=1e-12)
    assert {tuple(P[0]), tuple(P[-1])} == {(0.0, -1.0), (1.5, 2.0)}  # from the bottom edge to the top edge


def test_marching_squares_skips_non_finite_cells_and_empty_levels() -> None:
    t = np.linspace(-1.0, 1.0, 11)
    Z = np.add.outer(t * 0, t)  # Z = x
    Z[5, 5] = np.nan
    lines = contour_lines(t, t, Z, 0.05)
    assert sum(len(p) for p in lines) < 11  # the line through x = 0.05 is cut where a corner is NaN
    assert len(lines) == 2
    assert contour_lines(t, t, Z, 5.0) == []


def test_marching_squares_saddle_gives_two_branches() -> None:
    t = np.linspace(-1.0, 1.0, 21)
    Z = np.subtract.outer(t**2, t**2)  # y² − x²: hyperbola branches above and below for a positive level
    lines = contour_lines(t, t, Z, 0.25)
    assert len(lines) == 2
    for P in lines:
        np.testing.assert_allclose(P[:, 1] ** 2 - P[:, 0] ** 2, 0.25, atol=0.01)
        assert np.all(np.sign(P[:, 1]) == np.sign(P[0, 1]))


# ----- the design space -------------------------------------------------------------------------
def test_design_space_grid_holds_the_bounds_and_the_problems_values(problem: QuarterCarProblem) -> None:
    before = problem.evaluations
    space = design_space(problem, n=12)
    assert problem.evaluations - before == 144  # one batched evaluation of the grid
    assert space.variables == ("k3", "c3") and space.log == (True, True)
    assert space.axes[0][0] == 5e3 and space.axes[0][-1] == 5e5 and space.axes[1][0] == 10.0 and space.axes[1][-1] == 1e4
    np.testing.assert_allclose(np.diff(np.log(space.axes[0])), np.log(100.0) / 11, rtol=1e-12)  # geometric
    assert space.F.shape == (12, 12, 2) and space.C.shape == (12, 12, 2)
    fresh = QuarterCarProblem(parse_study(STUDY))
    for j, i in ((0, 0), (3, 7), (11, 11), (11, 0)):
        ev = fresh.evaluate(np.array([[space.axes[0][i], space.axes[1][j]]]))
        np.testing.assert_allclose(space.F[j, i], ev.F[0], rtol=1e-12)
        np.testing.assert_allclose(space.C[j, i], ev.C[0], rtol=1e-12)
    # mount sag m3·g/k3 ≤ 10 mm holds where k3 ≥ 20 kg · 9.81 m/s² / 0.010 m ≈ 19.6 kN/m (seed-low: m3 = 20 kg; no
    # grid value of k3 lies within 10 % of it, so g's last digits do not matter)
    sag_ok = space.C[:, :, 1] <= space.limits[1]
    assert np.all(np.abs(space.axes[0] / 19620.0 - 1) > 0.1)
    np.testing.assert_array_equal(sag_ok, np.broadcast_to(space.axes[0] >= 19620.0, sag_ok.shape))


def test_design_space_of_three_variables_maps_the_two_most_influential() -> None:
    study = parse_study({**STUDY, "variables": {**STUDY["variables"], "m3": {"low": 19.0, "high": 21.0, "scale": "linear"}}})
    problem = QuarterCarProblem(study)
    with pytest.raises(ValueError, match="at"):
        design_space(problem, n=5)
    at = [32000.0, 1000.0, 20.5]
    space = design_space(problem, n=8, at=at)
    # m3 moves the objectives by about 10 %, k3 and c3 by tens of percent over their bounds
    assert space.variables == ("k3", "c3") and space.fixed == {"m3": 20.5}
    assert space.influence["m3"] < min(space.influence["k3"], space.influence["c3"])
    assert np.all(space.X[:, 2] == 20.5)
    space = design_space(problem, variables=["k3", "m3"], n=8, at=at)
    assert space.log == (True, False) and space.fixed == {"c3": 1000.0}
    np.testing.assert_allclose(space.axes[1], np.linspace(19.0, 21.0, 8), rtol=1e-15)


def test_design_space_figure(problem: QuarterCarProblem, front: Front) -> None:
    space = design_space(problem, n=30)
    chosen = _chosen(front)
    svg, data = design_space_figure(space, front, chosen, {"k3": 0.15, "c3": 0.2}, LABELS, {"rattle_space": "3σ rattle", "mount_sag": "sag"},
                                    {"nominal": {"k3": 32000.0, "c3": 1000.0}, "integral": {"k3": None, "c3": None}})
    root = _check_accessible(svg)
    texts = _texts(root)
    assert "k3, motor mount stiffness (kN/m)" in texts and "c3, motor mount damping (N·s/m)" in texts
    assert LABELS["contact_force"] in texts and LABELS["body_accel"] in texts
    for name in chosen:
        assert texts.count(name) == 2  # named in both panels
    assert texts.count("nominal") == 2 and "integral" not in texts and "baseline: integral" not in texts
    assert data["front"] == front.X.tolist()
    assert data["chosen"] == {k: front.X[r].tolist() for k, r in chosen.items()}
    for k, r in chosen.items():
        np.testing.assert_allclose(data["boxes"][k]["low"], front.X[r] * [0.85, 0.8], rtol=1e-15)
        np.testing.assert_allclose(data["boxes"][k]["high"], front.X[r] * [1.15, 1.2], rtol=1e-15)
    # both constraints have a boundary on this map, and some of it is infeasible
    assert all(c["boundary_points"] > 0 for c in data["constraints"].values())
    assert 0.0 < data["feasible_fraction"] < 1.0
    assert all(len(v) >= 3 for v in data["levels"].values())


# ----- the mount-only front of a co-design study ------------------------------------------------
def test_overlay_front_is_the_mount_only_study() -> None:
    co = parse_study({**STUDY, "variables": {**STUDY["variables"], "k2": {"low": 15000.0, "high": 40000.0}}})
    got = overlay_front(co, points=25)
    assert got.variables == ("k3", "c3")
    by_hand = optimize(QuarterCarProblem(parse_study(STUDY)), "grid", {"points": 25}, seed=0)
    np.testing.assert_array_equal(got.F, by_hand.F)
    np.testing.assert_array_equal(got.X, by_hand.X)
    with pytest.raises(ValueError):
        overlay_front(parse_study(STUDY))  # nothing but the mount free: nothing to compare with
