"""Many workers on one optuna study, and the faults they must survive (issue 9).

Journal store (the default): a run killed with SIGKILL or SIGTERM and rerun at once; two runs started
together; a live worker's in-flight trials left alone and a dead one's failed and retried; a journal
with a cut last record repaired; a study whose every design fails stops. PostgreSQL: the same where
it applies, workers started together on a fresh database, a worker killed and a server restarted
mid-study.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.errors import InputError
from mounttune.optimizers import optimize
from mounttune.optimizers.contract import Evaluation, Variable

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"
EXE = Path(sys.executable).parent / "mounttune"
CMD = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "mounttune.cli"]
ENV = dict(os.environ, MPLBACKEND="Agg")


def pareto(out: Path, trials: int, *extra: str) -> list[str]:
    return CMD + ["pareto", str(DEFAULT), "--optimizer", "optuna", "--trials", str(trials), "--out", str(out), "--no-plot", "--json", *extra]


def states(journal: Path) -> dict[str, int]:
    """Trial states of the (only) study of a journal, read with optuna's own journal reader."""
    import optuna

    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    (summary,) = optuna.get_all_study_summaries(storage)
    study = optuna.load_study(study_name=summary.study_name, storage=storage)
    out: dict[str, int] = {}
    numbers = [t.number for t in study.get_trials(deepcopy=False)]
    assert len(numbers) == len(set(numbers)), "duplicate trial numbers"
    for t in study.get_trials(deepcopy=False):
        out[t.state.name] = out.get(t.state.name, 0) + 1
    return out


def wait_for(predicate: Any, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def journal_records(journal: Path) -> int:
    try:
        return journal.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


# ----- the journal store survives faults -------------------------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killed_run_reruns_at_once_to_the_total(tmp_path: Path, sig: signal.Signals) -> None:
    """Killed mid-run (SIGKILL: no clean-up at all; SIGTERM: handled like Ctrl-C), a rerun is not
    blocked by any lock and ends with exactly the study's total; SIGTERM leaves no trial RUNNING."""
    journal = tmp_path / "optuna.journal"
    proc = subprocess.Popen(pareto(tmp_path, 100000), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        wait_for(lambda: journal_records(journal) > 800, 60, "the first run to store trials")
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode in (130, 143), err
        assert err.strip().splitlines() == ["mounttune: interrupted"] and "Traceback" not in err
        assert states(journal).get("RUNNING", 0) == 0  # its batch was closed
    before = states(journal)
    total = before.get("COMPLETE", 0) + 60
    t0 = time.monotonic()
    rerun = subprocess.run(pareto(tmp_path, total), capture_output=True, text=True, env=ENV, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    after = states(journal)
    assert after["COMPLETE"] == total and after.get("RUNNING", 0) == 0
    assert json.loads(rerun.stdout)["provenance"]["evaluations"] == total
    assert time.monotonic() - t0 < 120  # bounded by the timeout above; typically ~3 s


def test_stale_optuna_symlink_lock_does_not_block(tmp_path: Path) -> None:
    """The lock optuna's default journal lock leaves after SIGKILL (a symlink with a relative target
    that points nowhere) once made every rerun spin forever; it is ignored and cleared now."""
    (tmp_path / "optuna.journal.lock").symlink_to("results/default/optuna.journal")
    p = subprocess.run(pareto(tmp_path, 40), capture_output=True, text=True, env=ENV, timeout=60)
    assert p.returncode == 0, p.stderr
    assert not (tmp_path / "optuna.journal.lock").is_symlink()
    assert states(tmp_path / "optuna.journal")["COMPLETE"] == 40


def test_two_runs_started_together_end_with_the_total(tmp_path: Path) -> None:
    """``trials`` is the study's total: two runs at once end with 300, not 600 (overshoot at most
    one batch of the other run: 50), and neither fails the other's in-flight trials."""
    procs = [subprocess.Popen(pareto(tmp_path, 300), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV) for _ in range(2)]
    outs = [p.communicate(timeout=180) for p in procs]
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err
    s = states(tmp_path / "optuna.journal")
    assert 300 <= s["COMPLETE"] <= 350, s
    assert s.get("RUNNING", 0) == 0 and s.get("FAIL", 0) == 0, s


def test_second_run_started_later_leaves_the_first_alone(tmp_path: Path) -> None:
    """Started while the first runs, the second must not fail its in-flight trials (it once did, and
    the first crashed with ``ValueError: Cannot tell a FAIL trial.``)."""
    journal = tmp_path / "optuna.journal"
    first = subprocess.Popen(pareto(tmp_path, 500), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    wait_for(lambda: journal_records(journal) > 500, 60, "the first run to store trials")
    second = subprocess.run(pareto(tmp_path, 500), capture_output=True, text=True, env=ENV, timeout=180)
    _, err = first.communicate(timeout=180)
    assert first.returncode == 0, err
    assert second.returncode == 0, second.stderr
    s = states(journal)
    assert 500 <= s["COMPLETE"] <= 550 and s.get("FAIL", 0) == 0 and s.get("RUNNING", 0) == 0, s


HOLDER = """
import sys, time
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.optimizers import optimize

def hold(asked):
    print("asked", asked, flush=True)
    time.sleep(120)

optimize(QuarterCarProblem(load_study(sys.argv[1])), "optuna", {"trials": int(sys.argv[3]), "batch": 10},
         seed=1, results_dir=sys.argv[2], study_name="default", on_batch=hold)
"""


def test_live_worker_trials_are_left_alone_a_dead_one_is_failed_and_retried(tmp_path: Path) -> None:
    """A worker holds 10 asked trials (its evaluation 'takes' 2 minutes): another worker runs to the
    total without touching them, waiting for them as in flight; once the holder is SIGKILLed they
    are failed, retried (optuna's RetryFailedTrialCallback) and the study ends with its total."""
    import optuna

    journal = tmp_path / "optuna.journal"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(DEFAULT), str(tmp_path), "150"], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert holder.stdout is not None and holder.stdout.readline().split() == ["asked", "10"]
        worker = subprocess.Popen(pareto(tmp_path, 150), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
        wait_for(lambda: states(journal).get("COMPLETE", 0) >= 140, 90, "the other worker to complete all but the held trials")
        time.sleep(0.5)
        s = states(journal)
        assert s.get("RUNNING") == 10 and s.get("FAIL", 0) == 0 and s["COMPLETE"] == 140, s  # waits, fails nothing
        assert worker.poll() is None
        holder.kill()
        _, err = worker.communicate(timeout=60)
        assert worker.returncode == 0, err
    finally:
        holder.kill()
        holder.wait()
    s = states(journal)
    assert s["COMPLETE"] == 150 and s["FAIL"] == 10 and s.get("RUNNING", 0) == 0, s
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    study = optuna.load_study(study_name=optuna.get_all_study_names(storage)[0], storage=storage)
    failed = {t.number: t.params for t in study.get_trials(states=(optuna.trial.TrialState.FAIL,))}
    retried = {t.system_attrs["failed_trial"]: t for t in study.get_trials() if "failed_trial" in t.system_attrs}
    assert set(retried) == set(failed) and len(failed) == 10  # each failed trial was retried ...
    for number, t in retried.items():  # ... with its design (written when it was asked), to completion
        assert t.state == optuna.trial.TrialState.COMPLETE and t.params == failed[number] and len(t.params) == 2


def _cut(journal: Path) -> int:
    data = journal.read_bytes()
    journal.write_bytes(data[: len(data) - 37])  # the last record loses its end and its newline
    return data.count(b"\n") - 1


def test_journal_with_a_cut_last_record_is_repaired(tmp_path: Path) -> None:
    journal = tmp_path / "optuna.journal"
    assert subprocess.run(pareto(tmp_path, 60), capture_output=True, env=ENV, timeout=60).returncode == 0
    kept = _cut(journal)
    damaged = journal.read_bytes()
    p = subprocess.run(pareto(tmp_path, 120), capture_output=True, text=True, env=ENV, timeout=60)
    assert p.returncode == 0, p.stderr
    (line,) = p.stderr.strip().splitlines()
    assert line.startswith("mounttune: warning: optuna journal ") and f"kept its {kept} complete records, dropped 1" in line
    (backup,) = tmp_path.glob("optuna.journal.damaged-*")
    assert backup.read_bytes() == damaged  # the damaged file is kept as it was
    s = states(journal)
    assert s["COMPLETE"] == 120 and s.get("RUNNING", 0) == 0


def test_journal_damaged_in_the_middle_is_refused_and_left_as_it_is(tmp_path: Path) -> None:
    journal = tmp_path / "optuna.journal"
    assert subprocess.run(pareto(tmp_path, 20), capture_output=True, env=ENV, timeout=60).returncode == 0
    lines = journal.read_bytes().split(b"\n")
    lines[5] = lines[5][:-10]  # record 6 of many cut (a partial line with records after it)
    journal.write_bytes(b"\n".join(lines))
    damaged = journal.read_bytes()
    p = subprocess.run(pareto(tmp_path, 40), capture_output=True, text=True, env=ENV, timeout=60)
    assert p.returncode == 2
    assert p.stderr.startswith("mounttune: error: optuna journal must be an undamaged optuna journal (record 6 of ")
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert journal.read_bytes() == damaged and not list(tmp_path.glob("*.damaged-*"))


def test_partial_record_of_a_dead_writer_is_never_appended_onto(tmp_path: Path) -> None:
    """A writer that died mid-record (a full disk) leaves a partial line; the next append, under the
    lock, cuts it first instead of gluing a record onto it."""
    from mounttune.optimizers.optuna import open_study

    p = QuarterCarProblem(load_study(DEFAULT))
    optimize(p, "optuna", {"trials": 20, "batch": 10}, results_dir=tmp_path, study_name="s")
    stored = open_study("extra", 2, results_dir=tmp_path, warn=lambda m: None)
    with open(tmp_path / "optuna.journal", "ab") as f:
        f.write(b'{"op_code": 5, "worker_id": "dead", "trial_')  # a dead writer's partial record
    stored.study.set_user_attr("after", 1)  # an append by a live worker
    assert all(json.loads(line) for line in (tmp_path / "optuna.journal").read_bytes().splitlines())


# ----- failing trials ----------------------------------------------------------------------------------
@dataclass
class Toy:
    """Two variables, two objectives (x², (x−1)²+y), no constraints; ``fail`` decides which designs
    raise (and ``inf`` which have infinite objectives)."""

    variables: tuple[Variable, ...] = (Variable("k3", 0.0, 1.0, "linear"), Variable("c3", 0.0, 1.0, "linear"))
    objectives: tuple[str, ...] = ("contact_force", "body_accel")
    constraint_names: tuple[str, ...] = ()
    limits: Any = field(default_factory=lambda: np.zeros(0))
    raise_above: float = 2.0
    inf: bool = False

    def evaluate(self, X: Any) -> Evaluation:
        X = np.atleast_2d(X)
        if np.any(X[:, 0] > self.raise_above):
            raise ZeroDivisionError("k3 too large for this toy")
        F = np.column_stack([X[:, 0] ** 2, (X[:, 0] - 1) ** 2 + X[:, 1]])
        return Evaluation(np.full_like(F, np.inf) if self.inf else F, np.zeros((len(X), 0)))

    def symbolic(self, x: Any) -> Any:
        raise NotImplementedError

    def fingerprint(self) -> str:
        return repr((self.raise_above, self.inf))


def test_evaluation_that_raises_is_recorded_failed_with_its_reason(tmp_path: Path) -> None:
    import optuna

    front = optimize(Toy(raise_above=0.7), "optuna", {"trials": 60, "population": 10}, seed=1, results_dir=tmp_path)
    assert len(front.candidates) == 60 and np.all(front.candidates.X[:, 0] <= 0.7)
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(tmp_path / "optuna.journal")))
    study = optuna.load_study(study_name=optuna.get_all_study_names(storage)[0], storage=storage)
    failed = study.get_trials(states=(optuna.trial.TrialState.FAIL,))
    assert failed and all(t.params["k3"] > 0.7 for t in failed)
    assert {t.user_attrs["fail_reason"] for t in failed} == {"evaluation raised ZeroDivisionError: k3 too large for this toy"}


def test_study_whose_every_design_fails_stops_with_a_user_error(tmp_path: Path) -> None:
    """Infinite objectives everywhere: the run stops after max(100, trials) failures in a row."""
    with pytest.raises(InputError, match=r"^study must have designs that can be evaluated: the last 100 trials in a row failed \(last reason: non-finite"):
        optimize(Toy(inf=True), "optuna", {"trials": 30, "population": 10}, seed=1, results_dir=tmp_path)


def test_gp_sampler_without_torch_is_a_user_error_before_any_trial(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """optuna's GPSampler imports torch only at its first model draw (after 10 trials): without
    torch a GP study stops at once with a user error, not with a traceback mid-study."""
    monkeypatch.setitem(sys.modules, "torch", None)  # ``import torch`` raises ImportError
    with pytest.raises(InputError, match=r"^optimizer\.optuna\.sampler must have its dependencies installed \(.*torch"):
        optimize(Toy(), "optuna", {"trials": 20, "batch": 5, "sampler": "gp"}, seed=1, results_dir=tmp_path)
    assert states(tmp_path / "optuna.journal") == {}  # the study holds no trial


# ----- mounttune study create|work|status|export ---------------------------------------------------------
def study_cli(cwd: Path, *args: str, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run(CMD + ["study", *args], capture_output=True, text=True, env=ENV, cwd=cwd, timeout=timeout)


def load_optuna_study(cwd: Path, storage: str | None = None) -> Any:
    import optuna

    if storage is None:
        storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(cwd / "results" / "default" / "optuna.journal")))
    return optuna.load_study(study_name="default", storage=storage)


def check_export_matches_storage(cwd: Path, out: Path, storage: str | None = None) -> dict[str, Any]:
    """The exported front equals the front recomputed here from the stored COMPLETE trials."""
    import optuna

    from mounttune.optimizers.pareto import non_dominated

    study = load_optuna_study(cwd, storage)
    report = json.loads((out / "front.json").read_text())
    problem = QuarterCarProblem(load_study(DEFAULT))
    complete = [t for t in study.get_trials() if t.state == optuna.trial.TrialState.COMPLETE]
    F = np.array([t.values for t in complete])
    feasible = np.array([all(t.constraints[c] <= 0 for c in problem.constraint_names) for t in complete])
    Ff = F[feasible]
    front = Ff[non_dominated(Ff)]
    exported = np.array([[r[o] for o in problem.objectives] for r in report["front"]])
    assert {tuple(r) for r in exported} == {tuple(r) for r in front}
    trials = json.loads((out / "trials.json").read_text())
    assert [r["number"] for r in trials] == sorted(t.number for t in study.get_trials())
    return report


def test_study_create_work_status_export_on_the_journal(tmp_path: Path) -> None:
    import hashlib

    p = study_cli(tmp_path, "work", str(DEFAULT), "--total-trials", "10")
    assert p.returncode == 2 and p.stderr.startswith("mounttune: error: optuna journal must hold the optuna study 'default'")
    p = study_cli(tmp_path, "create", str(DEFAULT), "--json")
    assert p.returncode == 0, p.stderr
    study = load_optuna_study(tmp_path)
    assert study.metric_names == ["contact_force", "body_accel"]
    attrs = study.user_attrs
    assert attrs["mounttune.sha256"] == hashlib.sha256(DEFAULT.read_bytes()).hexdigest()
    assert attrs["mounttune.study_file"] == DEFAULT.read_text()
    assert attrs["mounttune.objectives"] == [{"name": "contact_force", "unit": "N"}, {"name": "body_accel", "unit": "m/s²"}]
    assert attrs["mounttune.version"]
    assert "already exists" in study_cli(tmp_path, "create", str(DEFAULT)).stdout  # idempotent
    for _ in range(2):  # a second worker finds the study complete
        p = study_cli(tmp_path, "work", str(DEFAULT), "--total-trials", "120", "--batch", "20")
        assert p.returncode == 0, p.stderr
    status = json.loads(study_cli(tmp_path, "status", str(DEFAULT), "--json").stdout)
    assert {k: status[k] for k in ("complete", "running", "failed", "pruned", "waiting", "workers_seen")} == {
        "complete": 120, "running": 0, "failed": 0, "pruned": 0, "waiting": 0, "workers_seen": 2}
    assert status["best"]["front_size"] > 0 and status["best"]["contact_force"]["unit"] == "N"
    p = study_cli(tmp_path, "export", str(DEFAULT), "--out", str(tmp_path / "x"))
    assert p.returncode == 0, p.stderr
    report = check_export_matches_storage(tmp_path, tmp_path / "x")
    assert min(r["contact_force"] for r in report["front"]) == pytest.approx(status["best"]["contact_force"]["value"])
    rows = (tmp_path / "x" / "trials.csv").read_text().splitlines()
    assert len(rows) == 121 and rows[0].startswith("number,state,k3,c3,contact_force,body_accel,rattle_space")
    # the export is a results folder like pareto's: the report reads it, and says what it read
    assert p.stdout.rstrip().endswith(f"report: {tmp_path / 'x' / 'report.html'}")
    assert "candidates.npz" in p.stdout and (tmp_path / "x" / "study.toml").read_bytes() == DEFAULT.read_bytes()


def test_study_refuses_a_file_whose_problem_differs(tmp_path: Path) -> None:
    assert study_cli(tmp_path, "create", str(DEFAULT)).returncode == 0
    edited = tmp_path / "default.toml"  # same name, edited constraint and bound
    edited.write_text(DEFAULT.read_text().replace("max = 0.010 ", "max = 0.012 ").replace("high = 1.0e4", "high = 2.0e4"))
    for action in ("work", "status", "export", "create"):
        p = study_cli(tmp_path, action, str(edited))
        assert p.returncode == 2, (action, p.stderr)
        assert p.stderr.startswith("mounttune: error: study must define the same problem as the stored study 'default'")
        assert "these differ: constraints (mount_sag); variables (c3)" in p.stderr and len(p.stderr.splitlines()) == 1
    bad = study_cli(tmp_path, "work", str(DEFAULT), "--total-trials", "0")
    assert bad.returncode == 2 and bad.stderr.strip() == "mounttune: error: --total-trials must be an integer >= 1, got 0"


def test_study_work_stops_cleanly_on_sigterm(tmp_path: Path) -> None:
    assert study_cli(tmp_path, "create", str(DEFAULT)).returncode == 0
    journal = tmp_path / "results" / "default" / "optuna.journal"
    proc = subprocess.Popen(CMD + ["study", "work", str(DEFAULT), "--total-trials", "100000"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        wait_for(lambda: journal_records(journal) > 800, 60, "the worker to store trials")
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 143 and err.strip() == "mounttune: interrupted by SIGTERM; the study keeps every completed trial"
    s = states(journal)
    assert s.get("RUNNING", 0) == 0 and s["COMPLETE"] > 0


# ----- PostgreSQL ------------------------------------------------------------------------------------------
def pg_counts(url: str) -> dict[str, int]:
    """Trial states of study 'default' (an empty dict while the server is away)."""
    import optuna
    import sqlalchemy.exc

    try:
        storage = optuna.storages.RDBStorage(url)
        study = optuna.load_study(study_name="default", storage=storage)
        trials = study.get_trials(deepcopy=False)
        workers = sum(k.startswith("mounttune.worker") for k in study.user_attrs)  # workers that reached the study
        storage.remove_session()
        storage.engine.dispose()
    except (sqlalchemy.exc.OperationalError, KeyError):
        return {}
    out: dict[str, int] = {"numbers": len(trials), "unique": len({t.number for t in trials}), "workers": workers}
    for t in trials:
        out[t.state.name] = out.get(t.state.name, 0) + 1
    return out


# per sampler: settings that reach its model-based draws within a few seconds (TPE and GP start
# modelling after 10 complete trials, NSGA-II after one generation) with a batch of several in flight
OWN_LOOP = {  # small runs: a few batches of each sampler, its model draws included
    "nsga2": {"trials": 60, "population": 10, "batch": 10},
    "tpe": {"trials": 30, "batch": 10},
    "gp": {"trials": 14, "batch": 2},
}


def optuna_own_loop(p: QuarterCarProblem, sampler: str, seed: int, trials: int, batch: int, population: int = 10) -> Any:
    """The reference: optuna's own batched ask/suggest/tell on an in-memory study, written here from
    optuna's public API and the sampler settings mounttune documents (NSGA-II with SBX crossover,
    TPE multivariate, GP): every trial of a batch asked before any is told, the normalised
    constraints (value − limit)/|limit| set with ``Trial.set_constraint``."""
    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        make = {
            "nsga2": lambda: optuna.samplers.NSGAIISampler(population_size=population, seed=seed, crossover=optuna.samplers.nsgaii.SBXCrossover()),
            "tpe": lambda: optuna.samplers.TPESampler(seed=seed, multivariate=True),
            "gp": lambda: optuna.samplers.GPSampler(seed=seed),
        }[sampler]
        study = optuna.create_study(directions=["minimize"] * len(p.objectives), sampler=make())
    limits = np.asarray(p.limits, dtype=float)
    complete = lambda: sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)  # noqa: E731
    while complete() < trials:
        asked = [study.ask() for _ in range(min(batch, trials - complete()))]
        X = np.array([[t.suggest_float(v.name, v.low, v.high, log=v.log) for v in p.variables] for t in asked])
        ev = p.evaluate(X)
        for t, f, c in zip(asked, np.asarray(ev.F), np.asarray(ev.C)):
            for name, value, limit in zip(p.constraint_names, c, limits):
                t.set_constraint(name, float((value - limit) / abs(limit)))
            study.tell(t, [float(x) for x in f])
    return study


@pytest.mark.parametrize("sampler", sorted(OWN_LOOP))
def test_workers_on_every_store_draw_the_trials_of_optunas_own_loop(tmp_path: Path, postgres_url: str, sampler: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every store's worker draws on an in-memory copy of the study's trials (``_Mirror``) and writes
    each draw to the storage itself (no ask, suggest or tell). One worker, one seed, on the journal
    and on PostgreSQL: the designs and objectives of optuna's own batched loop (:func:`optuna_own_loop`),
    in the same order, with the same system attributes stored with each trial (the constraints,
    NSGA-II's generation, TPE's and GP's relative parameters)."""
    import optuna

    from mounttune.optimizers import optuna as mt_optuna

    if sampler == "gp":
        pytest.importorskip("torch", reason="GPSampler needs torch")
    p = QuarterCarProblem(load_study(DEFAULT))
    settings = {**OWN_LOOP[sampler], "sampler": sampler}
    own = optuna_own_loop(p, sampler, 1, settings["trials"], settings["batch"], settings.get("population", 10))
    own_X = np.array([[t.params[v.name] for v in p.variables] for t in own.trials])
    own_F = np.array([t.values for t in own.trials])
    draws = []
    draw = mt_optuna._Mirror.draw
    monkeypatch.setattr(mt_optuna._Mirror, "draw", lambda self: draws.append(1) or draw(self))
    journal = optimize(p, "optuna", settings, seed=1, results_dir=tmp_path, study_name="default")
    database = optimize(p, "optuna", {**settings, "storage": postgres_url}, seed=1, study_name="default")
    assert len(own.trials) == len(journal.candidates.X) == settings["trials"] and len(draws) == 2 * settings["trials"]
    for front in (journal, database):
        assert np.array_equal(front.candidates.X, own_X)
        assert np.array_equal(front.candidates.F, own_F)

    def bookkeeping(storage: Any) -> list[dict[str, Any]]:  # the system attributes: the sampler's and the constraints
        study = optuna.load_study(study_name=optuna.get_all_study_names(storage)[0], storage=storage)
        return [t.system_attrs for t in study.get_trials()]

    on_journal = bookkeeping(optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(tmp_path / "optuna.journal"))))
    assert on_journal == [t.system_attrs for t in own.trials] == bookkeeping(postgres_url)
    if sampler == "nsga2":
        assert on_journal[-1]["NSGAIISampler:generation"] == 5  # the last of six generations
    else:  # the last batch was modelled (relative parameters), not sampled at random
        assert all(f"{sampler}:relative_params:0" in attrs for attrs in on_journal[-settings["batch"] :])


@pytest.mark.parametrize("sampler", ["tpe", "gp"])
def test_mirror_draws_as_the_study_with_other_workers_trials_in_flight(sampler: str) -> None:
    """TPE and GP take the RUNNING trials of other workers as pending points: synced with a study
    that holds 12 complete and 3 RUNNING trials, the mirror draws what the same sampler (same seed)
    draws on the study itself, with the same relative parameters stored."""
    import optuna

    from mounttune.optimizers.optuna import _Mirror, _sampler

    if sampler == "gp":
        pytest.importorskip("torch", reason="GPSampler needs torch")
    toy = Toy()
    study = optuna.create_study(directions=["minimize"] * 2, sampler=optuna.samplers.RandomSampler(seed=3))
    for _ in range(12):
        t = study.ask()
        x = [t.suggest_float(v.name, v.low, v.high) for v in toy.variables]
        study.tell(t, [float(f) for f in toy.evaluate(x).F[0]])
    for k3 in (0.2, 0.5, 0.8):  # another worker's batch in flight, on the toy's front (c3 = 0)
        study.enqueue_trial({"k3": k3, "c3": 0.0})
        t = study.ask()
        for v in toy.variables:
            t.suggest_float(v.name, v.low, v.high)
    mirror = _Mirror(_sampler(sampler, 5, 10), toy)
    mirror.sync(study.get_trials(deepcopy=False))
    drawn, attrs = mirror.draw()
    study.sampler = _sampler(sampler, 5, 10)
    t = study.ask()
    assert drawn == {v.name: t.suggest_float(v.name, v.low, v.high) for v in toy.variables}
    assert attrs == study.trials[-1].system_attrs and f"{sampler}:relative_params:0" in attrs


def test_workers_started_together_on_a_fresh_database_all_start(tmp_path: Path, postgres_url: str) -> None:
    """optuna's schema creation races (``duplicate key value violates unique constraint
    "pg_type_typname_nsp_index"``); creation is retried, so 4 processes started at once all succeed."""
    procs = [subprocess.Popen(CMD + ["study", "create", str(DEFAULT), "--storage", postgres_url], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV) for _ in range(4)]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    assert load_optuna_study(tmp_path, postgres_url).metric_names == ["contact_force", "body_accel"]


@pytest.mark.slow
def test_four_workers_on_postgres_survive_a_killed_worker_and_a_server_restart(tmp_path: Path, postgres: Any) -> None:
    """4 workers × 200 total trials (batch 1: an overshoot of at most one trial per other worker);
    one worker SIGKILLed and restarted, the server restarted once; afterwards 200–203 complete
    trials, none RUNNING, no duplicate numbers, and the exported front equals the front of the
    stored trials."""
    url = postgres.new_database()
    assert study_cli(tmp_path, "create", str(DEFAULT), "--storage", url).returncode == 0

    def worker(i: int) -> subprocess.Popen[str]:
        args = ["study", "work", str(DEFAULT), "--storage", url, "--total-trials", "200", "--batch", "1", "--worker", str(i)]
        return subprocess.Popen(CMD + args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)

    procs = [worker(i) for i in range(4)]
    try:
        wait_for(lambda: pg_counts(url).get("COMPLETE", 0) >= 50, 120, "50 complete trials")
        procs[0].kill()
        procs[0].wait()
        procs.append(worker(0))  # the restarted worker resumes
        # the restart once the restarted worker has reached the study: a worker whose first connection
        # is refused is refused at once (a database this process never reached), by design
        wait_for(lambda: pg_counts(url).get("COMPLETE", 0) >= 100 and pg_counts(url).get("workers", 0) == 5, 120,
                 "100 complete trials and the restarted worker in")
        postgres.restart()
        for p in procs[1:]:
            _, err = p.communicate(timeout=240)
            assert p.returncode == 0, err
    finally:
        for p in procs:
            p.kill()
            p.wait()
    n = pg_counts(url)
    assert 200 <= n["COMPLETE"] <= 203 and n.get("RUNNING", 0) == 0 and n["unique"] == n["numbers"], n
    p = study_cli(tmp_path, "export", str(DEFAULT), "--storage", url, "--out", str(tmp_path / "x"))
    assert p.returncode == 0, p.stderr
    check_export_matches_storage(tmp_path, tmp_path / "x", url)
    status = json.loads(study_cli(tmp_path, "status", str(DEFAULT), "--storage", url, "--json").stdout)
    assert status["complete"] == n["COMPLETE"] and status["workers_seen"] == 5


def test_postgres_trial_of_a_killed_worker_is_failed_by_heartbeat_and_retried(postgres_url: str) -> None:
    """A worker killed holding asked trials: optuna's heartbeat (interval 1 s, grace 2 s here) fails
    them and RetryFailedTrialCallback enqueues them again; the next worker completes the study."""
    import optuna

    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER.replace('"batch": 10}', f'"batch": 10, "storage": {postgres_url!r}}}'), str(DEFAULT), "-", "60"],
        stdout=subprocess.PIPE, text=True, env=ENV,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().split() == ["asked", "10"]
        holder.kill()
    finally:
        holder.kill()
        holder.wait()
    p = QuarterCarProblem(load_study(DEFAULT))
    front = optimize(p, "optuna", {"trials": 60, "batch": 10, "storage": postgres_url}, seed=1, study_name="default", heartbeat_interval=1, grace_period=2)
    assert len(front.candidates) == 60
    (name,) = optuna.get_all_study_names(postgres_url)
    study = optuna.load_study(study_name=name, storage=postgres_url)
    failed = {t.number: t.params for t in study.get_trials(states=(optuna.trial.TrialState.FAIL,))}
    retried = {t.system_attrs["failed_trial"]: t for t in study.get_trials() if "failed_trial" in t.system_attrs}
    assert set(retried) == set(failed) and len(failed) == 10
    for number, t in retried.items():  # the failed trial's design (written when it was asked), completed
        assert t.state == optuna.trial.TrialState.COMPLETE and t.params == failed[number] and len(t.params) == 2
    assert not study.get_trials(states=(optuna.trial.TrialState.RUNNING,))


# ----- optuna-dashboard ------------------------------------------------------------------------------------
def test_optuna_dashboard_shows_the_study_its_trials_and_metric_names(tmp_path: Path) -> None:
    """The documented command (``optuna-dashboard results/<study>/optuna.journal``) on a stored
    study: its HTTP API lists the study with its metric names and serves its trials."""
    import socket
    import urllib.request

    exe = Path(sys.executable).parent / "optuna-dashboard"
    if not exe.exists():
        pytest.skip("optuna-dashboard (test extra) is not installed")
    assert study_cli(tmp_path, "create", str(DEFAULT)).returncode == 0
    assert study_cli(tmp_path, "work", str(DEFAULT), "--total-trials", "30", "--batch", "10").returncode == 0
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    journal = tmp_path / "results" / "default" / "optuna.journal"
    proc = subprocess.Popen([str(exe), str(journal), "--host", "127.0.0.1", "--port", str(port), "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    base = f"http://127.0.0.1:{port}"

    def get(path: str) -> Any:
        with urllib.request.urlopen(base + path, timeout=5) as r:
            return json.loads(r.read())

    try:
        studies = None
        deadline = time.monotonic() + 30
        while studies is None:
            try:
                studies = get("/api/studies")["study_summaries"]
            except OSError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise
                time.sleep(0.2)
        (summary,) = studies
        assert summary["study_name"] == "default"
        detail = get(f"/api/studies/{summary['study_id']}")
        assert detail["objective_names"] == ["contact_force", "body_accel"]  # the metric names, as the dashboard calls them
        assert len(detail["trials"]) == 30 and all(t["state"] == "Complete" for t in detail["trials"])
        assert {p["name"] for p in detail["trials"][0]["params"]} == {"k3", "c3"}
    finally:
        proc.kill()
        proc.wait(timeout=10)


def test_heartbeats_keep_a_live_trial_fresh_with_fewer_beats_than_every_interval() -> None:
    """``_Heartbeats`` beats a trial at once, then only once its last beat is older than
    max(interval, grace/3): over 3 s at interval 0.2 s and grace 1.2 s, no gap between two beats
    longer than max(interval, grace/3) + interval/2 = 0.5 s (plus scheduling slack, far under the
    grace period), and about 3 / 0.4 beats instead of 3 / 0.2; a discarded trial is not beaten."""
    from mounttune.optimizers.optuna import StoredStudy, _Heartbeats

    beats: dict[int, list[float]] = {}

    class Storage:
        def record_heartbeat(self, tid: int) -> None:
            beats.setdefault(tid, []).append(time.monotonic())

    stored = StoredStudy(None, Storage(), "fake", "rdb", None, 1.2)
    hb = _Heartbeats(stored, 0.2)
    try:
        hb.add(7)
        hb.add(8)
        time.sleep(0.3)
        hb.discard(8)
        time.sleep(2.7)
    finally:
        hb.close()
    gaps = np.diff(beats[7])
    assert beats[7][0] <= beats[8][0] + 0.05 and len(beats[8]) == 1  # at once; none after discard
    assert gaps.max() < 0.5 + 0.15, gaps
    assert 5 <= len(beats[7]) <= 9, len(beats[7])  # ≈ 3 s / 0.4 s (every interval: ≈ 15)


@pytest.mark.parametrize("store", ["journal", "postgresql"])
def test_enqueued_trials_are_evaluated_first_with_their_fixed_parameters(tmp_path: Path, store: str, request: pytest.FixtureRequest) -> None:
    """Trials enqueued with optuna's public ``enqueue_trial`` (a user's designs, with all, some or
    none of the parameters fixed) are taken by the next batch like optuna's own ask takes them:
    the fixed values kept, the others drawn within the bounds, all stored, every trial completed."""
    import optuna

    p = QuarterCarProblem(load_study(DEFAULT))
    where: dict[str, Any] = {"results_dir": tmp_path} if store == "journal" else {}
    extra = {} if store == "journal" else {"storage": request.getfixturevalue("postgres_url")}
    optimize(p, "optuna", {"trials": 10, "batch": 10, **extra}, seed=1, study_name="default", **where)
    storage: Any = extra.get("storage") or optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(tmp_path / "optuna.journal")))
    (name,) = optuna.get_all_study_names(storage)
    study = optuna.load_study(study_name=name, storage=storage)
    study.enqueue_trial({"k3": 12345.0, "c3": 678.0})
    study.enqueue_trial({"k3": 23456.0})
    study.enqueue_trial({})
    front = optimize(p, "optuna", {"trials": 20, "batch": 10, **extra}, seed=1, study_name="default", **where)
    assert len(front.candidates) == 20
    trials = optuna.load_study(study_name=name, storage=storage).get_trials()
    assert [t.state for t in trials] == [optuna.trial.TrialState.COMPLETE] * 20
    queued = trials[10:13]  # enqueued after trial 9: numbers 10-12, the next batch's first three
    assert queued[0].params == {"k3": 12345.0, "c3": 678.0}
    assert queued[1].params["k3"] == 23456.0 and set(queued[1].params) == {"k3", "c3"}
    bounds = {v.name: (v.low, v.high) for v in p.variables}
    for t in queued:
        assert set(t.params) == {"k3", "c3"} and all(bounds[n][0] <= x <= bounds[n][1] for n, x in t.params.items())
    i = [tuple(x) for x in front.candidates.X].index((12345.0, 678.0))  # evaluated at the fixed design
    assert np.allclose(front.candidates.F[i], p.evaluate(np.array([[12345.0, 678.0]])).F[0], rtol=1e-12)


# ----- the total of several workers (issue 22 item 5) -------------------------------------------------
@pytest.mark.parametrize(("store", "workers", "total", "batch"), [("journal", 4, 60, 40), ("sqlite", 3, 12, 10)])
def test_workers_started_together_hold_the_total_at_any_batch_size(tmp_path: Path, store: str, workers: int, total: int, batch: int) -> None:
    """``--total-trials N`` with several workers, each batch larger than what the others leave
    missing: the journal ends with exactly N complete trials (count and claim under one lock), a
    database with at most N + workers − 1 (each new trial is created only while fewer than N are
    complete or in flight). Before, every worker asked its whole first batch: 4 × 40 = 160 of 60."""
    extra = [] if store == "journal" else ["--storage", f"sqlite:///{tmp_path / 'study.db'}"]
    assert study_cli(tmp_path, "create", str(DEFAULT), *extra).returncode == 0
    work = ["study", "work", str(DEFAULT), "--total-trials", str(total), "--batch", str(batch), *extra]
    procs = [subprocess.Popen(CMD + work + ["--worker", str(i)], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV) for i in range(workers)]
    for p in procs:
        _, err = p.communicate(timeout=240)
        assert p.returncode == 0, err
    status = json.loads(study_cli(tmp_path, "status", str(DEFAULT), "--json", *extra).stdout)
    assert status["running"] == 0 and status["waiting"] == 0, status
    if store == "journal":
        assert status["complete"] == total, status
    else:
        assert total <= status["complete"] <= total + workers - 1, status
