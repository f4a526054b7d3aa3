"""Studies with real mounts: [car.mount] tables and mount files in the study parser, the problem
fingerprint, the rubber-mount and inerter-mount studies, and a Kelvin–Voigt mount table that must
reproduce the default study's front exactly."""

from __future__ import annotations

import copy
import hashlib
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mounttune.cli import main
from mounttune.design.baselines import baseline_cars
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study, parse_study
from mounttune.errors import InputError
from mounttune.models.mounts import (
    GeneralisedMaxwell,
    InerterParallel,
    InerterSeries,
    KelvinVoigt,
    load_mount,
)
from mounttune.optimizers import optimize
from mounttune.optimizers.grid import GridSettings
from mounttune.optimizers.optuna import optuna_study_name
from mounttune.optimizers.pareto import hypervolume
from mounttune.review.results import load_results

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"
DEFAULT = STUDIES / "default.toml"
RUBBER_FILE = STUDIES / "data" / "rubber-mount.toml"
GM = {"layout": "generalised-maxwell", "k0": 30000.0, "c0": 10.0, "elements": [{"k": 5000.0, "c": 200.0}, {"k": 8000.0, "c": 40.0}]}


def base() -> dict:
    return tomllib.loads(DEFAULT.read_text("utf-8"))


def with_mount(mount: object, **car: object) -> dict:
    d = base()
    d["car"] = {**d["car"], **car, "mount": mount}
    return d


def _front(study, points: int = 30):
    problem = QuarterCarProblem(study)
    return problem, optimize(problem, "grid", GridSettings(points=points), study.seed, None)


# ----- parsing -----------------------------------------------------------------------------------
def test_mount_table_sets_the_layout_and_the_nominal_k3_c3() -> None:
    car = parse_study(with_mount(GM)).car
    assert car.mount == GeneralisedMaxwell(30000.0, ((5000.0, 200.0), (8000.0, 40.0)), 10.0)
    assert (car.k3, car.c3) == (30000.0, 250.0)  # k0 and c0 + Σc: the mount as written
    # the study's own k3/c3 win over the nominal values
    car = parse_study(with_mount(GM, k3=40000.0)).car
    assert (car.k3, car.c3) == (40000.0, 250.0)
    # layouts without nominal values keep the preset's k3, c3 (seed-low: 32 kN/m, 1000 N·s/m)
    car = parse_study(with_mount({"layout": "inerter-parallel", "b3": 7.5})).car
    assert car.mount == InerterParallel(7.5) and (car.k3, car.c3) == (32000.0, 1000.0)


def test_mount_file_is_relative_to_the_study_file(tmp_path: Path) -> None:
    (tmp_path / "mounts").mkdir()
    (tmp_path / "mounts" / "m.toml").write_text('layout = "inerter-series"\nb3 = 12.0\n')
    d = with_mount("mounts/m.toml")
    study_file = tmp_path / "s.toml"
    study = parse_study(d, path=study_file)
    assert study.car.mount == InerterSeries(12.0)
    with pytest.raises(InputError, match=r"^car.mount must name a readable mount file"):
        parse_study(d, path=tmp_path / "elsewhere" / "s.toml")


def test_the_fitted_rubber_file_in_the_rubber_study() -> None:
    study = load_study(STUDIES / "rubber-mount.toml")
    fitted = load_mount(RUBBER_FILE)
    assert isinstance(fitted, GeneralisedMaxwell) and len(fitted.elements) == 6
    assert study.car.mount == fitted
    assert study.car.k3 == fitted.k0 and study.car.c3 == pytest.approx(fitted.low_frequency_damping, rel=1e-15)
    assert study.variable_names == ("k3", "c3")


BAD = [
    ({"b3": 5.0}, "car.mount.layout must be one of"),
    ({"layout": "maxwell"}, "car.mount.layout must be one of"),
    ({"layout": "inerter-series"}, "car.mount.b3 must be given"),
    ({"layout": "inerter-series", "b3": 0.0}, "car.mount.b3 must be a finite number > 0"),
    ({"layout": "inerter-parallel", "b3": -1.0}, "car.mount.b3 must be a finite number >= 0"),
    ({"layout": "inerter-parallel", "b3": "heavy"}, "car.mount.b3 must be a number"),
    ({"layout": "kelvin-voigt", "k0": 1.0}, "car.mount.k0 must not be given for layout 'kelvin-voigt'"),
    ({**GM, "elements": [{"k": -1.0, "c": 2.0}]}, r"car.mount.elements\[0\].k must be a finite number > 0"),
    ({**GM, "elements": [{"k": 1.0}]}, r"car.mount.elements\[0\] must be a table"),
    ({"layout": "generalised-maxwell", "elements": []}, "car.mount.k0 must be given"),
    (42, "car.mount must be a .car.mount. table"),
    ("", "car.mount must be a .car.mount. table"),
]


@pytest.mark.parametrize("mount,match", BAD)
def test_bad_mount_tables_are_named(mount: object, match: str) -> None:
    with pytest.raises(InputError, match="^" + match) as info:
        parse_study(with_mount(mount))
    assert "\n" not in str(info.value)


def test_bad_mount_files_are_named(tmp_path: Path) -> None:
    (tmp_path / "bad.toml").write_text('layout = "generalised-maxwell"\nk0 = -5.0\nelements = [{ k = 1.0, c = 1.0 }]\n')
    (tmp_path / "broken.toml").write_text("layout = \n")
    with pytest.raises(InputError, match=r"^car.mount = 'bad.toml': mount.k0 must be a finite number > 0"):
        parse_study(with_mount("bad.toml"), path=tmp_path / "s.toml")
    with pytest.raises(InputError, match=r"^car.mount must name a valid TOML mount file"):
        parse_study(with_mount("broken.toml"), path=tmp_path / "s.toml")


def test_mount_only_on_a_suspended_motor_and_b3_only_with_an_inerter() -> None:
    d = with_mount({"layout": "inerter-series", "b3": 5.0}, motor="integral")
    d["variables"] = {"k2": {"low": 1e4, "high": 1e5}}
    d["baselines"] = {"include": ["integral"]}
    d["constraints"] = {}
    with pytest.raises(InputError, match="^car.mount must be given only for a suspended motor"):
        parse_study(d)
    # b3 is a design variable of an inerter layout, and of no other
    d = with_mount({"layout": "inerter-series", "b3": 5.0})
    d["variables"]["b3"] = {"low": 1.0, "high": 20.0}
    assert parse_study(d).variable_names == ("k3", "c3", "b3")
    d = base()
    d["variables"]["b3"] = {"low": 1.0, "high": 20.0}
    with pytest.raises(InputError, match=r"^variables key must be a parameter of the suspended motor \(m1, m2, k1, c1, k2, c2, m3, k3, c3\), got 'b3'$"):
        parse_study(d)
    # [car] b3: the study's own inertance, checked by the layout's rule and named as written
    assert parse_study(with_mount({"layout": "inerter-series", "b3": 5.0}, b3=8.0)).car.inertance == 8.0
    with pytest.raises(InputError, match=r"^car.b3 must be > 0 kg for the inerter-series mount .*, got 0.0$"):
        parse_study(with_mount({"layout": "inerter-series", "b3": 5.0}, b3=0.0))
    with pytest.raises(InputError, match=r"^car.b3 must be given only with an inerter mount layout"):
        parse_study(with_mount({"layout": "kelvin-voigt"}, b3=3.0))


def test_cli_b3_errors_are_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.toml"
    path.write_text(DEFAULT.read_text("utf-8").replace('motor = "suspended"', 'motor = "suspended"\nb3 = 4.0', 1))
    assert main(["pareto", str(path), "--out", str(tmp_path / "out"), "--no-plot", "--no-report"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mounttune: error: car.b3 must be given only with an inerter mount layout") and "\n" not in err
    assert not (tmp_path / "out").exists()
    assert main(["rms", "--motor", "suspended", "--mount", "inerter-series", "--b3", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mounttune: error: --b3 must be > 0 kg for the inerter-series mount") and "\n" not in err
    assert main(["rms", "--motor", "suspended", "--b3", "5"]) == 2
    assert capsys.readouterr().err.startswith("mounttune: error: --b3 must be used with an inerter mount")


def test_rms_b3_flag_is_the_car_b3(capsys: pytest.CaptureFixture[str]) -> None:
    """``rms --mount inerter-parallel --b3 6 --k3 40000 --c3 800`` against the hand-written M, C, K
    and scipy's Lyapunov solver of tests/test_mounts.py (not the package's own car)."""
    from tests.test_mounts import _inerter_parallel_by_hand

    assert main(["rms", "--motor", "suspended", "--mount", "inerter-parallel", "--b3", "6", "--k3", "40000", "--c3", "800", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = _inerter_parallel_by_hand(40000.0, 800.0, 6.0)
    assert out["contact_force"] ** 2 == pytest.approx(ref[0], rel=1e-10)
    assert out["motor_rattle"] ** 2 == pytest.approx(ref[2], rel=1e-10)
    assert main(["rms", "--motor", "suspended", "--mount", "inerter-parallel", "--b3", "6", "--json", "--detail"]) == 0
    detail = json.loads(capsys.readouterr().out)
    assert detail["mount"] == {"layout": "inerter-parallel", "b3": 6.0} and detail["params"]["b3"] == 6.0


B3_STUDY = STUDIES / "inerter-b3.toml"


@pytest.mark.parametrize("method, settings", [
    ("grid", {"points": 8}),
    ("ipopt", {"points": 6, "coarse": 8}),
    ("optuna", {"trials": 120, "batch": 40}),
    ("scipy", {"maxiter": 20, "popsize": 5, "weights": {"contact_force": 0.0015, "body_accel": 1.0}}),
])
def test_b3_study_runs_and_its_front_is_what_a_scalar_b3_mount_gives(method: str, settings: dict) -> None:
    """The b3-free study with each optimiser: a front within the bounds, every design beating the
    integral motor, and each front design's objectives and constraints equal to those of the same
    design built one by one with the *mount's own* scalar b3 (not the batched car b3), to 1e-10."""
    from mounttune.optimizers.contract import get_optimizer

    study = load_study(B3_STUDY)
    assert study.variable_names == ("k3", "c3", "b3")
    problem = QuarterCarProblem(study)
    opt = get_optimizer(method)
    front = optimize(problem, method, opt.settings.from_mapping(settings, f"optimizer.{method}"), study.seed, None)
    assert len(front) >= 1
    lo = np.array([v.low for v in study.variables])
    hi = np.array([v.high for v in study.variables])
    assert np.all(front.X >= lo * (1 - 1e-9)) and np.all(front.X <= hi * (1 + 1e-9))
    integral = problem.evaluate_baselines()["integral"].F[0]
    assert np.all(front.F < integral)
    for x, f, c in zip(front.X, front.F, front.C):
        car = study.car.with_(k3=x[0], c3=x[1], mount=InerterSeries(float(x[2])))
        ev = problem.evaluate_car(car)
        np.testing.assert_allclose(ev.F[0], f, rtol=1e-10)
        np.testing.assert_allclose(ev.C[0], c, rtol=1e-10)


def test_b3_study_at_20_kg_is_the_fixed_b3_study() -> None:
    """inerter-b3.toml with b3 = 20 kg evaluates exactly as inerter-mount.toml (b3 = 20 kg fixed)."""
    free = QuarterCarProblem(load_study(B3_STUDY))
    fixed = QuarterCarProblem(load_study(STUDIES / "inerter-mount.toml"))
    kc = np.array([[20000.0, 400.0], [32000.0, 1000.0], [60000.0, 700.0]])
    a = free.evaluate(np.column_stack([kc, np.full(3, 20.0)]))
    b = fixed.evaluate(kc)
    np.testing.assert_array_equal(a.F, b.F)
    np.testing.assert_array_equal(a.C, b.C)


def test_baseline_design_mount_is_parsed_and_named() -> None:
    d = with_mount(GM)
    d["baselines"]["designs"] = [{"name": "kv", "mount": {"layout": "kelvin-voigt"}, "k3": 30000.0, "c3": 500.0}]
    study = parse_study(d)
    car = baseline_cars(study)["kv"]
    assert car.mount == KelvinVoigt() and (car.k3, car.c3) == (30000.0, 500.0)
    d["baselines"]["designs"][0]["mount"] = {"layout": "inerter-series", "b3": -2.0}
    with pytest.raises(InputError, match=r"^baselines.designs\[0\].mount.b3 must be a finite number > 0"):
        parse_study(d)


def test_cli_bad_mount_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = DEFAULT.read_text("utf-8").replace('motor = "suspended"\n', 'motor = "suspended"\nmount = "nowhere.toml"\n', 1)
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["pareto", str(path), "--out", str(tmp_path / "out"), "--no-plot", "--no-report"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mounttune: error: car.mount must name a readable mount file") and "\n" not in err


# ----- fingerprint -------------------------------------------------------------------------------
# sha256 of QuarterCarProblem(load_study("studies/default.toml")).fingerprint() before studies took
# a mount (main at 1426b20): optuna study names (default-nsga2-58fa58f222) must not change
DEFAULT_FINGERPRINT_SHA256 = "58fa58f2222cc7b07c36cec3b1b595fdc4b7e84411a15e930ec74b1b965c7c5d"


def test_default_fingerprint_and_optuna_study_name_are_unchanged() -> None:
    problem = QuarterCarProblem(load_study(DEFAULT))
    assert hashlib.sha256(problem.fingerprint().encode()).hexdigest() == DEFAULT_FINGERPRINT_SHA256
    assert optuna_study_name(problem, "default", "nsga2") == "default-nsga2-58fa58f222"


def test_the_mount_enters_the_fingerprint() -> None:
    prints = {
        QuarterCarProblem(parse_study(d)).fingerprint()
        for d in (
            base(),
            with_mount({"layout": "kelvin-voigt"}),
            with_mount({"layout": "inerter-series", "b3": 5.0}),
            with_mount({"layout": "inerter-series", "b3": 6.0}),
            with_mount({"layout": "inerter-parallel", "b3": 5.0}),
            with_mount(GM),
        )
    }
    assert len(prints) == 6


# ----- fronts ------------------------------------------------------------------------------------
def test_kelvin_voigt_table_gives_exactly_the_default_front() -> None:
    _, default = _front(load_study(DEFAULT), points=40)
    _, kv = _front(parse_study(with_mount({"layout": "kelvin-voigt"})), points=40)
    assert len(kv) == len(default) > 5
    np.testing.assert_allclose(kv.X, default.X, rtol=1e-12, atol=0)
    np.testing.assert_allclose(kv.F, default.F, rtol=1e-12, atol=0)
    np.testing.assert_allclose(kv.C, default.C, rtol=1e-12, atol=0)


@pytest.mark.parametrize("name", ["rubber-mount", "inerter-mount"])
def test_mount_study_front_beats_the_integral_motor_and_not_the_kelvin_voigt_front(name: str) -> None:
    study = load_study(STUDIES / f"{name}.toml")
    assert study.car.mount is not None
    problem, front = _front(study, points=40)
    assert len(front) >= 2
    base_ev = problem.evaluate_baselines()
    integral = base_ev["integral"].F[0]
    assert np.all(front.F < integral, axis=1).all()  # every front design beats the integral motor
    hv = hypervolume(front.F, integral)
    _, kv = _front(load_study(DEFAULT), points=40)
    # the Kelvin–Voigt front on the same grid, against the same reference point, is better (the runs
    # in docs/mounts.md): neither mount reaches the free k3/c3 dashpot's trade-off in this car
    assert 0 < hv < hypervolume(kv.F, integral)
    # the study's Kelvin–Voigt baselines are the default problem's designs, evaluated exactly
    default_problem = QuarterCarProblem(load_study(DEFAULT))
    for b in study.baselines:
        if b.mount is not None:
            x = np.array([[b.values["k3"], b.values["c3"]]])
            np.testing.assert_allclose(base_ev[b.name].F[0], default_problem.evaluate(x).F[0], rtol=1e-12)


def test_rubber_study_through_the_cli_and_its_results_folder_reads_back(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["pareto", str(STUDIES / "rubber-mount.toml"), "--points", "30", "--out", str(out), "--json", "--no-plot", "--no-report"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["mount"] == load_mount(RUBBER_FILE).table()
    assert report["front"] and report["baselines"]["integral"]["dominated_by"] == len(report["front"])
    # study.toml names the mount file, which is not in the folder: the mount comes from front.json
    results = load_results(out)
    assert results.study.car.mount == load_mount(RUBBER_FILE)
    spoiled = json.loads((out / "front.json").read_text())
    del spoiled["mount"]
    (out / "front.json").write_text(json.dumps(spoiled))
    with pytest.raises(InputError, match="^car.mount must name a readable mount file"):
        load_results(out)


def test_rubber_study_nominal_baseline_is_the_fitted_mount() -> None:
    study = load_study(STUDIES / "rubber-mount.toml")
    problem = QuarterCarProblem(study)
    nominal = problem.evaluate_baselines()["nominal"].F[0]
    d = copy.deepcopy(base())
    car = parse_study(d).car.with_mount(load_mount(RUBBER_FILE))
    np.testing.assert_allclose(nominal, problem.evaluate_car(car).F[0], rtol=1e-12)
    # and it differs from the seed's Kelvin–Voigt mount (the rubber damps less at the motor mode)
    seed = QuarterCarProblem(load_study(DEFAULT)).evaluate_baselines()["nominal"].F[0]
    assert nominal[0] > seed[0] * 1.01


def test_inerter_b3_study_end_to_end_ends_at_the_kelvin_voigt_front(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``mounttune pareto studies/inerter-b3.toml`` (its IPOPT front): every design beats the integral
    motor, most designs put b3 at its upper bound (a large series inertance is the plain dashpot), and
    the hypervolume is within 0.5 % of the Kelvin–Voigt IPOPT front's (docs/mounts.md: +0.03 %)."""
    assert main(["pareto", str(B3_STUDY), "--out", str(tmp_path / "out"), "--json", "--no-report", "--no-plot"]) == 0
    report = json.loads(capsys.readouterr().out)
    study = load_study(B3_STUDY)
    F = np.array([[r[o] for o in study.objectives] for r in report["front"]])
    b3 = np.array([r["b3"] for r in report["front"]])
    integral = QuarterCarProblem(study).evaluate_baselines()["integral"].F[0]
    assert len(F) >= 20 and np.all(F < integral)
    assert np.mean(b3 > 0.99 * study.variables[2].high) > 0.5
    default = load_study(DEFAULT)
    kv_problem = QuarterCarProblem(default)
    kv = optimize(kv_problem, "ipopt", default.optimizer_settings("ipopt"), default.seed, None)
    assert hypervolume(F, integral) == pytest.approx(hypervolume(kv.F, integral), rel=5e-3)


def test_a_baseline_design_with_its_own_inerter_mount_keeps_its_own_b3() -> None:
    d = with_mount({"layout": "inerter-series", "b3": 5.0}, b3=8.0)
    d["baselines"]["designs"] = [{"name": "own", "mount": {"layout": "inerter-series", "b3": 3.0}, "k3": 30000.0, "c3": 500.0}]
    study = parse_study(d)
    assert study.car.inertance == 8.0
    assert baseline_cars(study)["own"].inertance == 3.0


def test_the_report_leaves_out_the_vehicle_runs_for_a_mount_the_vehicle_model_lacks() -> None:
    """The whole-vehicle model builds Kelvin–Voigt k3/c3 mounts only (models/vehicle.py)."""
    from mounttune.design.problem import QuarterCarProblem
    from mounttune.review.designs import ReviewedDesign
    from mounttune.review.evidence import _subjects

    study = load_study(B3_STUDY)
    designs = [ReviewedDesign("x", "baseline", None, {}, {}, {}, study.car.motor, car=study.car)]
    freq, runs = _subjects(study, QuarterCarProblem(study), designs, {})
    assert [s.label for s in freq] == ["x"] and runs == []


def test_an_explicit_parameter_car_keeps_the_mount_b3() -> None:
    """No preset: every seed parameter written in [car]; b3 unset there is the mount table's."""
    d = base()
    d["car"] = {"motor": "suspended", "m1": 30.0, "m2": 330.0, "m3": 20.0, "k1": 180000.0, "c1": 50.0,
                "k2": 16000.0, "c2": 1496.0, "k3": 32000.0, "c3": 1000.0, "mount": {"layout": "inerter-series", "b3": 5.0}}
    assert parse_study(d).car.inertance == 5.0
