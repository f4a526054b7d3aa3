"""A baseline whose metric does not apply (NaN, stored as null in front.json) still gets a report."""

from __future__ import annotations

import json
from pathlib import Path

from mounttune.cli import main

STUDY = """
name = "rattle"
objectives = ["contact_force", "motor_rattle"]
[car]
preset = "seed-low"
motor = "suspended"
[variables.k3]
low = 5000.0
high = 500000.0
[variables.c3]
low = 10.0
high = 10000.0
[optimizer]
method = "grid"
[optimizer.grid]
points = 12
"""


def test_report_with_a_metric_the_integral_motor_lacks(tmp_path: Path) -> None:
    # the integral motor has no motor rattle: front.json holds null, the report shows n/a for it
    study = tmp_path / "rattle.toml"
    study.write_text(STUDY, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["pareto", str(study), "--out", str(out), "--no-plot"]) == 0
    data = json.loads((out / "front.json").read_text(encoding="utf-8"))
    assert data["baselines"]["integral"]["motor_rattle"] is None
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "<em>integral</em>" in html or "integral" in html
    assert "n/a" in html
