"""``mounttune pareto`` through the installed command: JSON report, files, bad studies, infeasible studies."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).parent / "mounttune"
DEFAULT = ROOT / "studies" / "default.toml"


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    cmd = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "mounttune.cli"]
    return subprocess.run(cmd + ["pareto", *args], capture_output=True, text=True, cwd=cwd or ROOT, timeout=300)


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("default")
    # from another working directory, with no study argument: the packaged default study
    p = run("--out", str(out), "--json", "--points", "120", cwd=out)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), out


def test_json_fields(report: tuple[dict, Path]) -> None:
    r, _ = report
    assert r["objectives"] == ["contact_force", "body_accel"]
    assert r["road"] == {"class": "C", "speed": 20.0}
    assert set(r["variables"]) == {"k3", "c3"} and r["variables"]["k3"]["scale"] == "log"
    assert r["params"]["m3"] == 20.0 and "k3" not in r["params"]
    assert {"integral", "detached", "nominal"} <= set(r["baselines"])
    for b in r["baselines"].values():
        assert set(r["objectives"]) <= set(b)
    first = r["front"][0]
    assert {"k3", "c3", "contact_force", "body_accel", "constraints"} <= set(first)
    assert len(r["reference_point"]) == 2 and r["hypervolume"] > 0
    # the default study's reference point is the integral baseline (studies/default.toml)
    assert r["reference_point"] == [r["baselines"]["integral"][o] for o in r["objectives"]]
    assert r["provenance"]["optimizer"] == "grid" and r["provenance"]["evaluations"] == 120**2


def test_front_is_feasible_sorted_and_non_dominated(report: tuple[dict, Path]) -> None:
    r, _ = report
    F = np.array([[d[o] for o in r["objectives"]] for d in r["front"]])
    assert np.all(np.diff(F[:, 0]) > 0) and np.all(np.diff(F[:, 1]) < 0)
    for d in r["front"]:
        for name, c in r["constraints"].items():
            assert d["constraints"][name] <= c["max"]


def test_front_dominates_integral_motor(report: tuple[dict, Path]) -> None:
    """The seed's conclusion (§IV): the suspended motor beats the integral one on both counts."""
    r, _ = report
    b = r["baselines"]["integral"]
    assert b["dominated_by"] == len(r["front"])
    assert all(v > 0 for v in b["improvement_pct"].values())


def test_files_written(report: tuple[dict, Path]) -> None:
    r, out = report
    svg = ElementTree.parse(out / "pareto.svg").getroot()  # a standalone, well-formed SVG document
    assert svg.tag == "{http://www.w3.org/2000/svg}svg" and svg.get("role") == "img"
    text = (out / "pareto.svg").read_text(encoding="utf-8")
    assert "<title" in text and "knee" in text and all(name in text for name in r["baselines"])
    assert not (out / "pareto.png").exists()  # a raster only with --png
    rows = list(csv.DictReader((out / "front.csv").open()))
    assert len(rows) == len(r["front"])
    assert float(rows[0]["k3"]) == pytest.approx(r["front"][0]["k3"], rel=1e-15)
    saved = json.loads((out / "front.json").read_text())
    assert saved["front"] == r["front"]
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # written via temporary files, renamed


def test_table_output(tmp_path: Path) -> None:
    p = run(str(DEFAULT), "--out", str(tmp_path), "--points", "40", "--no-plot")
    assert p.returncode == 0, p.stderr
    assert "baseline" in p.stdout and "integral" in p.stdout and "knee" in p.stdout


BAD_FILES = {
    "not_toml.toml": ("k3 = = 1\n", "must be valid TOML"),
    "unknown.toml": ("colour = 'red'\n", "study key must be one of"),
    "types.toml": ("[road]\nspeed = 'fast'\n", "road.speed must be a number"),
    "swapped.toml": ("[variables.k3]\nlow = 5e5\nhigh = 5e3\n", "variables.k3 must have low < high"),
    "metric.toml": ("objectives = ['comfort']\n[variables.k3]\nlow = 1e4\nhigh = 1e5\n", "objectives must be one of"),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_study_files_exit_2_one_line(tmp_path: Path, name: str) -> None:
    text, msg = BAD_FILES[name]
    f = tmp_path / name
    f.write_text(text)
    p = run(str(f), "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and msg in lines[0] and "Traceback" not in p.stderr


def test_missing_file_and_bad_optimizer(tmp_path: Path) -> None:
    p = run(str(tmp_path / "nope.toml"))
    assert p.returncode == 2 and "must be an existing TOML file" in p.stderr
    p = run(str(DEFAULT), "--optimizer", "anneal", "--out", str(tmp_path))
    assert p.returncode == 2 and "--optimizer must be one of" in p.stderr


@pytest.mark.parametrize(
    "args,msg",
    [
        (["--points", "1"], "--points must be an integer >= 2, got 1"),
        (["--optimizer", "optuna", "--points", "8"], "--points must be used with --optimizer grid or ipopt, got 8"),
        (["--trials", "10"], "--trials must be used with --optimizer optuna, got 10"),
        (["--optimizer", "optuna", "--trials", "0"], "--trials must be an integer >= 1, got 0"),
        (["--optimizer", "optuna", "--trials", "2", "--storage", "nosuchdb://x"], "--storage must be a reachable optuna storage"),
    ],
)
def test_bad_overrides_exit_2_naming_the_flag(tmp_path: Path, args: list[str], msg: str) -> None:
    p = run(str(DEFAULT), "--out", str(tmp_path), "--no-plot", *args)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and msg in lines[0] and "Traceback" not in p.stderr


def test_infeasible_study_reports_least_infeasible(tmp_path: Path) -> None:
    text = DEFAULT.read_text().replace("max = 0.015 ", "max = 0.0001")  # 3σ rattle ≤ 0.1 mm: impossible
    assert text != DEFAULT.read_text()
    f = tmp_path / "tight.toml"
    f.write_text(text.replace('name = "default"', 'name = "tight"'))
    p = run(str(f), "--out", str(tmp_path / "o"), "--json", "--points", "30")
    assert p.returncode == 2
    assert "no design satisfies the constraints" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    r = json.loads(p.stdout)
    assert r["feasible"] is False and r["front"] == []
    worst = r["least_infeasible"]
    assert len(worst) == 5 and all(w["violation"] > 0 for w in worst)
    assert [w["violation"] for w in worst] == sorted(w["violation"] for w in worst)
    # the saved report keeps the evaluated work
    assert json.loads((tmp_path / "o" / "front.json").read_text())["candidates"]["evaluated"] == 900
