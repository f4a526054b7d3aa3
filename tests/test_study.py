"""Study files: the default study, operating points, and bad input rejected with one clear message."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mounttune.design.baselines import baseline_cars
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study, parse_study
from mounttune.errors import InputError
from mounttune.metrics.rms import rms
from mounttune.models.quarter import G, preset
from mounttune.road.spectrum import RoadSpectrum

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"


def base() -> dict:
    return tomllib.loads(DEFAULT.read_text())


def test_packaged_default_is_the_repository_default(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Away from a studies/ folder `mounttune pareto` runs the packaged default: the repository's own file (one copy)."""
    from mounttune.commands.pareto import default_study_path

    monkeypatch.chdir(tmp_path)
    packaged = default_study_path()
    assert packaged.samefile(ROOT / "src" / "mounttune" / "studies" / "default.toml")
    assert packaged.read_bytes() == DEFAULT.read_bytes()


def test_default_study_contents() -> None:
    s = load_study(DEFAULT)
    assert s.name == "default" and s.car.motor == "suspended"
    assert s.objectives == ("contact_force", "body_accel")
    assert s.variable_names == ("k3", "c3")
    assert (s.road[0].road_class, s.road[0].speed) == ("C", 20.0)
    # the seed-low car per quarter.py: m1 = 30, m2 = 330, m3 = 20 kg; k1 = 180 kN/m, k2 = 16 kN/m
    assert s.fixed_params == {"m1": 30.0, "m2": 330.0, "k1": 180000.0, "c1": 50.0, "k2": 16000.0, "c2": 1496.0, "m3": 20.0}


def test_optimizer_settings_are_typed_with_the_file_over_the_defaults() -> None:
    """studies/default.toml sets grid points 400, ipopt points 50, optuna trials/sampler/batch and
    scipy weights; the rest are the settings classes' defaults."""
    from mounttune.optimizers.grid import GridSettings
    from mounttune.optimizers.ipopt import IpoptSettings
    from mounttune.optimizers.optuna import OptunaSettings
    from mounttune.optimizers.scipy import ScipySettings

    s = load_study(DEFAULT)
    assert s.optimizer_settings() == GridSettings(points=400)
    assert s.optimizer_settings("ipopt") == IpoptSettings(points=50, tol=1e-10, max_iter=300, coarse=40)
    assert s.optimizer_settings("optuna") == OptunaSettings(trials=2000, sampler="nsga2", population=50, batch=50)
    assert s.optimizer_settings("scipy") == ScipySettings(weights={"contact_force": 0.0015, "body_accel": 1.0})
    d = base()
    del d["optimizer"]
    assert parse_study(d).optimizer_settings("grid") == GridSettings()


def test_problem_matches_metrics_rms() -> None:
    """Objectives and constraints equal metrics.rms and the sag formula for the same designs."""
    s = load_study(DEFAULT)
    p = QuarterCarProblem(s)
    X = np.array([[32000.0, 1000.0], [1e5, 300.0]])
    ev = p.evaluate(X)
    car = preset("seed-low", "suspended", k3=X[:, 0], c3=X[:, 1])
    r = rms(car, RoadSpectrum.iso("C", 20.0), outputs=["contact_force", "body_accel", "motor_rattle", "suspension_travel"])
    # same exact H2 path: agreement to rounding (1e-12 relative)
    np.testing.assert_allclose(ev.F[:, 0], r.values["contact_force"], rtol=1e-12)
    np.testing.assert_allclose(ev.F[:, 1], r.values["body_accel"], rtol=1e-12)
    names = [c.name for c in s.constraints]
    np.testing.assert_allclose(ev.C[:, names.index("rattle_space")], 3 * r.values["motor_rattle"], rtol=1e-12)
    np.testing.assert_allclose(ev.C[:, names.index("mount_sag")], 20.0 * G / X[:, 0], rtol=1e-15)
    np.testing.assert_allclose(ev.C[:, names.index("road_holding")], r.values["contact_force"] / r.static_load, rtol=1e-12)


def test_operating_points_weighted_mean_square() -> None:
    """Objective = sqrt(Σ w σ² / Σ w); constraints hold at the worst point. Reference: metrics.rms per point."""
    d = base()
    d["road"] = {"points": [{"class": "B", "speed": 10.0, "weight": 1.0}, {"class": "D", "speed": 30.0, "weight": 3.0}]}
    p = QuarterCarProblem(parse_study(d))
    X = np.array([[40000.0, 800.0]])
    ev = p.evaluate(X)
    car = preset("seed-low", "suspended", k3=40000.0, c3=800.0)
    rb = rms(car, RoadSpectrum.iso("B", 10.0), outputs=["contact_force", "motor_rattle"]).values
    rd = rms(car, RoadSpectrum.iso("D", 30.0), outputs=["contact_force", "motor_rattle"]).values
    expect = np.sqrt((1 * rb["contact_force"] ** 2 + 3 * rd["contact_force"] ** 2) / 4)
    assert ev.F[0, 0] == pytest.approx(expect, rel=1e-12)
    i = [c.name for c in p.study.constraints].index("rattle_space")
    assert ev.C[0, i] == pytest.approx(3 * max(rb["motor_rattle"], rd["motor_rattle"]), rel=1e-12)


def test_unstable_designs_give_inf_not_an_exception() -> None:
    d = base()
    d["car"] = {"preset": "seed-low", "motor": "suspended", "c1": 0.0, "c2": 0.0}
    d["variables"]["c3"] = {"low": 0.0, "high": 10.0, "scale": "linear"}
    p = QuarterCarProblem(parse_study(d))
    ev = p.evaluate(np.array([[3e4, 0.0], [3e4, 5.0]]))  # no damping anywhere: marginally stable
    assert np.isinf(ev.F[0]).all() and np.isfinite(ev.F[1]).all()


def test_baselines_are_mass_consistent() -> None:
    s = load_study(DEFAULT)
    cars = baseline_cars(s)
    assert cars["integral"].motor == "integral" and cars["integral"].m1 == 50.0 and cars["integral"].m2 == 330.0
    assert cars["detached"].m1 == 30.0 and cars["detached"].m2 == 350.0
    assert (cars["nominal"].k3, cars["nominal"].c3) == (32000.0, 1000.0)
    assert (cars["stiff mount"].k3, cars["stiff mount"].c3) == (2e5, 2000.0)


def test_explicit_car_parameters() -> None:
    d = base()
    d["car"] = {"motor": "suspended", "m1": 30, "m2": 330, "m3": 20, "k1": 180000, "c1": 50, "k2": 16000, "c2": 1496, "k3": 32000, "c3": 1000}
    assert parse_study(d).fixed_params == load_study(DEFAULT).fixed_params


def _mut(path: list, value: object, delete: bool = False) -> dict:
    d = copy.deepcopy(base())
    t = d
    for k in path[:-1]:
        t = t[k]
    if delete:
        del t[path[-1]]
    else:
        t[path[-1]] = value
    return d


BAD = [
    (["colour"], "red", r"study key must be one of .* got 'colour'"),
    (["car", "prest"], "seed-low", r"car key must be one of"),
    (["car", "preset"], "seed-mid", r"car.preset must be one of"),
    (["car", "motor"], "hub", r"car.motor must be one of"),
    (["car", "k1"], "stiff", r"car.k1 must be a number"),
    (["car", "k1"], -5.0, r"car.k1 must be a number > 0"),
    (["road", "class"], "Z", r"road.class must be one of A, B"),
    (["road", "speed"], 0.0, r"road.speed must be a number > 0"),
    (["road", "speed"], "fast", r"road.speed must be a number"),
    (["objectives"], ["comfort"], r"objectives must be one of .*got 'comfort'"),
    (["objectives"], [], r"objectives must be a non-empty list"),
    (["constraints", "rattle_space", "metric"], "rattle", r"constraints.rattle_space.metric must be one of"),
    (["constraints", "rattle_space", "max"], -1.0, r"constraints.rattle_space.max must be a number > 0"),
    (["constraints", "rattle_space", "limit"], 1.0, r"constraints.rattle_space key must be one of"),
    (["variables", "k3", "low"], 6e5, r"variables.k3 must have low < high, got 'low=600000, high=500000'"),
    (["variables", "k3", "scale"], "ln", r"variables.k3.scale must be log or linear"),
    (["variables", "m2"], {"low": 1, "high": 2}, r"variables key must be one of k3, c3"),
    (["variables", "k3", "low"], "1e3", r"variables.k3.low must be a number"),
    (["optimizer", "method"], "anneal", r"optimizer.method must be one of grid, ipopt, optuna, scipy"),
    (["optimizer", "grid", "points"], 1.5, r"optimizer.grid.points must be an integer"),
    (["optimizer", "grid", "pts"], 10, r"optimizer.grid key must be one of points"),
    (["optimizer", "optuna", "sampler"], "cmaes", r"optimizer.optuna.sampler must be one of nsga2, tpe, gp"),
    (["optimizer", "scipy"], {"objective": "mount_force"}, r"optimizer.scipy.objective must be one of the study's objectives"),
    (["optimizer", "scipy", "weights"], {"mount_force": 1.0}, r"optimizer.scipy.weights key must be one of the study's objectives: contact_force, body_accel"),
    (["optimizer", "scipy", "objective"], "body_accel", r"optimizer.scipy must give one of objective or weights"),
    (["optimizer", "ipopt", "points"], 1, r"optimizer.ipopt.points must be an integer >= 2, got 1"),
    (["optimizer", "ipopt", "tol"], 0.0, r"optimizer.ipopt.tol must be a number > 0"),
    (["optimizer", "optuna", "storage"], 5, r"optimizer.optuna.storage must be a string"),
    (["optimizer", "optuna"], "fast", r"optimizer.optuna must be a table"),
    (["baselines", "include"], ["hub"], r"baselines.include must be one of integral, detached, nominal"),
    (["seed"], -1, r"seed must be an integer with 0 <= seed < 2\*\*32"),
    (["seed"], 2**32, r"seed must be an integer with 0 <= seed < 2\*\*32"),
    (["seed"], True, r"seed must be an integer"),
]


@pytest.mark.parametrize("path,value,match", BAD, ids=[".".join(b[0]) + "=" + repr(b[1]) for b in BAD])
def test_bad_studies_rejected(path: list, value: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        parse_study(_mut(path, value))


def test_variable_not_in_structure() -> None:
    d = base()
    d["car"]["motor"] = "integral"
    d["objectives"] = ["contact_force"]
    d["constraints"] = {}
    with pytest.raises(InputError, match=r"variables key must be a parameter of the integral motor"):
        parse_study(d)


def test_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"study must be an existing TOML file"):
        load_study(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed\n")
    with pytest.raises(InputError, match=r"study must be valid TOML"):
        load_study(bad)


def test_reference_point_may_name_a_baseline() -> None:
    base = {"car": {"preset": "seed-low", "motor": "suspended"}, "variables": {"k3": {"low": 1e4, "high": 1e5}}}
    assert parse_study(base | {"reference_point": "integral"}).reference_point == "integral"
    assert parse_study(base | {"reference_point": [700.0, 1.2]}).reference_point == (700.0, 1.2)
    with pytest.raises(InputError, match="reference_point must name one of the study's baselines"):
        parse_study(base | {"reference_point": "ideal"})
    with pytest.raises(InputError, match="reference_point must be a list of 2 numbers"):
        parse_study(base | {"reference_point": [1.0]})


def test_two_dof_study_cannot_name_the_other_structure_as_baseline() -> None:
    # a detached car lumps the motor into m2: the integral motor (m1 + motor) cannot be formed
    base = {"car": {"preset": "seed-low", "motor": "detached"}, "variables": {"k2": {"low": 1e4, "high": 4e4}}}
    with pytest.raises(InputError, match=r"baselines.include must be detached or nominal .*got 'integral'"):
        parse_study(base | {"baselines": {"include": ["integral"]}})
    study = parse_study(base)  # default baselines: the car's own structure only
    assert [b.kind for b in study.baselines] == ["detached"]
