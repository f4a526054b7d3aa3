"""The HTML design report: ``mounttune pareto`` writes it, ``mounttune report`` rebuilds it.

References independent of the report code: front.json (written before the report), ``mounttune rms``
through the installed command, a hand-assembled 3-DOF quarter car solved with numpy, hashlib,
and headless Chromium for what a reader sees.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mounttune import __version__
from mounttune.design.study import load_study, parse_study
from mounttune.errors import InputError

EXE = Path(sys.executable).parent / "mounttune"
STUDY = """\
name = "small"
description = "grid of 40 x 40 over k3, c3 for the report tests"
seed = 1
objectives = ["contact_force", "body_accel"]
reference_point = "integral"

[car]
preset = "seed-low"
motor = "suspended"

[road]
class = "C"
speed = 20.0

[constraints.rattle_space]
metric = "motor_rattle"
sigma = 3.0
max = 0.015

[constraints.mount_sag]
metric = "mount_sag"
max = 0.010

[variables.k3]
low = 5.0e3
high = 5.0e5

[variables.c3]
low = 10.0
high = 1.0e4

[optimizer]
method = "grid"

[optimizer.grid]
points = 40

[baselines]
include = ["integral", "detached", "nominal"]
"""


def mounttune(*args: str, cwd: Path | None = None, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    cmd = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "mounttune.cli"]
    return subprocess.run(cmd + list(args), capture_output=True, text=True, cwd=cwd, timeout=300, env=env)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, subprocess.CompletedProcess[str]]:
    d = tmp_path_factory.mktemp("report")
    study = d / "small.toml"
    study.write_text(STUDY)
    out = d / "out"
    p = mounttune("pareto", str(study), "--out", str(out), cwd=d)
    assert p.returncode == 0, p.stderr
    return out, json.loads((out / "front.json").read_text()), p


@pytest.fixture(scope="module")
def html(results: tuple[Path, dict, subprocess.CompletedProcess[str]]) -> str:
    return (results[0] / "report.html").read_text(encoding="utf-8")


def figure_data(text: str) -> dict:
    m = re.search(r'<script type="application/json" id="figure-data">(.*?)</script>', text, re.S)
    assert m, "no figure-data block"
    return json.loads(m.group(1))


def table_rows(text: str, table: str) -> dict[str, str]:
    body = re.search(rf'<table id="{table}">(.*?)</table>', text, re.S)
    assert body, table
    return dict(re.findall(r'<tr[^>]*data-design="([^"]+)"[^>]*>(.*?)</tr>', body.group(1), re.S))


def cells(row: str, attr: str) -> dict[str, tuple[float, str]]:
    """{name: (data-value, shown text)} of the cells carrying ``data-<attr>``."""
    found = re.findall(rf'data-{attr}="([^"]+)" data-value="([^"]*)">([^<]*)<', row)
    return {k: (float(v) if v else math.nan, t) for k, v, t in found}


def expected_chosen(front: dict) -> set[int]:
    F = np.array([[r[o] for o in front["objectives"]] for r in front["front"]])
    return {front["knee"]["index"]} | {int(np.argmin(F[:, j])) for j in range(F.shape[1])}


# ----- what pareto writes --------------------------------------------------------------------------
def test_pareto_prints_the_report_path_last(results) -> None:
    out, _, p = results
    assert p.stdout.strip().splitlines()[-1] == f"report: {out / 'report.html'}"
    assert (out / "report.html").stat().st_size > 0


def test_front_json_records_version_format_and_study_hash(results) -> None:
    out, front, _ = results
    assert front["mounttune_version"] == __version__
    assert front["format"] == "mounttune-results/1"
    assert (out / "study.toml").read_text() == STUDY
    assert front["study_sha256"] == hashlib.sha256(STUDY.encode()).hexdigest()
    # the existing fields stay
    assert {"front", "knee", "baselines", "hypervolume", "reference_point", "provenance", "candidates"} <= set(front)


def test_report_shows_study_version_and_hash(results, html) -> None:
    _, front, _ = results
    assert f'<code id="study-sha256">{front["study_sha256"]}</code>' in html
    assert f"mounttune {__version__}" in html
    for word in ("seed-low", "rattle_space", "mount_sag", "grid", "ISO 2631-1"):
        assert word in html


def test_report_is_self_contained(html) -> None:
    # no URL the browser would fetch: only in-page anchors and data: URIs
    urls = re.findall(r'(?:href|src)="([^"#][^"]*)"', html)
    assert urls and all(u.startswith("data:") for u in urls), {u[:40] for u in urls if not u.startswith("data:")}
    assert "<link" not in html and "@import" not in html and "url(http" not in html


# ----- the numbers ----------------------------------------------------------------------------------
def three_figures(x: float, factor: float = 1.0) -> str:
    """The report's display rule written out here: x·factor (factor 1e3 for m → mm, 1e-3 for N/m →
    kN/m) to 3 significant figures in fixed point (the values tested lie between 1e-3 and 1e6)."""
    v = x * factor
    e = math.floor(math.log10(abs(v)))
    return f"{round(v, 2 - e):.{max(0, 2 - e)}f}"



def test_designs_table_equals_front_json(results, html) -> None:
    _, front, _ = results
    rows = table_rows(html, "designs-table")
    chosen = expected_chosen(front)
    assert len(rows) == len(chosen) + len(front["baselines"])
    knee = front["knee"]
    knee_row = next(r for name, r in rows.items() if "knee" in name)
    for name, source in [(None, knee)] + [(b, v) for b, v in front["baselines"].items()]:
        row = knee_row if name is None else rows[name]
        got = cells(row, "metric")
        for o in front["objectives"]:
            value, text = got[o]
            assert value == source[o]  # the same float, not a recomputation
            assert text == three_figures(source[o])  # N and m/s²: shown in their SI unit
        cons = cells(row, "constraint")
        for c, v in source["constraints"].items():
            if v is None:
                assert math.isnan(cons[c][0]) and cons[c][1] == "n/a"
            else:
                assert cons[c][0] == v


def test_knee_numbers_equal_mounttune_rms(results, html) -> None:
    """The knee's objectives as ``mounttune rms`` computes them for the same k3, c3 (exact H2)."""
    _, front, _ = results
    knee = front["knee"]
    p = mounttune("rms", "--motor", "suspended", "--k3", repr(knee["k3"]), "--c3", repr(knee["c3"]),
                  "--road-class", "C", "--speed", "20", "--json", "--detail")
    assert p.returncode == 0, p.stderr
    ref = json.loads(p.stdout)
    row = next(r for name, r in table_rows(html, "designs-table").items() if "knee" in name)
    got = cells(row, "metric")
    for o in ("contact_force", "body_accel"):
        assert got[o][0] == pytest.approx(ref["rms"][o], rel=1e-9)
    # lift-off probability: Φ(−F_static/σ) with F_static = (m1 + m2 + m3)·g, written out here
    params = front["params"]
    static = (params["m1"] + params["m2"] + params["m3"]) * 9.80665
    expected = 0.5 * math.erfc(static / (ref["rms"]["contact_force"] * math.sqrt(2.0)))
    q = cells(row, "quantity")
    assert q["lift_off"][0] == pytest.approx(expected, rel=1e-6)
    assert q["aw"][0] == pytest.approx(ref["rms"]["body_accel_wk"], rel=1e-9)
    assert f"<td>{ref['comfort']}</td>" in row


def _frf_by_hand(p: dict, k3: float, c3: float, f: np.ndarray, amp: float = 0.005) -> dict[str, np.ndarray]:
    """Steady-state amplitudes of the suspended 3-DOF quarter car, its equations written out here."""
    m1, m2, m3, k1, c1, k2, c2 = (p[k] for k in ("m1", "m2", "m3", "k1", "c1", "k2", "c2"))
    out = {"body_accel": [], "contact_force": [], "suspension_travel": [], "motor_rattle": []}
    for w in 2 * np.pi * f:
        M = np.diag([m1, m2, m3])
        K = np.array([[k1 + k2 + k3, -k2, -k3], [-k2, k2, 0.0], [-k3, 0.0, k3]])
        C = np.array([[c1 + c2 + c3, -c2, -c3], [-c2, c2, 0.0], [-c3, 0.0, c3]])
        x = np.linalg.solve(-w**2 * M + 1j * w * C + K, np.array([k1 + 1j * w * c1, 0.0, 0.0]) * amp)
        out["body_accel"].append(abs(w**2 * x[1]))
        out["contact_force"].append(abs(k1 * (x[0] - amp)))
        out["suspension_travel"].append(abs(x[1] - x[0]))
        out["motor_rattle"].append(abs(x[2] - x[0]))
    return {k: np.array(v) for k, v in out.items()}


def test_frequency_response_figure_plots_the_model(results, html) -> None:
    _, front, _ = results
    data = figure_data(html)["fig-frf"]
    f = np.array(data["freqs_hz"])
    knee_label = next(k for k in data["curves"] if "knee" in k)
    knee = front["knee"]
    ref = _frf_by_hand(front["params"], knee["k3"], knee["c3"], f)
    for out, expected in ref.items():
        got = np.array(data["curves"][knee_label]["amplitude"][out])
        np.testing.assert_allclose(got, expected, rtol=1e-8)
        # the tolerance band encloses the nominal curve
        assert data["curves"][knee_label]["band_max"][out] >= got.max()
    nominal = _frf_by_hand(front["params"], 32000.0, 1000.0, f)
    np.testing.assert_allclose(data["curves"]["nominal"]["amplitude"]["body_accel"], nominal["body_accel"], rtol=1e-8)


def test_pareto_figure_plots_front_json(results, html) -> None:
    _, front, _ = results
    data = figure_data(html)["fig-pareto"]
    objs = front["objectives"]
    assert data["front"] == [[r[o] for o in objs] for r in front["front"]]
    assert data["baselines"] == {k: [b[o] for o in objs] for k, b in front["baselines"].items()}
    assert data["reference_point"] == front["reference_point"]
    knee = next(v for k, v in data["chosen"].items() if "knee" in k)
    assert knee == [front["knee"][o] for o in objs]
    cand = front["candidates"]
    assert data["candidates"]["infeasible"]["total"] == cand["infeasible"]
    assert data["candidates"]["dominated"]["total"] == cand["feasible"] - len(front["front"])
    # each chosen design's band contains it
    for k, pt in data["chosen"].items():
        lo, hi = data["bands"][k]["low"], data["bands"][k]["high"]
        assert all(a <= x <= b for a, x, b in zip(lo, pt, hi)) and lo != hi


@pytest.fixture(scope="module")
def limits_json(results) -> dict:
    """`mounttune limits` on the same study (its passive grid is the pareto run's: same settings)."""
    out, _, _ = results
    p = mounttune("limits", str(out / "study.toml"), "--json", "--no-semi-active", cwd=out.parent)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_report_limit_front_equals_mounttune_limits(results, html, limits_json) -> None:
    """The Pareto figure's limit curve, the hypervolume fraction and each chosen design's distance
    to the limit are those `mounttune limits --json` prints (an independent run of the command)."""
    _, front, _ = results
    objs = front["objectives"]
    data = figure_data(html)["fig-pareto"]
    want = [[r[o] for o in objs] for r in limits_json["active"]["front"]]
    np.testing.assert_allclose(data["limit"], want, rtol=1e-12)
    frac = float(re.search(r'id="limit-fraction" class="num" data-value="([^"]+)"', html).group(1))
    assert frac == pytest.approx(limits_json["passive_hypervolume_fraction_of_active"], rel=1e-12)
    assert 0 < frac < 1
    rows = table_rows(html, "limit-table")
    F = np.array([[r[o] for o in objs] for r in front["front"]])
    row_of = {"knee": front["knee"]["index"]} | {f"best {o}": int(np.argmin(F[:, j])) for j, o in enumerate(objs)}
    assert set(rows) == set(row_of)
    passive = {(r["k3"], r["c3"]): r["distance_to_limit_pct"] for r in limits_json["passive"]["front"]}
    for lab, row in rows.items():
        shown = {m: (float(lo), float(hi)) for m, lo, hi in re.findall(r'data-metric="([^"]+)" data-low="([^"]+)" data-high="([^"]+)"', row)}
        rec = front["front"][row_of[lab]]
        want = passive[(rec["k3"], rec["c3"])]
        for o in objs:
            assert shown[o] == pytest.approx(tuple(want[o]), rel=1e-12, abs=1e-12), (lab, o)
            assert 0 < shown[o][0] <= shown[o][1] + 1e-12


def test_robustness_worst_case_covers_the_box_corners(results, html) -> None:
    """The reported worst case is at least the worst corner, each corner computed by ``mounttune rms``."""
    _, front, _ = results
    knee = front["knee"]
    corners = []
    for a in (0.85, 1.15):
        for b in (0.8, 1.2):
            p = mounttune("rms", "--motor", "suspended", "--k3", repr(knee["k3"] * a), "--c3", repr(knee["c3"] * b), "--json")
            assert p.returncode == 0, p.stderr
            corners.append(json.loads(p.stdout))
    row = next(r for name, r in table_rows(html, "robustness-table").items() if "knee" in name)
    worst = [float(v) for v in re.findall(r'data-worst="([^"]+)"', row)]
    for j, o in enumerate(front["objectives"]):
        corner_max = max(c[o] for c in corners)
        assert worst[j] >= corner_max * (1 - 1e-12)
        assert worst[j] >= knee[o]
        assert worst[j] <= corner_max * 1.05  # a ±15/20 % box moves these RMS values by a few percent


def test_vehicle_figures_present(html) -> None:
    data = figure_data(html)
    for fid in ("fig-jump", "fig-sine10", "fig-sine15"):
        peaks = data[fid]["peak_in_window"]
        assert {"integral", "detached", "nominal"} <= set(peaks)
        assert all(v["cg_accel"] > 0 for v in peaks.values())
        assert "motor_rattle_fl" in peaks["nominal"] and "motor_rattle_fl" not in peaks["integral"]


def test_vehicle_table_names_each_road_once_and_its_peaks_cover_the_figures(html) -> None:
    """One row group per road (its description once, as the group's header), a row per design; a
    run's peak over the whole run is at least its peak in the figure's window (same design, output)."""
    body = re.search(r'<table id="vehicle-table">(.*?)</table>', html, re.S).group(1)
    groups = re.findall(r'<tbody>\s*<tr><th scope="rowgroup" colspan="4">([^<]+)</th></tr>(.*?)</tbody>', body, re.S)
    assert len(groups) == 3
    data = figure_data(html)
    for (road, rows), fid in zip(groups, ("fig-jump", "fig-sine10", "fig-sine15")):
        assert body.count(f">{road}<") == 1  # the road text once, not in every row
        designs = dict(re.findall(r'data-design="([^"]+)">(.*?)</tr>', rows, re.S))
        window = data[fid]["peak_in_window"]
        assert set(designs) == set(window) and {"integral", "detached", "nominal"} <= set(designs)
        for name, row in designs.items():
            peaks = [float(v) for v in re.findall(r'data-peak="([^"]+)"', row)]
            for out, peak in zip(("cg_accel", "contact_force_fl", "motor_rattle_fl"), peaks):
                if out in window[name]:
                    assert peak >= window[name][out] * (1 - 1e-12), (road, name, out)


# ----- the study's [report] table ---------------------------------------------------------------
def _study(extra: str) -> dict:
    import tomllib

    return tomllib.loads(STUDY + extra)


def test_tolerance_default_and_configured() -> None:
    assert parse_study(_study("")).tolerance == {"k3": 0.15, "c3": 0.20}
    assert parse_study(_study("[report.tolerance]\nk3 = 0.1\n")).tolerance == {"k3": 0.1}


@pytest.mark.parametrize(
    "extra, match",
    [
        ("[report.tolerance]\nk2 = 0.1\n", r"report.tolerance key must be one of the study's variables \(k3, c3\), got 'k2'"),
        ("[report.tolerance]\nk3 = 1.0\n", r"report.tolerance.k3 must be a relative tolerance >= 0 and < 1"),
        ("[report.tolerance]\nc3 = -0.1\n", r"report.tolerance.c3 must be a number >= 0"),
        ("[report]\nbands = 1\n", r"report key must be one of tolerance, got 'bands'"),
    ],
)
def test_tolerance_bad_input(extra: str, match: str) -> None:
    with pytest.raises(InputError, match=match):
        parse_study(_study(extra))


def test_configured_tolerance_reaches_the_report(tmp_path: Path) -> None:
    study = tmp_path / "t.toml"
    study.write_text(STUDY.replace("points = 40", "points = 12") + "[report.tolerance]\nk3 = 0.05\n")
    p = mounttune("pareto", str(study), "--out", str(tmp_path / "o"), "--no-plot")
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "o" / "report.html").read_text()
    assert "k3 ± 5 %" in text and "c3 ±" not in text


# ----- bad input ----------------------------------------------------------------------------------
def _one_line_exit_2(p: subprocess.CompletedProcess[str], *words: str) -> None:
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mounttune: error: ") and "Traceback" not in p.stderr
    for w in words:
        assert w in lines[0]
    assert p.stdout == ""


def test_missing_results_directory(tmp_path: Path) -> None:
    p = mounttune("report", str(tmp_path / "nope"), cwd=tmp_path)
    _one_line_exit_2(p, "RESULTS_DIR", "nope")
    assert list(tmp_path.iterdir()) == []


def test_directory_without_front_json(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    p = mounttune("report", str(tmp_path / "empty"), cwd=tmp_path)
    _one_line_exit_2(p, "front.json", "exist")
    assert list((tmp_path / "empty").iterdir()) == []


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("mounttune_version", "0.0.1", ["mounttune_version", "'0.0.1'", __version__]),
        ("format", "mounttune-results/0", ["format", "mounttune-results/0"]),
        ("format", None, ["format", "None"]),
    ],
)
def test_results_from_another_version_or_format(results, tmp_path: Path, field: str, value, words) -> None:
    out = results[0]
    d = tmp_path / "old"
    d.mkdir()
    for name in ("front.json", "study.toml", "candidates.npz"):
        shutil.copy(out / name, d / name)
    data = json.loads((d / "front.json").read_text())
    if value is None:
        del data[field]
    else:
        data[field] = value
    (d / "front.json").write_text(json.dumps(data))
    before = sorted(x.name for x in d.iterdir())
    p = mounttune("report", str(d), "--out", str(tmp_path / "r.html"))
    _one_line_exit_2(p, *words)
    assert sorted(x.name for x in d.iterdir()) == before and not (tmp_path / "r.html").exists()


def test_edited_study_copy_is_refused(results, tmp_path: Path) -> None:
    out = results[0]
    d = tmp_path / "edited"
    shutil.copytree(out, d)
    (d / "report.html").unlink()
    (d / "study.toml").write_text(STUDY.replace("max = 0.010", "max = 0.020"))
    p = mounttune("report", str(d))
    _one_line_exit_2(p, "sha256")
    assert not (d / "report.html").exists()


def test_report_command_rebuilds_the_same_file(results, tmp_path: Path, html) -> None:
    target = tmp_path / "again.html"
    p = mounttune("report", str(results[0]), "--out", str(target))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == f"report: {target}"
    assert target.read_text(encoding="utf-8") == html  # deterministic, and the same as pareto's


# ----- in the browser -----------------------------------------------------------------------------
def test_report_in_headless_chromium(results, chromium: str, tmp_path: Path) -> None:
    from playwright.sync_api import sync_playwright

    out, front, _ = results
    url = (out / "report.html").resolve().as_uri()
    blocked: list[str] = []
    failed: list[str] = []
    errors: list[str] = []

    def route(r) -> None:
        u = r.request.url
        if u == url or u.startswith(("data:", "about:")):
            r.continue_()
        else:
            blocked.append(u)
            r.abort()

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.route("**/*", route)
            page.on("requestfailed", lambda req: failed.append(req.url))
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url, wait_until="load")
            figures = page.eval_on_selector_all(
                "figure[data-figure] svg",
                "els => els.map(e => [e.closest('figure').dataset.figure, e.getBoundingClientRect().width, e.getBoundingClientRect().height])",
            )
            rows = page.eval_on_selector_all("#designs-table tr[data-design]", "els => els.map(e => e.dataset.design)")
            links = page.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
            missing = [h for h in links if not h.startswith("#") or page.query_selector(h) is None]
            images = page.eval_on_selector_all("svg image", "els => els.map(e => e.getBBox().width)")
            labels = page.eval_on_selector_all(
                "figure[data-figure] svg",
                "els => els.map(e => [e.getAttribute('role'), e.getAttribute('aria-label'),"
                " (e.querySelector(':scope > title') || {}).textContent, e.closest('section').querySelector('h2').textContent])",
            )
            limit_curve = page.evaluate(
                "() => [JSON.parse(document.getElementById('figure-data').textContent)['fig-pareto'].limit,"
                " document.querySelector('figure[data-figure=\"fig-pareto\"] svg').textContent.includes('active limit (exact LQ'),"
                " document.querySelector('#limit-table').getBoundingClientRect().height]"
            )
            shot = tmp_path / "report.png"
            page.screenshot(path=str(shot), full_page=True)
        finally:
            browser.close()
    print(f"screenshot: {shot}")
    assert blocked == [] and failed == [] and errors == []
    assert {f[0] for f in figures} == {"fig-pareto", "fig-design-space", "fig-frf", "fig-jump", "fig-sine10", "fig-sine15"}
    assert all(w > 100 and h > 100 for _, w, h in figures), figures
    assert images and all(w > 0 for w in images)  # rasterised clouds and bands are drawn
    # every figure is an image with a title that says what it plots (the figure's own, e.g. its axes' quantities)
    assert labels and all(role == "img" and label and label == title and heading for role, label, title, heading in labels), labels
    assert len(rows) == len(expected_chosen(front)) + len(front["baselines"])
    assert len(links) >= 8 and missing == []
    assert shot.stat().st_size > 10_000
    # the limit curve is plotted (its legend entry is in the figure) with the data `mounttune limits` prints
    curve, legend, table_height = limit_curve
    assert legend and table_height > 20
    limits = mounttune("limits", str(out / "study.toml"), "--json", "--no-semi-active", cwd=out.parent)
    want = [[r[o] for o in front["objectives"]] for r in json.loads(limits.stdout)["active"]["front"]]
    np.testing.assert_allclose(curve, want, rtol=1e-12)


def test_pdf(results, chromium: str, tmp_path: Path) -> None:
    target = tmp_path / "r.html"
    p = mounttune("report", str(results[0]), "--out", str(target), "--pdf")
    assert p.returncode == 0, p.stderr
    pdf = target.with_suffix(".pdf")
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 50_000
    assert p.stdout.strip().splitlines()[-1] == f"report: {target}"
    if shutil.which("pdftotext"):  # every page numbered "page n of N" (tests/test_report_print.py checks every report kind)
        pages = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True, text=True, check=True).stdout.split("\f")[:-1]
        assert len(pages) >= 2 and all(f"page {n} of {len(pages)}" in t for n, t in enumerate(pages, 1))


def test_pdf_without_chromium_is_one_line(results, tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "MOUNTTUNE_CHROMIUM"} | {"PATH": str(tmp_path / "nobin")}
    target = tmp_path / "r.html"
    p = mounttune("report", str(results[0]), "--out", str(target), "--pdf", env=env)
    _one_line_exit_2(p, "--pdf needs Chromium")
    assert not target.exists() and not target.with_suffix(".pdf").exists()


def test_infeasible_study_still_gets_a_report(tmp_path: Path) -> None:
    study = tmp_path / "tight.toml"
    study.write_text(STUDY.replace("points = 40", "points = 12").replace("max = 0.015", "max = 0.0001"))
    p = mounttune("pareto", str(study), "--out", str(tmp_path / "o"), "--no-plot")
    assert p.returncode == 2 and "no design satisfies" in p.stderr
    assert p.stdout.strip().splitlines()[-1] == f"report: {tmp_path / 'o' / 'report.html'}"
    text = (tmp_path / "o" / "report.html").read_text()
    assert "No evaluated design satisfies the constraints" in text
    assert set(table_rows(text, "designs-table")) == {"integral", "detached", "nominal"}


# ----- three objectives ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def three(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, str]:
    """studies/three-objectives.toml on a 30 × 30 grid (the study's own file, fewer points)."""
    d = tmp_path_factory.mktemp("three")
    text = (Path(__file__).resolve().parents[1] / "studies" / "three-objectives.toml").read_text(encoding="utf-8")
    text = re.sub(r"(\[optimizer\.grid\]\s*\npoints\s*=\s*)\d+", r"\g<1>30", text)
    study = d / "three.toml"
    study.write_text(text, encoding="utf-8")
    p = mounttune("pareto", str(study), "--out", str(d / "out"), cwd=d)
    assert p.returncode == 0, p.stderr
    out = d / "out"
    return json.loads((out / "front.json").read_text()), (out / "report.html").read_text(encoding="utf-8"), out


def test_three_objective_report_plots_every_pair_of_front_json(three) -> None:
    front, html, _ = three
    objs = front["objectives"]
    assert len(objs) == 3 and len(front["front"]) > 3
    pairs = figure_data(html)["fig-pareto-pairs"]["pairs"]
    assert [p["objectives"] for p in pairs] == [[objs[0], objs[1]], [objs[0], objs[2]], [objs[1], objs[2]]]
    for p in pairs:
        a, b = p["objectives"]
        assert p["points"] == [[r[a], r[b]] for r in front["front"]]
    assert 'data-figure="fig-pareto-pairs"' in html
    # the limit comparison is two-objective only, and the report says so
    assert "Active limit front: not shown" in html and "limit-table" not in html


# ----- the semi-active front (opt-in) --------------------------------------------------------------
@pytest.fixture(scope="module")
def semi_html(results, tmp_path_factory: pytest.TempPathFactory) -> str:
    """`mounttune report RESULTS_DIR --semi-active` of the module's results folder."""
    target = tmp_path_factory.mktemp("semi") / "semi.html"
    p = mounttune("report", str(results[0]), "--semi-active", "--out", str(target))
    assert p.returncode == 0, p.stderr
    return target.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def limits_semi(results) -> dict:
    """`mounttune limits --json` (semi-active front included) on the same study file: same seeds and settings."""
    out, _, _ = results
    p = mounttune("limits", str(out / "study.toml"), "--json", cwd=out.parent)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_semi_active_report_equals_mounttune_limits(results, semi_html, limits_semi) -> None:
    """The plotted semi-active points and errors, the table's data attributes, the hypervolume and its
    fraction of the active limit are those `mounttune limits --json` prints (an independent run)."""
    _, front, _ = results
    objs = front["objectives"]
    sa = limits_semi["semi_active"]
    assert sa is not None and len(sa["front"]) >= 3
    want = [[r[o] for o in objs] for r in sa["front"]]
    want_err = [[r[f"{o}_error"] for o in objs] for r in sa["front"]]
    data = figure_data(semi_html)["fig-pareto"]
    np.testing.assert_allclose(data["semi_active"]["points"], want, rtol=1e-12)
    np.testing.assert_allclose(data["semi_active"]["errors"], want_err, rtol=1e-9, atol=1e-12)
    # the structure: errors ≥ 0, a few percent at most; a passive companion (c_sky = c_gnd) exact
    E, F = np.array(want_err), np.array(want)
    assert np.all(E >= 0) and np.all(E < 0.02 * F)
    for r, e in zip(sa["front"], E):
        if r["c_sky"] == r["c_gnd"]:
            assert np.all(e <= 1e-9 * F.max(axis=0))
    # the table: one row per point, data-value / data-error per objective
    body = re.search(r'<table id="semi-active-table">(.*?)</table>', semi_html, re.S).group(1)
    rows = re.findall(r'<tr data-point="(\d+)">(.*?)</tr>', body, re.S)
    assert [int(k) for k, _ in rows] == list(range(len(want)))
    for (_, row), rec in zip(rows, sa["front"]):
        shown = {m: (float(v), float(e)) for m, v, e in re.findall(r'data-metric="([^"]+)" data-value="([^"]+)" data-error="([^"]+)"', row)}
        assert set(shown) == set(objs)
        for o in objs:
            assert shown[o] == pytest.approx((rec[o], rec[f"{o}_error"]), rel=1e-12, abs=1e-15)
        assert [float(v) for v in re.findall(r'<td class="num" data-value="([^"]+)">', row)][:3] == pytest.approx(
            [rec["k3"], rec["c_sky"], rec["c_gnd"]], rel=1e-12)
    hv = float(re.search(r'id="semi-active-hypervolume" class="num" data-value="([^"]+)"', semi_html).group(1))
    frac = float(re.search(r'id="semi-active-fraction" class="num" data-value="([^"]+)"', semi_html).group(1))
    assert hv == pytest.approx(sa["hypervolume"], rel=1e-12)
    assert frac == pytest.approx(sa["hypervolume_fraction_of_active"], rel=1e-12)
    # between the passive front's fraction and 1 within the statistical error's reach
    assert 0.9 * limits_semi["passive_hypervolume_fraction_of_active"] < frac < 1
    # marked as simulated, with how
    s = sa["simulation"]
    tag = f"simulated: {s['duration_s']:g} s × {s['report_seeds']} seeds, Δt = {1e3 * s['dt_s']:g} ms, ±1σ"
    assert tag in semi_html and data["semi_active"]["how"] == tag
    assert sa["method"] in semi_html
    # the active limit is unchanged by the option
    assert data["limit"] == figure_data(semi_html)["fig-pareto"]["limit"]
    np.testing.assert_allclose(data["limit"], [[r[o] for o in objs] for r in limits_semi["active"]["front"]], rtol=1e-12)


def _strip_semi_active(text: str) -> str:
    """The report with its semi-active additions and the Pareto figure (SVG, caption, method) cut out."""
    text = re.sub(r'<section id="fig-pareto">.*?</section>', "<section id=\"fig-pareto\"></section>", text, flags=re.S)
    text = re.sub(r'<script type="application/json" id="figure-data">.*?</script>', "", text, flags=re.S)
    text = re.sub(r"\n</p>\n<h3 id=\"semi-active\">.*?</p>\n", "\n", text, flags=re.S)
    text = text.replace("\nThe semi-active front is not drawn here (a random-road simulation of several seconds): "
                        "see <code>mounttune limits</code>.</p>\n", "\n")
    return re.sub(r"<tr><td>semi-active front \(simulated\)</td><td>[^<]*</td></tr>", "", text)


def test_report_without_semi_active_is_unchanged(html, semi_html) -> None:
    """Without the flag nothing of the semi-active front is in the report and the report says where it is;
    with it, everything outside the Pareto figure, its data and the added blocks is byte-identical."""
    for word in ("semi-active-table", "semi-active-summary", "semi_active", "simulated: "):
        assert word not in html and word in semi_html
    assert "The semi-active front is not drawn here" in html and "The semi-active front is not drawn here" not in semi_html
    assert _strip_semi_active(semi_html) == _strip_semi_active(html)
    plain, semi = figure_data(html), figure_data(semi_html)
    assert semi["fig-pareto"].pop("semi_active")
    assert plain == semi


def test_pareto_semi_active_writes_it_into_the_report(tmp_path: Path) -> None:
    study = tmp_path / "s.toml"
    study.write_text(STUDY.replace("points = 40", "points = 12"))
    p = mounttune("pareto", str(study), "--out", str(tmp_path / "o"), "--no-plot", "--semi-active")
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "o" / "report.html").read_text()
    assert len(figure_data(text)["fig-pareto"]["semi_active"]["points"]) == text.count('<tr data-point="') >= 1


# k3 and c3 squeezed to [32000, 32003.2] N/m x [1000, 1000.1] N·s/m between a mount_sag limit just
# above the sag at k3 = 32000 N/m (6.12916 mm) and a mount-force limit just above its RMS at 32003.2 N/m
# (185.687 N, exact H2): every passive grid design is feasible, but the semi-active grid spans
# 0.8 … 1.25 × the front's k3 (too soft for the sag, or too stiff for the force) with its gains
# clipped to the same c3, so no semi-active design is feasible.
SQUEEZED = (STUDY.replace("points = 40", "points = 4").replace("max = 0.010", "max = 0.0061292")
            .replace("low = 5.0e3\nhigh = 5.0e5", "low = 32000.0\nhigh = 32003.2")
            .replace("low = 10.0\nhigh = 1.0e4", "low = 1000.0\nhigh = 1000.1")
            .replace("[variables.k3]", '[constraints.mount_force]\nmetric = "mount_force"\nsigma = 1.0\nmax = 185.69\n\n[variables.k3]'))


def test_pareto_semi_active_failure_leaves_the_older_results_untouched(tmp_path: Path) -> None:
    """No feasible semi-active design with ``--semi-active``: one line, exit 2, found before anything
    is written, so the folder still holds the older run's results with the report of that front.
    Without the flag the report shows the active limit front of the squeezed study (its dual solve
    once failed there: the mount_force bound and the force budget bound one output)."""
    ok, squeezed, out = tmp_path / "ok.toml", tmp_path / "squeezed.toml", tmp_path / "o"
    ok.write_text(STUDY.replace("points = 40", "points = 12"))
    squeezed.write_text(SQUEEZED)
    assert mounttune("pareto", str(ok), "--out", str(out), "--no-plot").returncode == 0
    before = {x.name: x.read_bytes() for x in out.iterdir()}
    assert "report.html" in before
    p = mounttune("pareto", str(squeezed), "--out", str(tmp_path / "plain"), "--no-plot", "--no-report")
    assert p.returncode == 0, p.stderr  # the passive front is feasible: the failure is the semi-active one's
    p = mounttune("pareto", str(squeezed), "--out", str(out), "--no-plot", "--semi-active")
    _one_line_exit_2(p, "feasible semi-active designs", "small")
    assert {x.name: x.read_bytes() for x in out.iterdir()} == before
    p = mounttune("pareto", str(squeezed), "--out", str(out), "--no-plot")
    assert p.returncode == 0, p.stderr
    assert "active limit front" not in p.stderr, p.stderr
    text = (out / "report.html").read_text()
    assert 'id="limit-fraction"' in text and "Active limit front: not shown" not in text


def _fail_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make the report's limit solve raise as a dual solve that does not converge would (no study
    is known to fail it since bounds on one output are merged)."""
    from mounttune.errors import MounttuneError
    from mounttune.review import limit

    def fail(*args: object, **kwargs: object) -> None:
        raise MounttuneError("limit front: the dual solve did not converge at weights [0.5, 0.5] (injected by the test)")

    monkeypatch.setattr(limit, "limit_front", fail)


def test_pareto_with_a_failing_limit_solve_writes_the_report_saying_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A limit solve that fails does not stop `mounttune pareto` without ``--semi-active`` (the limit
    is an addition to the report): the results and the report are written, the report says why it
    has no limit front, stderr warns; with the flag one line, exit 2."""
    from mounttune.cli import main

    study, out = tmp_path / "s.toml", tmp_path / "o"
    study.write_text(STUDY.replace("points = 40", "points = 6"))
    _fail_the_limit(monkeypatch)
    capsys.readouterr()
    assert main(["pareto", str(study), "--out", str(out), "--no-plot"]) == 0
    _no_limit_front_said(capsys.readouterr().err, out)
    assert (out / "front.json").exists()


def _no_limit_front_said(stderr: str, out: Path) -> None:
    """One warning line on stderr and the report's sentence, both naming the failed limit solve."""
    warning = [line for line in stderr.splitlines() if "active limit front" in line]
    assert len(warning) == 1 and warning[0].startswith("mounttune: warning: the report shows no active limit front: its computation failed ("), stderr
    assert "limit front" in warning[0].split("failed (", 1)[1]
    text = (out / "report.html").read_text()
    assert "Active limit front: not shown — its computation failed (" in text and "Traceback" not in stderr


def test_study_export_with_a_failing_limit_solve_writes_the_report_saying_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """`mounttune study export` with a report whose limit solve fails: the trials, the front and the
    report are written, the report says why it shows no limit front."""
    from mounttune.cli import main

    ok, squeezed, out = tmp_path / "ok.toml", tmp_path / "squeezed.toml", tmp_path / "o"
    ok.write_text(STUDY.replace("points = 40", "points = 12"))
    squeezed.write_text(SQUEEZED)
    assert mounttune("pareto", str(ok), "--out", str(out), "--no-plot", cwd=tmp_path).returncode == 0
    before = {x.name: x.read_bytes() for x in out.iterdir()}
    for action, *more in (("create",), ("work", "--total-trials", "20")):
        p = mounttune("study", action, str(squeezed), *more, cwd=tmp_path)
        assert p.returncode == 0, p.stderr
    _fail_the_limit(monkeypatch)
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    assert main(["study", "export", str(squeezed), "--out", str(out)]) == 0
    _no_limit_front_said(capsys.readouterr().err, out)
    assert (out / "trials.json").exists() and before["report.html"] != (out / "report.html").read_bytes()


def test_pareto_report_failure_leaves_no_older_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """Whatever fails while the report is built after the new results are written, no report.html of
    the older front remains beside them."""
    from mounttune.cli import main
    from mounttune.report import html

    study, out = tmp_path / "s.toml", tmp_path / "o"
    study.write_text(STUDY.replace("points = 40", "points = 6"))
    assert main(["pareto", str(study), "--out", str(out), "--no-plot"]) == 0
    study.write_text(STUDY.replace("points = 40", "points = 7"))

    def fail(*args: object, **kwargs: object) -> None:
        raise InputError("report", "x", "be buildable")

    monkeypatch.setattr(html, "build_context", fail)
    capsys.readouterr()
    assert main(["pareto", str(study), "--out", str(out), "--no-plot"]) == 2
    assert "report must be buildable" in capsys.readouterr().err
    assert not (out / "report.html").exists()
    assert "points = 7" in (out / "study.toml").read_text()


def _refused_study(tmp_path: Path, kind: str) -> Path:
    root = Path(__file__).resolve().parents[1] / "studies"
    if kind == "vehicle":
        text = re.sub(r"(\[optimizer\.grid\]\s*\npoints\s*=\s*)\d+", r"\g<1>6", (root / "vehicle.toml").read_text(encoding="utf-8"))
    elif kind == "three objectives":
        text = (root / "three-objectives.toml").read_text(encoding="utf-8")
    else:
        text = STUDY.replace("points = 40", "points = 6") + "\n[variables.k2]\nlow = 1.0e4\nhigh = 4.0e4\n"
    path = tmp_path / "refused.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("kind, word", [("vehicle", "vehicle study"), ("three objectives", "two objectives"), ("k2 varied", "k3 and/or c3")])
def test_pareto_semi_active_refused_before_any_work(tmp_path: Path, kind: str, word: str) -> None:
    study = _refused_study(tmp_path, kind)
    p = mounttune("pareto", str(study), "--out", str(tmp_path / "o"), "--semi-active", cwd=tmp_path)
    _one_line_exit_2(p, "--semi-active", word)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["refused.toml"]


def test_report_semi_active_refused_for_three_objectives(three, tmp_path: Path) -> None:
    out = three[2]
    before = {x.name: x.stat().st_mtime_ns for x in out.iterdir()}
    p = mounttune("report", str(out), "--semi-active")
    _one_line_exit_2(p, "--semi-active", "two objectives")
    p = mounttune("report", str(out), "--semi-active", "--out", str(tmp_path / "r.html"))
    _one_line_exit_2(p, "--semi-active")
    assert {x.name: x.stat().st_mtime_ns for x in out.iterdir()} == before and not (tmp_path / "r.html").exists()


def test_semi_active_report_in_headless_chromium(semi_html, chromium: str, tmp_path: Path) -> None:
    from playwright.sync_api import sync_playwright

    page_file = tmp_path / "semi.html"
    page_file.write_text(semi_html, encoding="utf-8")
    url = page_file.resolve().as_uri()
    errors: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url, wait_until="load")
            legend, box, n_rows, table_h = page.evaluate(
                "() => { const s = document.querySelector('figure[data-figure=\"fig-pareto\"] svg');"
                " const r = s.getBoundingClientRect();"
                " return [s.textContent.includes('semi-active (simulated'), [r.width, r.height],"
                " document.querySelectorAll('#semi-active-table tr[data-point]').length,"
                " document.querySelector('#semi-active-summary').getBoundingClientRect().height]; }"
            )
            plotted = page.evaluate("() => JSON.parse(document.getElementById('figure-data').textContent)['fig-pareto'].semi_active.points")
            shot = tmp_path / "semi.png"
            page.locator('figure[data-figure="fig-pareto"]').screenshot(path=str(shot))
        finally:
            browser.close()
    print(f"screenshot: {shot}")
    assert errors == []
    assert legend and box[0] > 100 and box[1] > 100 and table_h > 20
    assert n_rows == len(plotted) >= 3
    assert shot.stat().st_size > 10_000


def test_semi_active_without_a_report_or_a_feasible_front_is_refused(tmp_path: Path) -> None:
    study = tmp_path / "s.toml"
    study.write_text(STUDY.replace("points = 40", "points = 12"))
    p = mounttune("pareto", str(study), "--out", str(tmp_path / "o"), "--no-report", "--semi-active")
    _one_line_exit_2(p, "--semi-active", "--no-report")
    assert not (tmp_path / "o").exists()
    study.write_text(STUDY.replace("points = 40", "points = 12").replace("max = 0.015", "max = 0.0001"))
    p = mounttune("pareto", str(study), "--out", str(tmp_path / "o"), "--no-plot")
    assert p.returncode == 2 and "no design satisfies" in p.stderr
    p = mounttune("report", str(tmp_path / "o"), "--semi-active", "--out", str(tmp_path / "r.html"))
    _one_line_exit_2(p, "--semi-active", "feasible front")
    assert not (tmp_path / "r.html").exists()


@pytest.mark.parametrize("name", ["candidates.npz", "front.json", "study.toml", "decision.json"])
def test_report_refuses_to_overwrite_the_folder_it_reads(results, name: str) -> None:
    """Found by the hostile-input audit: `report DIR --out DIR/candidates.npz` replaced the folder's
    candidates with HTML. Every file of the results set is refused, before any work, nothing changed."""
    out, _, _ = results
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    p = mounttune("report", str(out), "--out", str(out / name), cwd=out.parent)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
    assert p.stderr.startswith("mounttune: error: --out must not name a file of the results folder it reads"), p.stderr
    assert {q.name: q.read_bytes() for q in out.iterdir() if q.is_file()} == before



def test_compiled_templates_cache_gives_the_same_page_and_never_stops_a_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A page is the same compiled afresh and read from the cache; no usable cache folder means no cache."""
    import jinja2

    from mounttune.report.pages import _bytecode_cache

    source = {"page.html.j2": "{% for x in xs %}<td>{{ x }}</td>{% endfor %}"}
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    pages = []
    for _ in range(2):  # the first compiles and stores, the second loads
        env = jinja2.Environment(loader=jinja2.DictLoader(source), autoescape=True, bytecode_cache=_bytecode_cache())
        pages.append(env.get_template("page.html.j2").render(xs=[1, "<b>"]))
    assert pages == ["<td>1</td><td>&lt;b&gt;</td>"] * 2
    assert len(list((tmp_path / "cache" / "mounttune" / "jinja2").glob("__jinja2_*.cache"))) == 1
    (tmp_path / "file").write_text("a file where the cache folder would be")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "file"))
    assert _bytecode_cache() is None
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("MOUNTTUNE_NO_CACHE", "1")
    assert _bytecode_cache() is None


def test_comfort_column_is_left_out_only_where_an_objective_repeats_it() -> None:
    """The designs table drops its a_w / a_v column where an objective is that value at the study's
    only operating point (three-objectives: body_accel_wk; vehicle: seat_comfort_av), not otherwise."""
    from mounttune.review.designs import comfort_objective

    root = Path(__file__).resolve().parents[1] / "studies"
    assert comfort_objective(load_study(root / "default.toml")) is None  # body_accel is unweighted: not a_w
    assert comfort_objective(load_study(root / "three-objectives.toml")) == "body_accel_wk"
    assert comfort_objective(load_study(root / "vehicle.toml")) == "seat_comfort_av"
    import tomllib

    data = tomllib.loads((root / "three-objectives.toml").read_text())
    data["road"] = {"points": [{"class": "C", "speed": 20.0, "weight": 0.5}, {"class": "D", "speed": 10.0, "weight": 0.5}]}
    # a second operating point: the column (at the roughest point) is no longer the objective's value
    assert comfort_objective(parse_study(data, path=root / "three-objectives.toml")) is None
