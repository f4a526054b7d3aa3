"""Issue 13's fault table: bad inputs and file-system faults end in one line, exit 2, and change nothing.

Every CLI case runs in a fresh working directory holding a copy of ``studies/default.toml``, a prior
result set in ``results/default/`` and the fixture files below; the directory's content (names and
sha256 of every file) must be byte-for-byte the same afterwards. The cases marked ``SUBPROCESS`` run
the installed ``mounttune`` command (as users do); the others call :func:`mounttune.cli.main`
in-process, which is the same code without the ~0.7 s start-up. API cases assert the documented
:class:`~mounttune.errors.InputError` and its message.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mounttune.cli import main, one_line
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import check_seed, load_study, parse_study
from mounttune.errors import InputError, MounttuneError
from mounttune.models.quarter import preset
from mounttune.optimizers import optimize
from mounttune.optimizers.contract import Evaluation, Variable
from mounttune.optimizers.grid import GridSettings, check_grid_size, grid_designs
from mounttune.optimizers.ipopt import IpoptSettings
from mounttune.optimizers.scipy import ScipySettings
from mounttune.report.files import check_output_dir, check_output_file, write_set
from mounttune.road.profiles import MeasuredRoad
from mounttune.road.spectrum import RoadSpectrum

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"
EXE = Path(sys.executable).with_name("mounttune")
PRIOR = {"front.json": b'{"prior": true}\n', "front.csv": b"k3,c3\n1.0,2.0\n", "pareto.png": b"\x89PNG prior figure",
         "pareto.svg": b"<svg>prior figure</svg>"}


def _study_text(**replace: str) -> str:
    text = DEFAULT.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


INF_OBJECTIVE = {'objectives = ["contact_force", "body_accel"]': 'objectives = ["contact_force_total", "body_accel"]',
                 "weights = { contact_force = 0.0015, body_accel = 1.0 }": ""}
FIXTURES: dict[str, str] = {
    "afile": "a regular file where a folder is expected\n",
    "inf.toml": _study_text(**INF_OBJECTIVE),
    "inf_constraint.toml": _study_text(**{'metric = "suspension_travel"': 'metric = "wheel_accel"'}),
    "bigseed.toml": _study_text(**{"seed = 1": "seed = 4294967296"}),
    "negseed.toml": _study_text(**{"seed = 1": "seed = -5"}),
    "floatseed.toml": _study_text(**{"seed = 1": "seed = 1.5"}),
    "nul.toml": _study_text(**{'name = "default"': 'name = "a\\u0000b"'}),
    "long.toml": _study_text(**{'name = "default"': f'name = "{"x" * 300}"'}),
    "hugegrid.toml": _study_text(**{"points = 400 ": "points = 100000 "}),
    "scipyhuge.toml": _study_text(**{'method = "differential_evolution"': 'method = "differential_evolution"\nmaxiter = 1000000000'}),
    "ipopthuge.toml": _study_text(**{"[optimizer.ipopt]\npoints = 50": "[optimizer.ipopt]\npoints = 50\ncoarse = 100000"}),
    "badtoml.toml": "k3 = = 1\n",
    "v_k3zero.toml": '[vehicle]\npreset = "small-ev"\nk3 = 0\n',
    "v_field.toml": '[vehicle]\npreset = "small-ev"\nwheelbase = 2.5\n',
    "v_text.toml": '[vehicle]\npreset = "small-ev"\nk1 = "stiff"\n',
    "v_car.toml": '[vehicle]\npreset = "small-ev"\ncar = "seed-mid"\n',
    "short.csv": "distance,height\n0,0\n1,0\n",
    "letters.csv": "distance,height\n0,0\n\n1,0\nx,2\n",
    "back.csv": "distance,height\n0,0\n5,0\n5,0.1\n10,0\n",
    "nan.csv": "0,0\n5,nan\n10,0\n",
    "cols.csv": "0,0\n5,0,1\n10,0\n",
}


def snapshot(root: Path) -> dict[str, str]:
    """Every file and folder below ``root``: relative name → sha256 of the content (or 'dir')."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@pytest.fixture
def work(tmp_path: Path) -> Path:
    """A working directory as a user has it: the default study, a prior result set, fixture files."""
    (tmp_path / "studies").mkdir()
    shutil.copy(DEFAULT, tmp_path / "studies" / "default.toml")
    prior = tmp_path / "results" / "default"
    prior.mkdir(parents=True)
    for name, data in PRIOR.items():
        (prior / name).write_bytes(data)
    for name, text in FIXTURES.items():
        (tmp_path / name).write_text(text)
    return tmp_path


# ----- the table -------------------------------------------------------------------------------------
# (command line, text the one stderr line must contain); ids are the command lines
SUBPROCESS: list[tuple[str, str]] = [
    # 1. a study that never stops: rejected at load, for every optimiser (optuna would never finish)
    ("pareto inf.toml --optimizer optuna --trials 50", "objectives must be finite under the study's road"),
    ("pareto inf.toml --optimizer ipopt", "studies support only white-velocity roads today"),
    ("pareto inf_constraint.toml", "constraints.suspension_travel.metric must be finite under the study's road"),
    # 4. file-system faults: checked before any work
    ("pareto --points 5 --out afile", "--out must name a folder, not an existing file, got 'afile'"),
    ("pareto --points 5 --out afile/sub", "--out must be a folder path, but 'afile' is a file"),
    ("pareto --points 5 --out /proc/mounttune-x", "--out must be in a writable folder ('/proc'"),
    ("pareto nul.toml --points 5", "name must not contain control characters"),
    ("pareto long.toml --points 5", "name must be at most 255 bytes long"),
    ("response --plot a.xyz", "--plot must end in .png, .pdf, .svg, got 'a.xyz'"),
    ("response --plot afile/r.png", "--plot must be in a folder, but 'afile' is a file"),
    ("response --plot /proc/r.png", "--plot must be in a writable folder"),
    ("simulate --plot a.xyz", "--plot must end in .png, .pdf, .svg"),
    ("simulate --plot afile/x/t.png", "--plot must be a folder path, but 'afile' is a file"),
    # 5. seeds out of range: one rule for the study file and the flag
    ("pareto --points 5 --seed -5", "--seed must be an integer with 0 <= seed < 2**32, got -5"),
    ("pareto --optimizer scipy --seed 4294967296", "--seed must be an integer with 0 <= seed < 2**32"),
    ("pareto bigseed.toml --optimizer optuna --trials 2", "seed must be an integer with 0 <= seed < 2**32, got 4294967296"),
    # 7. unbounded sizes
    ("pareto --points 100000", "--points must be at most 3162 for 2 variables"),
    ("pareto hugegrid.toml", "optimizer.grid.points must be at most 3162 for 2 variables"),
    ("response --points 100000000", "--points must be an integer with 10 <= points <= 1000000"),
    # 9. messages that name what the user wrote, where
    ("rms --motor integral --k3 -1", "--k3 must be used with --motor suspended (the integral motor has no k3)"),
    ("rms --detail", "--detail must be used with --json"),
    ("response --plot r.png --no-plot", "--plot must not be combined with --no-plot"),
    ("simulate --vehicle v_k3zero.toml", "k3 in v_k3zero.toml must be a finite number in [1, 1e10] N/m, got 0.0"),
    ("simulate --vehicle v_k3zero.toml --k3 5000", "k3 in v_k3zero.toml must be a finite number in [1, 1e10] N/m, got 0.0"),
    ("simulate --from 50", "--from must be at most the simulated time 10 s"),
    ("simulate --road short.csv", "profile length of --road short.csv must be at least the wheelbase"),
    ("simulate --road letters.csv", "letters.csv line 5 must hold numbers"),
    ("pareto --optimizer optuna --trials 2 --storage sqlite:////nonexistent-dir/x/s.db", "--storage must be a reachable optuna storage"),
]

IN_PROCESS: list[tuple[str, str]] = [
    # pareto: study files, overrides, sizes, seeds
    ("pareto nope.toml", "study must be an existing TOML file"),
    ("pareto badtoml.toml", "study must be valid TOML"),
    ("pareto inf.toml --points 5", "objectives must be finite under the study's road"),
    ("pareto inf.toml --optimizer scipy", "(contact_force is the finite tyre spring force)"),
    ("pareto negseed.toml", "seed must be an integer with 0 <= seed < 2**32, got -5"),
    ("pareto floatseed.toml", "seed must be an integer with 0 <= seed < 2**32, got 1.5"),
    ("pareto --seed 4294967296 --points 5", "--seed must be an integer with 0 <= seed < 2**32"),
    ("pareto --seed 1.5", "argument --seed: invalid int value: '1.5'"),
    ("pareto --optimizer anneal", "--optimizer must be one of grid, ipopt, optuna, scipy"),
    ("pareto --points 1", "--points must be an integer >= 2, got 1"),
    ("pareto --points 3163", "--points must be at most 3162 for 2 variables"),
    ("pareto --optimizer ipopt --points 5000", "--points must be at most 1000 (one IPOPT solve per front point)"),
    ("pareto ipopthuge.toml --optimizer ipopt", "optimizer.ipopt.coarse must be at most 3162 for 2 variables"),
    ("pareto scipyhuge.toml --optimizer scipy", "optimizer.scipy.maxiter must keep (maxiter + 1)·popsize·variables at most"),
    ("pareto --trials 5", "--trials must be used with --optimizer optuna, got 5"),
    ("pareto --optimizer optuna --points 8", "--points must be used with --optimizer grid or ipopt, got 8"),
    ("pareto --optimizer optuna --trials 0", "--trials must be an integer >= 1, got 0"),
    ("pareto --points 5 --out results/default/front.json", "--out must name a folder, not an existing file"),
    ("pareto --points 5 --out results/default/front.json/x", "is a file"),
    ("pareto --points 5 --out " + "y" * 300, "--out must have path components of at most 255 bytes"),
    ("pareto --points 5 --colour red", "unrecognized arguments: --colour (see 'mounttune --help')"),
    # rms
    ("rms --road-class Z", "--road-class must be one of A, B, C, D, E, F, G, H, got 'Z'"),
    ("rms --motor hub", "--motor must be one of integral, detached, suspended, all, got 'hub'"),
    ("rms --car seed-mid", "--car must be one of seed-high, seed-low, consistent-high, consistent-low"),
    ("rms --motor detached --m3 5", "--m3 must be used with --motor suspended (the detached motor has no m3)"),
    ("rms --motor integral --motor detached --c3 10", "(the integral and detached motor has no c3)"),
    ("rms --k3 0", "--k3 must be a finite number in [1, 1e10] N/m, got 0.0"),
    ("rms --m1 -30", "--m1 must be a finite number in [0.001, 1e6] kg, got -30.0"),
    ("rms --c2 nan", "--c2 must be a finite number in [0, 1e8] N·s/m, got nan"),
    ("rms --k1 abc", "argument --k1: expected a number, got 'abc'"),
    ("rms --band 0.1 1 --iso-band", "--band must not be combined with --iso-band"),
    ("rms --detail --motor suspended", "--detail must be used with --json"),
    # response
    ("response --fmin 0", "--fmin must be a finite number > 0 Hz, got 0.0"),
    ("response --fmin 10 --fmax 5", "--fmin must be < --fmax (5.0 Hz), got 10.0"),
    ("response --amplitude -1", "--amplitude must be a finite number > 0 m, got -1.0"),
    ("response --points 5", "--points must be an integer with 10 <= points <= 1000000, got 5"),
    ("response --points 1000001", "--points must be an integer with 10 <= points <= 1000000, got 1000001"),
    ("response --plot results", "--plot must end in .png, .pdf, .svg, got 'results'"),
    ("response --plot studies/default.toml", "--plot must end in .png, .pdf, .svg"),
    ("response --no-plot --plot r.svg", "--plot must not be combined with --no-plot, got 'r.svg'"),
    ("response --motor integral --k3 1e4 --no-plot", "--k3 must be used with --motor suspended"),
    ("response --car nope --no-plot", "--car must be one of"),
    ("response --c3 -1 --no-plot", "--c3 must be a finite number in [0, 1e8] N·s/m, got -1.0"),
    # simulate
    ("simulate --speed 0", "--speed must be a finite number > 0 m/s, got 0.0"),
    ("simulate --dt -1", "--dt must be a finite number > 0 s, got -1.0"),
    ("simulate --duration 0", "--duration must be a finite number > 0 s, got 0.0"),
    ("simulate --from -1", "--from must be a finite number >= 0 s, got -1.0"),
    ("simulate --duration 2 --from 3", "--from must be at most the simulated time 2 s"),
    ("simulate --road bumpy", "--road must be jump, jump-left, sine10"),
    ("simulate --road nope.csv", "road file must exist, got 'nope.csv'"),
    ("simulate --road back.csv", "back.csv line 4 must have a distance greater than the previous row's 5 m (line 3)"),
    ("simulate --road nan.csv", "nan.csv line 2 must hold finite numbers (m), got '5,nan'"),
    ("simulate --road cols.csv", "cols.csv line 2 must have 2 columns (distance, height) or 3"),
    ("simulate --vehicle nope.toml", "vehicle file must exist, got 'nope.toml'"),
    ("simulate --vehicle small-suv", "--vehicle must be one of small-ev, decoupled, got 'small-suv'"),
    ("simulate --vehicle v_field.toml", "vehicle field in v_field.toml must be one of"),
    ("simulate --vehicle v_text.toml", "k1 in v_text.toml must be a number (N/m), got 'stiff'"),
    ("simulate --vehicle v_car.toml --car seed-low", "car in v_car.toml must be one of"),
    ("simulate --m1 40", "--m1 must not be given to simulate; set masses in a --vehicle file"),
    ("simulate --k3 nan", "--k3 must be a number, not NaN"),
    ("simulate --k2 -1", "--k2 must be a finite number in [1, 1e10] N/m, got -1.0"),
    ("simulate --motor integral --c3 100", "--c3 must be used with --motor suspended"),
    ("simulate --plot out", "--plot must end in .png, .pdf, .svg, got 'out'"),
    ("simulate --plot results/default", "--plot must end in .png, .pdf, .svg"),
    ("simulate --plot results/default/front.json/t.png", "--plot must be in a folder, but 'results/default/front.json' is a file"),
    # usage
    ("rms --speed", "argument --speed: expected one argument"),
    ("frobnicate", "argument command: invalid choice: 'frobnicate'"),
]


def _check(code: int, stderr: str, expected: str, before: dict[str, str], work: Path) -> None:
    assert code == 2, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("mounttune: error: ") and expected in lines[0], lines[0]
    assert "Traceback" not in stderr
    assert snapshot(work) == before, "the working directory changed"


@pytest.mark.parametrize("line, expected", SUBPROCESS, ids=[c for c, _ in SUBPROCESS])
def test_subprocess_fault(work: Path, line: str, expected: str) -> None:
    before = snapshot(work)
    cmd = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "mounttune.cli"]
    proc = subprocess.run(
        cmd + line.split(), cwd=work, capture_output=True, text=True, timeout=120, env=dict(os.environ, MPLBACKEND="Agg")
    )
    _check(proc.returncode, proc.stderr, expected, before, work)
    assert proc.stdout == ""


@pytest.mark.parametrize("line, expected", IN_PROCESS, ids=[c for c, _ in IN_PROCESS])
def test_in_process_fault(work: Path, line: str, expected: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(work)
    before = snapshot(work)
    code = main(line.split())
    captured = capsys.readouterr()
    _check(code, captured.err, expected, before, work)
    assert captured.out == ""


# ----- the Python API --------------------------------------------------------------------------------
def _study(**changes: Any) -> dict[str, Any]:
    import tomllib

    data = tomllib.loads(DEFAULT.read_text())
    for key, value in changes.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    return data


class _AllInf:
    """A toy problem whose objectives are infinite everywhere (no physics: the optimisers' own guard)."""

    variables = (Variable("a", 1.0, 10.0), Variable("b", 1.0, 10.0, "linear"))
    objectives = ("f1", "f2")
    constraint_names = ()
    limits = np.zeros(0)

    def evaluate(self, X: np.ndarray) -> Evaluation:
        X = np.atleast_2d(X)
        return Evaluation(np.full((X.shape[0], 2), np.inf), np.zeros((X.shape[0], 0)))

    def symbolic(self, x: Any) -> tuple[list[Any], list[Any]]:
        raise AssertionError("IPOPT must not start on an all-inf problem")


def _scipy_settings() -> dict[str, Any]:
    return {"method": "differential_evolution", "maxiter": 5, "popsize": 5}


API: list[tuple[str, Callable[[], object], str]] = [
    ("load_study missing", lambda: load_study("/nonexistent/study.toml"), "study must be an existing TOML file"),
    ("parse_study seed -1", lambda: parse_study(_study(seed=-1)), "seed must be an integer with 0 <= seed < 2**32, got -1"),
    ("parse_study seed 2**32", lambda: parse_study(_study(seed=2**32)), "seed must be an integer with 0 <= seed < 2**32"),
    ("parse_study seed True", lambda: parse_study(_study(seed=True)), "seed must be an integer with 0 <= seed < 2**32, got True"),
    ("parse_study name NUL", lambda: parse_study(_study(name="a\0b")), "name must not contain control characters"),
    ("parse_study name 300", lambda: parse_study(_study(name="n" * 300)), "name must be at most 255 bytes long"),
    ("parse_study name slash", lambda: parse_study(_study(name="a/b")), "name must be a non-empty name without path separators"),
    ("parse_study wheel_accel objective",
     lambda: parse_study(_study(objectives=["wheel_accel", "body_accel"], optimizer={"method": "grid"})),
     "objectives must be finite under the study's road"),
    ("check_seed -5", lambda: check_seed("--seed", -5), "--seed must be an integer with 0 <= seed < 2**32, got -5"),
    ("check_seed float", lambda: check_seed("seed", 3.0), "seed must be an integer with 0 <= seed < 2**32, got 3.0"),
    ("preset unknown", lambda: preset("seed-mid", "suspended"), "car must be one of"),
    ("preset bad k3", lambda: preset("seed-low", "suspended", k3=-1.0).validated(), "k3 must be a finite number in [1, 1e10] N/m"),
    ("RoadSpectrum.iso class", lambda: RoadSpectrum.iso("Z", 20.0), "road class must be one of"),
    ("RoadSpectrum.iso speed", lambda: RoadSpectrum.iso("C", -1.0), "speed must be a finite number in [0.001, 1000] m/s"),
    ("check_grid_size", lambda: check_grid_size(216, 3, "points"), "points must be at most 215 for 3 variables"),
    ("GridSettings.check_size", lambda: GridSettings(points=100000).check_size(2), "optimizer.grid.points must be at most 3162"),
    ("IpoptSettings.check_size", lambda: IpoptSettings(points=1001).check_size(2), "optimizer.ipopt.points must be at most 1000"),
    ("ScipySettings.check_size", lambda: ScipySettings(maxiter=10**9).check_size(2), "optimizer.scipy.maxiter must keep"),
    ("grid_designs", lambda: grid_designs(_AllInf(), 4000, "coarse"), "coarse must be at most 3162 for 2 variables"),
    ("optimize grid huge", lambda: optimize(QuarterCarProblem(load_study(DEFAULT)), "grid", {"points": 100000}),
     "optimizer.grid.points must be at most 3162"),
    ("optimize grid all-inf", lambda: optimize(_AllInf(), "grid", {"points": 3}), "objectives must be finite for at least one design"),
    ("optimize ipopt all-inf", lambda: optimize(_AllInf(), "ipopt", {"coarse": 3}), "every one of the 9 designs of the coarse 3**2 anchor grid gives inf or NaN"),
    ("optimize scipy all-inf", lambda: optimize(_AllInf(), "scipy", _scipy_settings()), "every one of the 10 designs of the first evaluation call"),
    ("optimize scipy local all-inf", lambda: optimize(_AllInf(), "scipy", {"method": "Powell"}), "designs of the start grid"),
    ("check_output_dir file", lambda: check_output_dir(DEFAULT, "out"), "out must name a folder, not an existing file"),
    ("check_output_dir NUL", lambda: check_output_dir("a\0b", "out"), "out must not contain a NUL byte"),
    ("check_output_file suffix", lambda: check_output_file("fig.jpeg", "plot"), "plot must end in .png, .pdf, .svg"),
    ("check_output_file /proc", lambda: check_output_file("/proc/x.png", "plot"), "plot must be in a writable folder ('/proc'"),
    ("MeasuredRoad arrays", lambda: MeasuredRoad(np.array([0.0, 1.0, 1.0]), np.zeros(3), np.zeros(3)), "got '1.0 after 1.0 at point 3'"),
]


@pytest.mark.parametrize("name, call, expected", API, ids=[a for a, _, _ in API])
def test_api_fault(name: str, call: Callable[[], object], expected: str) -> None:
    with pytest.raises(InputError) as info:
        call()
    assert expected in str(info.value)
    assert "\n" not in str(info.value)


def test_table_size() -> None:
    """Issue 13 asks for at least 80 cases, at least 25 of them through the installed command."""
    assert len(SUBPROCESS) >= 25 and len(SUBPROCESS) + len(IN_PROCESS) + len(API) >= 80


# ----- all-or-nothing result sets ----------------------------------------------------------------------
def _fail_on_second(exc: BaseException) -> dict[Path, Callable[[Path], object]]:
    def boom(tmp: Path) -> None:
        tmp.write_bytes(b"half")
        raise exc

    return {Path("front.json"): lambda tmp: tmp.write_bytes(b"new json"), Path("front.csv"): boom}


@pytest.mark.parametrize("exc", [OSError(28, "No space left on device"), KeyboardInterrupt()], ids=["ENOSPC", "SIGINT"])
def test_result_set_is_all_or_nothing(work: Path, exc: BaseException, monkeypatch: pytest.MonkeyPatch) -> None:
    """A later file that fails leaves the previous set whole and no temporary behind."""
    out = work / "results" / "default"
    monkeypatch.chdir(out)
    before = snapshot(work)
    expected = InputError if isinstance(exc, OSError) else KeyboardInterrupt
    with pytest.raises(expected) as info:
        write_set(_fail_on_second(exc), "--out")
    if expected is InputError:
        assert str(info.value) == "--out must be writable (No space left on device), got 'front.csv'"
    assert snapshot(work) == before


def test_result_set_into_new_folders_removes_them_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b"
    with pytest.raises(InputError):
        write_set({target / "f.txt": lambda tmp: (_ for _ in ()).throw(OSError(5, "Input/output error"))}, "--out")
    assert list(tmp_path.iterdir()) == []


def test_pareto_replaces_the_whole_set(work: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A run writes front.json, front.csv, pareto.svg anew and removes an older pareto.png it does not
    replace; --png writes both figures; with --no-plot the old figures go too."""
    monkeypatch.chdir(work)
    out = work / "results" / "default"
    inputs = ["candidates.npz", "study.toml"]  # what the report reads beside front.json, same set
    assert main(["pareto", "--points", "8"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(["decision.json", "front.csv", "front.json", "pareto.svg", "report.html", *inputs])
    assert all((out / n).read_bytes() != data for n, data in PRIOR.items() if n != "pareto.png")
    assert main(["pareto", "--points", "8", "--png", "--no-report"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(["decision.json", "front.csv", "front.json", "pareto.png", "pareto.svg", *inputs])
    assert (out / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["pareto", "--points", "8", "--no-plot", "--no-report"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(["decision.json", "front.csv", "front.json", *inputs])  # no stale report
    written = "results/default/front.json, results/default/decision.json, results/default/front.csv, results/default/study.toml, results/default/candidates.npz"
    assert f"wrote {written}\n" in capsys.readouterr().out


def test_unwritable_folder(work: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    if os.geteuid() == 0:
        pytest.skip("root ignores permission bits (the /proc cases cover unwritable folders)")
    locked = work / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        monkeypatch.chdir(work)
        before = snapshot(work)
        assert main(["pareto", "--points", "5", "--out", "locked/run"]) == 2
        err = capsys.readouterr().err
        assert "--out must be in a writable folder ('locked': Permission denied)" in err
        assert snapshot(work) == before
    finally:
        locked.chmod(0o700)


# ----- one line for every message ----------------------------------------------------------------------
def test_multiline_library_message_printed_on_one_line(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import mounttune.commands.rms as rms_command

    def explode(args: Any) -> int:
        raise MounttuneError("storage failed:\n(sqlite3.OperationalError) unable to open database file\n  (Background on this error)")

    monkeypatch.setattr(rms_command, "run", explode)
    assert main(["rms"]) == 2
    err = capsys.readouterr().err
    assert err == "mounttune: error: storage failed: (sqlite3.OperationalError) unable to open database file (Background on this error)\n"
    assert one_line("a\n\n  b\n") == "a b"


def test_stray_os_error_is_one_line_exit_2(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import mounttune.commands.rms as rms_command

    def refuse(args: Any) -> int:
        raise PermissionError(13, "Permission denied", "/somewhere/file")

    monkeypatch.setattr(rms_command, "run", refuse)
    assert main(["rms"]) == 2
    assert capsys.readouterr().err == "mounttune: error: /somewhere/file: Permission denied\n"


@pytest.mark.parametrize("message, attempts", [("unable to open database file", 1), ("database is locked", 3)])
def test_sqlite_refusal_is_final_but_its_lock_is_waited_for(monkeypatch: pytest.MonkeyPatch, message: str, attempts: int) -> None:
    """Found by the hostile-input audit: an SQLite file that cannot be opened took the 60 s retry
    window of a restarting database server to refuse. An SQLite file has no server: it is refused at
    the first attempt; only its lock (another worker writing) is retried — here it frees on the third."""
    import sqlalchemy.exc

    from mounttune.optimizers.optuna import storage as st

    calls = []

    def connect(url: str, *args: object) -> object:
        calls.append(url)
        if message == "unable to open database file" or len(calls) < 3:
            raise sqlalchemy.exc.OperationalError("connect", {}, Exception(message))
        raise KeyError("stop here: the storage answered")  # opened; the study lookup is the next step

    monkeypatch.setattr(st, "_rdb_storage", connect)
    monkeypatch.setattr(st.time, "sleep", lambda s: None)
    with pytest.raises(InputError):
        st.open_study("s", 2, storage="sqlite:////nonexistent-dir/x/s.db", create=False)
    assert len(calls) == attempts


# ===== issue 22 item 6 (faults-a): data mixed, something written although refused, slow refusals =====
# Each case failed before its fix: the mount cases were accepted (exit 0, the changed problem's
# trials added to the stored study's); the never-created and bad-journal cases exited 2 but left
# results/default/optuna.journal and/or optuna.journal.flock behind (the snapshot differed); the
# unreachable database was retried for the 60 s open window before it was refused.
RUBBER = ROOT / "studies" / "rubber-mount.toml"
INERTER = ROOT / "studies" / "inerter-mount.toml"


def _setup_mount_file_changed(work: Path) -> None:
    (work / "data").mkdir()
    shutil.copy(ROOT / "studies" / "data" / "rubber-mount.toml", work / "data" / "rubber-mount.toml")
    shutil.copy(RUBBER, work / "rubber.toml")
    assert main(["study", "create", "rubber.toml"]) == 0
    mount = work / "data" / "rubber-mount.toml"  # another rubber: k0 10 % stiffer
    mount.write_text(mount.read_text().replace("k0 = 34566.07294605124", "k0 = 38022.68"))


def _setup_mount_comment_changed(work: Path) -> None:
    _setup_mount_file_changed(work)
    mount = work / "data" / "rubber-mount.toml"  # the same numbers again, one comment added: still another file
    mount.write_text(mount.read_text().replace("k0 = 38022.68", "k0 = 34566.07294605124") + "# measured again\n")


def _setup_layout_changed(work: Path) -> None:
    shutil.copy(INERTER, work / "inerter.toml")
    assert main(["study", "create", "inerter.toml"]) == 0
    study = work / "inerter.toml"  # the same b3, the inerter beside the damper instead of in series
    study.write_text(study.read_text().replace('layout = "inerter-series"', 'layout = "inerter-parallel"'))


BUMP = "distance,height\n0,0\n5,0\n5.5,0.05\n6,0\n30,0\n"


def _setup_event_profile_changed(work: Path) -> None:
    (work / "bump.csv").write_text(BUMP)
    (work / "ev.toml").write_text(DEFAULT.read_text() + '\n[[events]]\nname = "bump"\nroad = "bump.csv"\nspeed = 20.0\n')
    assert main(["study", "create", "ev.toml"]) == 0
    (work / "bump.csv").write_text(BUMP.replace("5.5,0.05", "5.5,0.08"))  # a higher bump


def _setup_journal(content: bytes | None) -> Callable[[Path], None]:
    def setup(work: Path) -> None:
        journal = work / "results" / "default" / "optuna.journal"
        if content is None:
            journal.mkdir()
        else:
            journal.write_bytes(content)

    return setup


def _no_setup(work: Path) -> None:
    pass


UNREACHABLE_PG = "postgresql+psycopg2://postgres@127.0.0.1:1/postgres?connect_timeout=5"  # port 1: nobody listens
STORE_FAULTS: list[tuple[str, Callable[[Path], None], str, str]] = [
    # data lost or results silently mixed: every file a stored study reads is part of its definition
    ("mount file changed", _setup_mount_file_changed, "study work rubber.toml --total-trials 2",
     "car.mount must have the contents the stored study 'rubber-mount' was created with (sha256"),
    ("mount file changed, status", _setup_mount_file_changed, "study status rubber.toml", "car.mount must have the contents"),
    ("mount file changed, export", _setup_mount_file_changed, "study export rubber.toml", "got 'data/rubber-mount.toml'"),
    ("mount file comment", _setup_mount_comment_changed, "study work rubber.toml --total-trials 2", "car.mount must have the contents"),
    ("event profile changed", _setup_event_profile_changed, "study status ev.toml", "events[0].road must have the contents the stored study 'default'"),
    ("layout changed, same b3", _setup_layout_changed, "study work inerter.toml --total-trials 2", "these differ: mount (layout)"),
    # something written although refused
    ("never created: work", _no_setup, "study work studies/default.toml --total-trials 2", "optuna journal must hold the optuna study 'default'"),
    ("never created: status", _no_setup, "study status studies/default.toml", "optuna journal must hold the optuna study 'default'"),
    ("never created: export", _no_setup, "study export studies/default.toml", "optuna journal must hold the optuna study 'default'"),
    ("journal is a folder", _setup_journal(None), "study status studies/default.toml", "must be an optuna journal file, not a folder"),
    ("journal is garbage", _setup_journal(b"garbage\nmore garbage\n"), "study status studies/default.toml", "must be an undamaged optuna journal"),
    ("journal is one line of garbage", _setup_journal(b"garbage\n"), "study status studies/default.toml", "optuna journal must be an optuna journal (it holds no JSON record"),
    ("journal is garbage, no newline", _setup_journal(b"garbage"), "study work studies/default.toml", "it holds no JSON record"),
    ("journal is foreign JSON", _setup_journal(b'{"foo": 1}\n'), "study work studies/default.toml", "optuna journal must hold the optuna study"),
    # slow refusals: a database never reached is refused at its first refusal
    ("unreachable postgresql", _no_setup, f"study status studies/default.toml --storage {UNREACHABLE_PG}",
     "--storage must be a reachable optuna storage (OperationalError"),
    ("unreachable postgresql: work", _no_setup, f"study work studies/default.toml --storage {UNREACHABLE_PG}", "--storage must be a reachable optuna storage"),
]


@pytest.mark.parametrize("case, setup, line, expected", STORE_FAULTS, ids=[c for c, _, _, _ in STORE_FAULTS])
def test_stored_study_fault(work: Path, case: str, setup: Callable[[Path], None], line: str, expected: str,
                            monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from mounttune.optimizers.optuna import storage

    monkeypatch.chdir(work)
    setup(work)
    capsys.readouterr()
    before = snapshot(work)

    def no_wait(seconds: float) -> None:  # a refusal that waits to retry is the slow refusal of the audit
        raise AssertionError(f"waited {seconds:.2f} s to retry a storage that never answered")

    monkeypatch.setattr(storage.time, "sleep", no_wait)
    code = main(line.split())
    captured = capsys.readouterr()
    _check(code, captured.err, expected, before, work)
    assert captured.out == ""


@pytest.mark.parametrize("answered, attempts", [(False, 1), (True, 3)], ids=["never reached", "answered before"])
def test_refused_database_is_retried_only_if_it_answered_before(monkeypatch: pytest.MonkeyPatch, answered: bool, attempts: int) -> None:
    """A refused connection to a database this process never reached is refused at once (it took the
    60 s open window before); one that answered before (a server restarting under a running worker)
    is retried — here it answers on the third attempt."""
    import sqlalchemy.exc

    from mounttune.optimizers.optuna import storage as st

    url = "postgresql+psycopg2://postgres@127.0.0.1:1/answered" if answered else "postgresql+psycopg2://postgres@127.0.0.1:1/never"
    monkeypatch.setattr(st, "_ANSWERED", {url} if answered else set())
    calls = []

    def connect(u: str, *args: object) -> object:
        calls.append(u)
        if len(calls) < 3:
            raise sqlalchemy.exc.OperationalError("connect", {}, Exception("connection refused"))
        raise KeyError("stop here: the storage answered")

    monkeypatch.setattr(st, "_rdb_storage", connect)
    monkeypatch.setattr(st.time, "sleep", lambda s: None)
    with pytest.raises(InputError, match="reachable optuna storage" if not answered else "hold the optuna study"):
        st.open_study("s", 2, storage=url, create=False)
    assert len(calls) == attempts


def test_stale_temporaries_of_a_killed_writer_are_swept_by_the_next_run(work: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A ``pareto`` killed by SIGKILL or SIGTERM mid-write leaves ``.front.<pid>.tmp.json`` and the
    like in the results folder; the next run writing that set removes them (before: they stayed for
    good). Only our own names of the set's files, of a process that is no longer alive: a live
    process's temporary (pid 1), a name with another shape and a user's file stay."""
    import signal
    import textwrap

    monkeypatch.chdir(work)
    folder = work / "results" / "default"
    # a real writer killed mid-set: its temporaries of front.json and front.csv are left
    script = textwrap.dedent(f"""
        import os, signal
        from pathlib import Path
        from mounttune.report.files import write_set
        def die(tmp):
            os.kill(os.getpid(), signal.SIGKILL)
        folder = Path({str(folder)!r})
        write_set({{folder / "front.json": lambda t: t.write_text("half"), folder / "front.csv": lambda t: t.write_text("x"),
                    folder / "decision.json": die}}, "--out")
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    stale = sorted(p.name for p in folder.glob(".*.tmp.*"))
    assert len(stale) == 2 and all(n.startswith(".front.") for n in stale), stale  # front.json, front.csv (killed writing decision.json)
    kept = [folder / ".front.1.tmp.json", folder / ".front.x1.tmp.json", folder / "front.tmp.json", folder / ".notes.123456789.tmp.txt"]
    for p in kept:
        p.write_text("not a stale temporary of this set\n")
    assert main(["pareto", "--points", "5", "--no-plot"]) == 0
    capsys.readouterr()
    left = sorted(p.name for p in folder.glob("*tmp*"))
    assert left == sorted(p.name for p in kept), left


def test_a_study_records_every_file_it_reads_with_its_contents_sha256(tmp_path: Path) -> None:
    """The mount file, the vehicle file and an event's road profile, each with the field that names
    it as the study file writes it and the sha256 of its bytes (computed here with hashlib)."""
    (tmp_path / "bump.csv").write_text(BUMP)
    (tmp_path / "v.toml").write_text('[vehicle]\npreset = "small-ev"\n')
    vehicle = (ROOT / "studies" / "vehicle.toml").read_text()
    assert 'vehicle = "small-ev"' in vehicle
    (tmp_path / "veh.toml").write_text(vehicle.replace('vehicle = "small-ev"', 'vehicle = "v.toml"'))
    (tmp_path / "ev.toml").write_text(DEFAULT.read_text() + '\n[[events]]\nname = "bump"\nroad = "bump.csv"\nspeed = 20.0\n')

    def sha(p: Path) -> str:
        return hashlib.sha256(p.read_bytes()).hexdigest()

    got = {s: [(f.field, f.path, f.sha256) for f in load_study(p).inputs] for s, p in
           [("rubber", RUBBER), ("vehicle", tmp_path / "veh.toml"), ("event", tmp_path / "ev.toml"), ("default", DEFAULT)]}
    assert got == {
        "rubber": [("car.mount", "data/rubber-mount.toml", sha(ROOT / "studies" / "data" / "rubber-mount.toml"))],
        "vehicle": [("car.vehicle", "v.toml", sha(tmp_path / "v.toml"))],
        "event": [("events[0].road", "bump.csv", sha(tmp_path / "bump.csv"))],
        "default": [],
    }


# ===== issue 22 item 6, second half (faults-b): hangs, tracebacks, accepted though wrong, the API, flag names =====
# Every case below failed before its fix (seen by running this block against the code before it): a
# traceback, a run killed after minutes, a silent acceptance, a raw numpy error, or a message that
# named an internal field instead of the flag or key the user wrote.
def _many_designs(n: int) -> str:
    rows = "".join(f'[[designs]]\nname = "d{i}"\nmotor = "suspended"\nk3 = {20000 + 100 * i}\nc3 = 800.0\n' for i in range(n))
    return 'name = "many"\n' + rows


def _rubber_rows(n: int) -> str:
    f = np.geomspace(0.5, 500.0, n)
    return "frequency_hz,storage_n_per_m,loss_n_per_m\n" + "".join(f"{x!r},30000.0,{100.0 * x!r}\n" for x in f.tolist())


COMPARE = ROOT / "studies" / "compare.toml"
FIXTURES_B: dict[str, str] = {
    "many.toml": _many_designs(33),
    "rows.csv": _rubber_rows(100_001),
    "rubber.csv": (ROOT / "studies" / "data" / "rubber-mount.csv").read_text(),
    "seet.toml": '[vehicle]\npreset = "small-ev"\n[seet]\npreset = "driver"\n',
    "nonlin.toml": '[vehicle]\npreset = "small-ev"\n[non-linear]\nliftoff = true\n',
    "liftoff.toml": '[vehicle]\npreset = "small-ev"\n[nonlinear]\nlift_off = true\n',
    "seatkey.toml": '[vehicle]\npreset = "small-ev"\n[seat]\npreset = "driver"\nmas = 80.0\n',
    "profile.csv": "distance,height\n0,0\n10,0.01\n100,0\n",
    "m3bounds.toml": _study_text(**{"[variables.c3]": "[variables.m3]\nlow = 1e-4\nhigh = 40.0\n\n[variables.c3]"}),
    "carm3.toml": _study_text(**{"[car]": "[car]\nm3 = 1e9"}),
    "designk3.toml": COMPARE.read_text().replace("k3 = 32000.0", "k3 = 1e300", 1),
}


@pytest.fixture
def work_b(work: Path) -> Path:
    for name, text in FIXTURES_B.items():
        (work / name).write_text(text)
    return work


IN_PROCESS_B: list[tuple[str, str]] = [
    # hangs and unbounded work: a stated cap, checked before the work
    ("compare many.toml", "designs must hold at most 32 designs"),
    ("fit-mount rows.csv", "DATA.csv must hold at most 100000 data rows (average repeated measurements"),
    ("limits --weights 100000", "--weights must give at most 500 weight vectors for 2 objectives"),
    ("simulate --road iso:C --duration 4000 --nonlinear", "--duration must be at most 200 s, 200000 steps of --dt 0.001 s (with --nonlinear"),
    ("simulate --road iso:C --duration 5000 --out traces", "--duration must be at most 200 s, 200000 steps of --dt 0.001 s (with --out"),
    ("simulate --road iso:C --duration 2000 --dt 1e-4", "--duration must be at most 500 s, 5000000 steps of --dt 0.0001 s"),
    # tracebacks
    ("fit-mount rubber.csv --plot x.unknown", "--plot must end in .png, .pdf, .svg, got 'x.unknown'"),
    ("limits --budget 1e300", "--budget must be a finite RMS force in [0.001, 1e+08] N, got 1e+300"),
    # accepted though wrong
    ("simulate --vehicle seet.toml", "table in seet.toml must be one of [vehicle], [seat], [nonlinear] (did you mean 'seat'?), got '[seet]'"),
    ("rms --vehicle nonlin.toml", "(did you mean 'nonlinear'?), got '[non-linear]'"),
    ("simulate --vehicle liftoff.toml", "stop_progression, stop_rate (did you mean 'liftoff'?), got 'lift_off'"),
    ("simulate --vehicle seatkey.toml", "seat field in seatkey.toml must be one of preset, k, c, mass, x, y (did you mean 'mass'?)"),
    ("rms --tracks coherent", "--tracks must be used with --vehicle"),
    ("rms --seat driver", "--seat must be used with --vehicle"),
    ("simulate --road profile.csv --duration 50", "--duration must be at most 4.865 s, when the front wheels reach the end of --road profile.csv"),
    ("pareto m3bounds.toml --points 5", "variables.m3.low must be a finite number in [0.001, 1e6] kg, got 0.0001"),
    # messages that name the flag or key the user gave
    ("simulate --duration 0.001", "--duration must be at least 2 steps of --dt 0.001 s (0.002 s), got 0.001"),
    ("limits --c-min 1e9", "--c-min must keep --c-min (1e+09) <= the study's c3 high bound (10000) N·s/m"),
    ("limits --c-max 1e-9", "--c-max must keep the study's c3 low bound (10) <= --c-max (1e-09) N·s/m"),
    ("limits --points 100000", "--points must be at most 3162 for 2 variables"),
    ("limits --budget 1e-4", "--budget must be a finite RMS force in [0.001, 1e+08] N"),
    ("fit-mount rubber.csv --out /proc/mounttune-x.toml", "--out must be in a writable folder ('/proc'"),
    ("compare designk3.toml", "designs[2].k3 must be a finite number in [1, 1e10] N/m, got 1e+300"),
    ("pareto carm3.toml --points 5", "car.m3 must be a finite number in [0.001, 1e6] kg, got 1000000000.0"),
]


@pytest.mark.parametrize("line, expected", IN_PROCESS_B, ids=[c for c, _ in IN_PROCESS_B])
def test_in_process_fault_b(work_b: Path, line: str, expected: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(work_b)
    before = snapshot(work_b)
    code = main(line.split())
    captured = capsys.readouterr()
    _check(code, captured.err, expected, before, work_b)
    assert captured.out == ""


# ----- report on a tampered results folder: one line naming the JSON path -----------------------------
@pytest.fixture(scope="module")
def results_b(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("results-b") / "run"
    assert main(["pareto", str(DEFAULT), "--points", "30", "--out", str(out), "--no-plot", "--no-report"]) == 0
    return out


def _set(path: list[Any], value: Any) -> Callable[[dict[str, Any]], Any]:
    def change(data: dict[str, Any]) -> None:
        node: Any = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


def _drop(path: list[Any]) -> Callable[[dict[str, Any]], Any]:
    def change(data: dict[str, Any]) -> None:
        node: Any = data
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return change


def json_nest(depth: int) -> Any:
    value: Any = 1
    for _ in range(depth):
        value = {"a": value}
    return value


TAMPERED: list[tuple[str, Callable[[dict[str, Any]], Any], str]] = [
    ("constraints as a list", _set(["constraints"], ["rattle_space"]), "front.json: constraints must be an object keyed by name, got 'an array'"),
    ("a row without k3", _drop(["front", 3, "k3"]), "front.json: front[3].k3 must exist, got 'missing'"),
    ("a row as a list", _set(["front", 3], [1, 2]), "front.json: front[3] must be an object, got 'an array'"),
    ("a constraint value as text", _set(["front", 2, "constraints", "mount_sag"], "a"), "front.json: front[2].constraints.mount_sag must be a finite number or null, got 'a'"),
    ("provenance as a string", _set(["provenance"], "grid"), "front.json: provenance must be an object, got 'grid'"),
    ("provenance settings as a list", _set(["provenance", "settings"], [1]), "front.json: provenance.settings must be an object, got 'an array'"),
    ("evaluations as text", _set(["provenance", "evaluations"], "x"), "front.json: provenance.evaluations must be an integer >= 0, got 'x'"),
    ("hypervolume as text", _set(["hypervolume"], "big"), "front.json: hypervolume must be a finite number, got 'big'"),
    ("reference point too short", _set(["reference_point"], [1.0]), "front.json: reference_point must hold 2 values (one per objective)"),
    ("knee beyond the front", _set(["knee", "index"], 99), "front.json: knee.index must be an integer in [0, "),
    ("a baseline value as text", _set(["baselines", "nominal", "contact_force"], "x"), "front.json: baselines.nominal.contact_force must be a finite number or null, got 'x'"),
    ("a baseline without an objective", _drop(["baselines", "nominal", "body_accel"]), "front.json: baselines.nominal.body_accel must exist"),
    ("a constraint's max as text", _set(["constraints", "mount_sag", "max"], "x"), "front.json: constraints.mount_sag.max must be a finite number, got 'x'"),
    ("robust as a string", _set(["robust"], "x"), "front.json: robust must be an object, got 'x'"),
    ("deep nesting in a free table", _set(["provenance", "settings"], json_nest(40)), "front.json: provenance.settings"),
    ("deep nesting of the file", lambda d: '{"a":' * 100_000 + "1" + "}" * 100_000, "front.json must be valid JSON nested less deeply than Python's parser allows"),
]


def _tampered_folder(results: Path, target: Path, change: Callable[[dict[str, Any]], Any] | None = None, study: bytes | None = None) -> Path:
    import json

    shutil.copytree(results, target)
    data = json.loads((target / "front.json").read_text())
    replaced = change(data) if change is not None else None
    if study is not None:
        (target / "study.toml").write_bytes(study)
        data["study_sha256"] = hashlib.sha256(study).hexdigest()
    (target / "front.json").write_text(replaced if isinstance(replaced, str) else json.dumps(data))
    return target


@pytest.mark.parametrize("name, change, expected", TAMPERED, ids=[t[0] for t in TAMPERED])
def test_report_of_a_tampered_front_json(results_b: Path, tmp_path: Path, name: str, change: Callable[[dict[str, Any]], Any], expected: str,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    folder = _tampered_folder(results_b, tmp_path / "run", change)
    before = snapshot(tmp_path)
    code = main(["report", str(folder)])
    _check(code, capsys.readouterr().err, expected, before, tmp_path)


@pytest.mark.parametrize("study, expected", [(b"k3 = = 1\n", "study.toml must be valid TOML"),
                                             (DEFAULT.read_bytes().replace(b"Suspended", b"Suspend\xe9d"), "study.toml must be UTF-8 text")],
                         ids=["invalid TOML", "latin-1"])
def test_report_of_a_tampered_study_copy(results_b: Path, tmp_path: Path, study: bytes, expected: str, capsys: pytest.CaptureFixture[str]) -> None:
    """study.toml replaced and its sha256 in front.json updated to match: refused in one line."""
    folder = _tampered_folder(results_b, tmp_path / "run", study=study)
    before = snapshot(tmp_path)
    _check(main(["report", str(folder)]), capsys.readouterr().err, expected, before, tmp_path)


def test_untampered_results_pass_the_front_json_check(results_b: Path) -> None:
    """The check refuses nothing that pareto writes (the folder above, read back whole)."""
    from mounttune.review.results import load_results

    assert len(load_results(results_b).front) >= 5


# ----- study work: seeds and worker indices --------------------------------------------------------------
def test_study_work_seed_and_worker(work: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """--seed -1 and a huge --worker are refused before the storage opens; a seed near 2**32 with
    trials already stored (seed + trials beyond 2**32) runs: the sampler's seed wraps modulo 2**32."""
    monkeypatch.chdir(work)
    assert main(["study", "create", "studies/default.toml"]) == 0
    capsys.readouterr()
    before = snapshot(work)
    for flags, expected in ((["--seed", "-1"], "--seed must be an integer with 0 <= seed < 2**32, got -1"),
                            (["--worker", str(10**22)], "--worker must be an integer with 0 <= worker < 2**32, got 10000000000000000000000")):
        code = main(["study", "work", "studies/default.toml", "--total-trials", "2", *flags])
        _check(code, capsys.readouterr().err, expected, before, work)
    for total in ("2", "4"):  # the second run starts with 2 trials stored: seed + 2 >= 2**32
        assert main(["study", "work", "studies/default.toml", "--total-trials", total, "--seed", str(2**32 - 1)]) == 0
    assert "4 complete trials" in capsys.readouterr().out


# ----- matplotlib reads names as mathtext ------------------------------------------------------------------
def test_pareto_with_a_mathtext_baseline_name(work: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A baseline named `$\\foo$` (mathtext that does not parse) is drawn as written."""
    from mounttune.report.files import plain_text

    (work / "math.toml").write_text(_study_text(**{'name = "stiff mount"': 'name = "$\\\\foo$ mount"'}))
    monkeypatch.chdir(work)
    assert main(["pareto", "math.toml", "--points", "8", "--out", "o", "--no-report", "--png"]) == 0
    assert (work / "o" / "pareto.png").stat().st_size > 0
    assert "$\\foo$ mount" in (work / "o" / "pareto.svg").read_text(encoding="utf-8")  # the SVG figure: as written
    assert plain_text("$\\alpha$ and \\$5") == "\\$\\alpha\\$ and \\\\$5"


def test_a_failed_figure_keeps_the_older_folder(work: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A figure that fails to draw (as a bad mathtext name did) leaves the older results folder whole."""
    import mounttune.report.plots_pareto as plots

    def fail(*args: Any, **kwargs: Any) -> None:
        raise ValueError("Unknown symbol: \\foo")

    monkeypatch.setattr(plots, "plot_front", fail)
    monkeypatch.chdir(work)
    before = snapshot(work)
    with pytest.raises(ValueError):
        main(["pareto", "--points", "8", "--no-report", "--png"])
    assert snapshot(work) == before


# ----- fit-mount over many decades, CHROMIUM ---------------------------------------------------------------
def test_fit_mount_solver_failures_are_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """scipy's NNLS stopping at its iteration cap (it did over twelve decades) is an InputError."""
    import scipy.optimize

    from mounttune.models.mount_fit import MountData, fit_generalised_maxwell, synthetic_fractional_zener

    f = np.geomspace(0.5, 500.0, 40)
    k = synthetic_fractional_zener(f, 3e4, 1.5e5, 1e-3, 0.4)
    data = MountData.checked(f, k.real, k.imag, None, "synthetic")

    def stop(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("Maximum number of iterations reached.")

    monkeypatch.setattr(scipy.optimize, "nnls", stop)
    with pytest.raises(InputError, match=r"^fit must converge \(the non-negative least squares stopped after \d+ iterations"):
        fit_generalised_maxwell(data, 6, per_decade=6)


@pytest.mark.slow
def test_fit_mount_over_twelve_decades(tmp_path: Path) -> None:
    """A fractional Zener rubber sampled over 1e-6–1e6 Hz: a fit or a one-line refusal, no traceback (~15 s)."""
    from mounttune.models.mount_fit import synthetic_fractional_zener

    f = np.geomspace(1e-6, 1e6, 120)
    k = synthetic_fractional_zener(f, 3e4, 1.5e5, 1e-3, 0.4)
    path = tmp_path / "wide.csv"
    path.write_text("frequency_hz,storage_n_per_m,loss_n_per_m\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in zip(f.tolist(), k.real.tolist(), k.imag.tolist())))
    from contextlib import redirect_stderr, redirect_stdout
    from io import StringIO

    err = StringIO()
    with redirect_stdout(StringIO()), redirect_stderr(err):
        code = main(["fit-mount", str(path), "--json"])
    assert code in (0, 2) and "Traceback" not in err.getvalue() and err.getvalue().count("\n") == (0 if code == 0 else 1)


def test_chromium_named_but_missing_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    """MOUNTTUNE_CHROMIUM naming a missing file is refused, never replaced by another browser on PATH."""
    from mounttune.report.pdf import BrowserMissing, find_chromium

    monkeypatch.setenv("MOUNTTUNE_CHROMIUM", "/nonexistent/chromium")
    monkeypatch.setattr(shutil, "which", lambda name: None if name == "/nonexistent/chromium" else f"/usr/bin/{name}")
    with pytest.raises(BrowserMissing, match=r"^MOUNTTUNE_CHROMIUM must name an executable Chromium .*got '/nonexistent/chromium'$"):
        find_chromium()


# ----- the Python API: one check at the public entry, the package's error ------------------------------
def _rms_of(**params: Any) -> object:
    from mounttune.metrics.rms import rms

    return rms(preset("seed-low", "suspended", **params), RoadSpectrum.iso("C", 20.0), ["contact_force"])


def _evaluate(X: Any) -> object:
    return QuarterCarProblem(load_study(DEFAULT)).evaluate(X)


API_B: list[tuple[str, Callable[[], object], str]] = [
    ("rms empty array", lambda: _rms_of(k3=np.array([])), "car.k3 must hold at least one design, got 'an empty array'"),
    ("rms mismatched shapes", lambda: _rms_of(k3=np.array([1e4, 2e4]), c3=np.array([1.0, 2.0, 3.0])),
     "car must have parameters whose shapes broadcast to one batch of designs, got 'k3 (2,), c3 (3,)'"),
    ("rms string", lambda: _rms_of(k3="stiff"), "car.k3 must be a number or an array of real numbers (SI units), got 'stiff'"),
    ("rms complex", lambda: _rms_of(k3=np.array([1e4 + 1j])), "car.k3 must be a number or an array of real numbers (SI units), got (10000+1j)"),
    ("rms None", lambda: _rms_of(c3=None), "car.c3 must be a number or an array of real numbers (SI units), got None"),
    ("rms spectrum None", lambda: __import__("mounttune.metrics.rms", fromlist=["rms"]).rms(preset("seed-low", "suspended"), None),
     "spectrum must be a RoadSpectrum"),
    ("rms outputs one string", lambda: __import__("mounttune.metrics.rms", fromlist=["rms"]).rms(preset("seed-low", "suspended"), RoadSpectrum.iso("C", 20.0), "contact_force"),
     "outputs must be a sequence of output names, not one string"),
    ("frequency_response mismatched shapes",
     lambda: __import__("mounttune.metrics.response", fromlist=["frequency_response"]).frequency_response(
         preset("seed-low", "suspended", k3=np.array([1e4, 2e4]), c3=np.array([1.0, 2.0, 3.0]))),
     "car must have parameters whose shapes broadcast"),
    ("evaluate three columns", lambda: _evaluate(np.full((3, 3), 1e3)), "X must have shape (n, 2), one column per design variable (k3, c3), got 'shape (3, 3)'"),
    ("evaluate one column", lambda: _evaluate(np.full((3, 1), 1e3)), "got 'shape (3, 1)'"),
    ("evaluate complex", lambda: _evaluate(np.array([[1e4, 1j]])), "X must hold real numbers"),
    ("evaluate text", lambda: _evaluate("x"), "X must be an array of designs (n, 2): columns k3, c3, got 'x'"),
]


@pytest.mark.parametrize("name, call, expected", API_B, ids=[a for a, _, _ in API_B])
def test_api_fault_b(name: str, call: Callable[[], object], expected: str) -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a ComplexWarning is not an answer either
        with pytest.raises(InputError) as info:
            call()
    assert expected in str(info.value)
    assert "\n" not in str(info.value)


def test_api_plain_lists_and_arrays_still_work() -> None:
    """The check refuses no valid batch: a plain list, a 2-D array and a scalar give the values of numpy arrays."""
    from mounttune.metrics.rms import rms

    spectrum = RoadSpectrum.iso("C", 20.0)
    as_list = rms(preset("seed-low", "suspended", k3=[2e4, 3.2e4]), spectrum, ["contact_force"]).values["contact_force"]
    as_array = rms(preset("seed-low", "suspended", k3=np.array([[2e4, 3.2e4]])), spectrum, ["contact_force"]).values["contact_force"]
    alone = rms(preset("seed-low", "suspended", k3=3.2e4), spectrum, ["contact_force"]).values["contact_force"]
    assert as_list.shape == (2,) and as_array.shape == (1, 2)
    np.testing.assert_array_equal(as_list, as_array[0])
    assert as_list[1] == pytest.approx(float(alone), rel=1e-12)
    assert _evaluate([[3.2e4, 1000.0]]).F.shape == (1, 2)
