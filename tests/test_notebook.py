"""Notebook display: the HTML tables of Front, RmsResult and a results folder, and the ax convention.

The tables are parsed back with the standard library's HTML parser and every cell compared with
the object's own numbers (to the 6 significant digits shown); names that need
escaping must come out escaped. The plots must draw on the given Axes and return it, or create a
figure when given none.
"""

from __future__ import annotations

import contextlib
import io
import math
from html.parser import HTMLParser

import numpy as np
import pytest
from matplotlib.figure import Figure

from mounttune import (Front, QuarterCarProblem, RoadSpectrum, frequency_response, load_results, optimize, parse_study, plot_front,
                       plot_response, preset, rms)
from mounttune.optimizers.front import Candidates, Provenance


class Tables(HTMLParser):
    """Every <table>: its caption, header cells, body rows and foot rows (text as displayed)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tables: list[dict[str, list]] = []
        self._section = ""
        self._cell: list[str] | None = None
        self._row: list[str] = []

    def handle_starttag(self, tag: str, attrs: list) -> None:
        if tag == "table":
            self.tables.append({"caption": [], "head": [], "body": [], "foot": []})
        elif tag in ("thead", "tbody", "tfoot"):
            self._section = {"thead": "head", "tbody": "body", "tfoot": "foot"}[tag]
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th", "caption"):
            self._cell = []

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell))
            self._cell = None
        elif tag == "caption" and self._cell is not None:
            self.tables[-1]["caption"].append("".join(self._cell))
            self._cell = None
        elif tag == "tr":
            self.tables[-1][self._section].append(self._row)


def parse(html: str) -> list[dict[str, list]]:
    p = Tables()
    p.feed(html)
    p.close()
    return p.tables


def close(text: str, value: float) -> bool:
    """A displayed number equals ``value`` to the 6 significant digits shown: within half a unit
    of the 6th digit, 0.5·10^(e − 5) for a value of decimal exponent e."""
    shown = float(text)
    if not math.isfinite(value) or value == 0.0:
        return shown == value
    return abs(shown - value) <= 0.5 * 10.0 ** (math.floor(math.log10(abs(value))) - 5) * (1 + 1e-9)


STUDY = {"variables": {"k3": {"low": 1e4, "high": 1e5}, "c3": {"low": 100.0, "high": 3000.0}},
         "constraints": {"rattle": {"metric": "motor_rattle", "sigma": 3.0, "max": 0.015}}}


@pytest.fixture(scope="module")
def front() -> Front:
    return optimize(QuarterCarProblem(parse_study(STUDY)), "grid", {"points": 12})


def test_front_table_holds_the_front_numbers_with_units(front: Front) -> None:
    (table,) = parse(front._repr_html_())
    head = table["head"][0]
    assert head == ["#", "k3 (N/m)", "c3 (N·s/m)", "contact_force (N)", "body_accel (m/s²)", "rattle", "status"]
    assert len(table["body"]) == len(front) > 3
    for row in table["body"]:
        i = int(row[0])
        numbers = [*front.X[i], *front.F[i], *front.C[i]]
        assert all(close(cell, v) for cell, v in zip(row[1:-1], numbers, strict=True)), row
        assert row[-1] == front.status[i]
    assert table["foot"] == [["limit", "", "", "", "", "0.015", ""]]
    assert f"{len(front)} designs of 144 evaluated (grid" in table["caption"][0]


def test_a_long_front_is_thinned_evenly_keeping_both_ends(front: Front) -> None:
    (table,) = parse(front.to_html(max_rows=3))
    assert [int(r[0]) for r in table["body"]] == [0, (len(front) - 1) // 2 if (len(front) - 1) % 2 == 0 else round((len(front) - 1) / 2), len(front) - 1]
    assert "3 rows shown" in table["caption"][0]


def test_names_are_escaped() -> None:
    cand = Candidates(np.array([[1.0]]), np.array([[2.0]]), np.array([[0.5]]))
    front = Front.from_candidates(["<b>x"], ["f&g"], ["c\"1"], [1.0], cand, Provenance("<script>", {}, None, 1, 0.0))
    html = front._repr_html_()
    assert "<b>" not in html and "<script>" not in html and "&lt;b&gt;x" in html and "f&amp;g" in html
    (table,) = parse(html)
    assert table["head"][0][1:4] == ["<b>x", "f&g", 'c"1']  # as written, once unescaped


def test_rms_table_of_a_batch() -> None:
    k3 = np.array([2e4, 3.2e4, 5e4])
    res = rms(preset("seed-low", "suspended", k3=k3), RoadSpectrum.iso("C", 20.0), ["contact_force", "body_accel", "motor_rattle"])
    (table,) = parse(res._repr_html_())
    assert table["head"][0] == ["design", "contact_force (N)", "body_accel (m/s²)", "motor_rattle (m)"]
    assert [r[0] for r in table["body"]] == ["0", "1", "2"]
    for i, row in enumerate(table["body"]):
        assert all(close(c, float(res.values[n][i])) for c, n in zip(row[1:], ["contact_force", "body_accel", "motor_rattle"]))
    assert table["foot"][0] == ["method", "exact H2", "exact H2", "exact H2"]
    assert table["foot"][1] == ["rel. error bound", "0", "0", "0"]
    assert table["caption"] == ["RMS over ISO C at 20 m/s"]


def test_rms_table_of_one_design_with_quadrature_values() -> None:
    from mounttune import ISO_BAND

    res = rms(preset("seed-low", "suspended"), RoadSpectrum.iso("C", 20.0, band=ISO_BAND), ["contact_force", "wheel_accel"])
    (table,) = parse(res._repr_html_())
    assert table["head"][0] == ["design", "contact_force (N)", "wheel_accel (m/s²)"]
    (row,) = table["body"]
    assert row[0] == "" and close(row[1], float(res.values["contact_force"])) and close(row[2], float(res.values["wheel_accel"]))
    assert table["foot"][0] == ["method", "quadrature", "quadrature"]
    assert all(close(c, res.rel_error[n]) for c, n in zip(table["foot"][1][1:], ["contact_force", "wheel_accel"]))


def test_results_folder_tables(tmp_path) -> None:
    from mounttune.cli import main

    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["pareto", "--points", "15", "--no-report", "--no-plot", "--out", str(tmp_path)]) == 0
    res = load_results(tmp_path)
    run, recommended, front_table = parse(res._repr_html_())
    facts = dict(run["body"])
    assert facts["study"] == "default" and facts["optimizer"] == "grid" and facts["evaluations"] == "225"
    assert int(facts["front designs"]) == len(res.front)
    rec = res.decision["recommended"]
    names = [*rec["design"], *rec["objectives"], *rec["constraints"]]
    values = [*rec["design"].values(), *rec["objectives"].values(), *rec["constraints"].values()]
    assert recommended["head"][0][:2] == ["k3 (N/m)", "c3 (N·s/m)"]
    assert "rattle_space (m)" in recommended["head"][0] and "road_holding (–)" in recommended["head"][0]
    assert len(recommended["head"][0]) == len(names)
    assert all(close(c, v) for c, v in zip(recommended["body"][0], values, strict=True))
    # the front's constraints get their metric's unit from the study
    assert front_table["head"][0][5:9] == ["rattle_space (m)", "mount_sag (m)", "suspension_travel (m)", "road_holding (–)"]
    for row in front_table["body"]:
        i = int(row[0])
        assert all(close(c, v) for c, v in zip(row[1:-1], [*res.front.X[i], *res.front.F[i], *res.front.C[i]], strict=True))


def test_plot_front_draws_on_the_given_axes_and_returns_it(front: Front) -> None:
    ax = Figure().subplots()
    assert plot_front(front, ax=ax, baselines={"seed": [700.0, 1.2]}) is ax
    assert ax.get_xlabel() == "RMS contact_force (N)" and ax.get_ylabel() == "RMS body_accel (m/s²)"
    line = next(l for l in ax.lines if l.get_label().startswith("front"))
    assert np.array_equal(line.get_xdata(), front.F[:, 0]) and np.array_equal(line.get_ydata(), front.F[:, 1])
    assert any(l.get_label() == "seed" for l in ax.lines)


def test_plot_without_axes_creates_a_figure(front: Front) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    ax = plot_front(front)
    try:
        assert ax.figure.number not in before and ax in ax.figure.axes
    finally:
        plt.close(ax.figure)
    fr = frequency_response(preset("seed-low", "suspended"), outputs=["motor_rattle"])
    ax = plot_response(fr)
    try:
        assert ax.figure.number not in before and ax.get_ylabel() == "motor_rattle amplitude (m)"
    finally:
        plt.close(ax.figure)


def test_plot_response_one_line_per_design() -> None:
    fr = frequency_response(preset("seed-low", "suspended", k3=np.array([2e4, 5e4, 1e5])), [1.0, 5.0, 10.0], outputs=["contact_force", "body_accel"])
    ax = Figure().subplots()
    assert plot_response(fr, "body_accel", ax=ax, labels=["soft", "mid", "stiff"]) is ax
    assert [l.get_label() for l in ax.lines] == ["soft", "mid", "stiff"]
    for line, amp in zip(ax.lines, fr.amplitude["body_accel"]):
        assert np.array_equal(line.get_xdata(), [1.0, 5.0, 10.0]) and np.array_equal(line.get_ydata(), amp)
    assert ax.get_xlabel() == "road frequency (Hz)" and ax.get_ylabel() == "body_accel amplitude (m/s²)"


def test_plot_response_refuses_an_unknown_output() -> None:
    from mounttune import InputError

    fr = frequency_response(preset("seed-low", "suspended"), [1.0], outputs=["contact_force"])
    with pytest.raises(InputError, match="output must be an output of this response: contact_force, got 'nope'"):
        plot_response(fr, "nope", ax=Figure().subplots())
