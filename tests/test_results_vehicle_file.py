"""A vehicle study's vehicle file in the results folder: the folder is self-contained.

Through the CLI (subprocesses with their own working directory): a study names its vehicle file by
a path relative to the study file; ``mounttune pareto --out`` elsewhere must copy it beside the
study copy, and ``mounttune report`` must rebuild the same report from another working directory
after the original folder has been moved away. References: the bytes the test wrote itself, and
``hashlib`` for the hashes.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from mounttune.review.results import load_results

ROOT = Path(__file__).resolve().parents[1]

# a comment holding the same string as the key: only the key may change in the copy
STUDY = '''name = "vf"
objectives = ["contact_force_worst", "cg_accel"]

[car]
model = "vehicle"
# was vehicle = "../cars/car.toml" before the move (a comment: must stay as written)
vehicle = "../cars/car.toml"   # relative to this file
motor = "suspended"

[road]
class = "C"
speed = 20.0

[variables.k3]
low = 5.0e3
high = 5.0e5

[variables.c3]
low = 10.0
high = 1.0e4

[optimizer]
method = "grid"

[optimizer.grid]
points = 3
'''
VEHICLE = '[vehicle]\npreset = "small-ev"\nk2 = 20000.0\n'  # k2 differs from the preset's 16 kN/m


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "mounttune", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def _project(base: Path, study: str = STUDY) -> Path:
    (base / "proj" / "cars").mkdir(parents=True)
    (base / "proj" / "studies").mkdir()
    (base / "proj" / "cars" / "car.toml").write_text(VEHICLE)
    path = base / "proj" / "studies" / "s.toml"
    path.write_text(study)
    return path


def _one_line_exit_2(p: subprocess.CompletedProcess[str], *words: str) -> None:
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mounttune: error: ") and "Traceback" not in p.stderr, p.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_results_folder_of_a_vehicle_file_study_is_self_contained(tmp_path: Path) -> None:
    study = _project(tmp_path)
    out = tmp_path / "elsewhere" / "out"
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    r = _cli("pareto", str(study), "--out", str(out), "--no-plot", cwd=run_dir)
    assert r.returncode == 0, r.stderr
    # the vehicle file byte for byte; the study copy differs from the study in that key's string only
    assert (out / "vehicle.toml").read_bytes() == VEHICLE.encode()
    expected = STUDY.replace('vehicle = "../cars/car.toml"   #', 'vehicle = "vehicle.toml"   #')
    assert expected != STUDY and (out / "study.toml").read_text() == expected
    front = json.loads((out / "front.json").read_text())
    assert front["study_sha256"] == hashlib.sha256(expected.encode()).hexdigest()
    assert front["study_source_sha256"] == hashlib.sha256(STUDY.encode()).hexdigest()
    assert front["vehicle_file"] == {"file": "vehicle.toml", "sha256": hashlib.sha256(VEHICLE.encode()).hexdigest(),
                                     "named": "../cars/car.toml"}
    html = (out / "report.html").read_bytes()

    # the original folder moved away, another working directory: the report is rebuilt the same
    shutil.move(str(tmp_path / "proj"), str(tmp_path / "moved"))
    other = tmp_path / "other"
    other.mkdir()
    (out / "report.html").unlink()
    r = _cli("report", str(out), cwd=other)
    assert r.returncode == 0, r.stderr
    assert (out / "report.html").read_bytes() == html
    # and it is the file's vehicle (k2 = 20 kN/m as written above), not the preset's 16 kN/m
    assert load_results(out).study.vehicle is not None and load_results(out).study.vehicle.k2 == 20000.0

    # a front.json without the copy's record (a folder of the older code) is refused, not read with
    # whatever file the path finds
    spoiled = tmp_path / "spoiled"
    shutil.copytree(out, spoiled)
    data = json.loads((spoiled / "front.json").read_text())
    del data["vehicle_file"]
    (spoiled / "front.json").write_text(json.dumps(data))
    (spoiled / "report.html").unlink()
    _one_line_exit_2(_cli("report", str(spoiled), cwd=other), "car.vehicle must be the folder's copy 'vehicle.toml'")
    assert not (spoiled / "report.html").exists()

    # an edited copy of the vehicle file is refused like an edited study copy: one line, nothing written
    (out / "vehicle.toml").write_text(VEHICLE.replace("20000.0", "21000.0"))
    (out / "report.html").unlink()
    _one_line_exit_2(_cli("report", str(out), cwd=other), "vehicle.toml sha256")
    assert not (out / "report.html").exists()


def test_study_naming_a_preset_keeps_its_byte_identical_copy(tmp_path: Path) -> None:
    preset_study = STUDY.replace('vehicle = "../cars/car.toml"   #', 'vehicle = "small-ev"   #')
    study = _project(tmp_path, preset_study)
    out = tmp_path / "out"
    (out).mkdir()
    (out / "vehicle.toml").write_text(VEHICLE)  # an older run's copy: must not outlive this run
    r = _cli("pareto", str(study), "--out", str(out), "--no-plot", "--no-report", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (out / "study.toml").read_bytes() == preset_study.encode()
    front = json.loads((out / "front.json").read_text())
    assert front["study_sha256"] == hashlib.sha256(preset_study.encode()).hexdigest()
    assert "vehicle_file" not in front and "study_source_sha256" not in front
    assert not (out / "vehicle.toml").exists()


def test_vehicle_path_that_cannot_be_renamed_in_the_copy_is_refused_before_any_work(tmp_path: Path) -> None:
    # a TOML escape (\u0063 = "c") spells the path so that the text holds no plain token to replace
    study = _project(tmp_path, STUDY.replace('vehicle = "../cars/car.toml"   #', 'vehicle = "../\\u0063ars/car.toml"   #'))
    out = tmp_path / "out"
    _one_line_exit_2(_cli("pareto", str(study), "--out", str(out), "--no-plot", cwd=tmp_path),
                     "car.vehicle must be written as a one-line TOML string", "'../cars/car.toml'")
    assert not out.exists()


def test_study_export_copies_the_vehicle_file_too(tmp_path: Path) -> None:
    optuna_study = STUDY.replace('method = "grid"', 'method = "optuna"') + "\n[optimizer.optuna]\ntrials = 20\nbatch = 10\n"
    study = _project(tmp_path, optuna_study)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    for action in ("create", "work"):
        r = _cli("study", action, str(study), cwd=run_dir)
        assert r.returncode == 0, (action, r.stderr)
    out = tmp_path / "exp"
    r = _cli("study", "export", str(study), "--out", str(out), cwd=run_dir)
    assert r.returncode == 0, r.stderr
    assert (out / "vehicle.toml").read_bytes() == VEHICLE.encode()
    assert 'vehicle = "vehicle.toml"' in (out / "study.toml").read_text()
    shutil.move(str(tmp_path / "proj"), str(tmp_path / "moved"))
    r = _cli("report", str(out), "--out", str(tmp_path / "again.html"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
