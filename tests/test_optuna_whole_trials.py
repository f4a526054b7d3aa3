"""The optuna path at the storage's floor (issue 21): fast batches stored as whole finished trials,
slow ones through the RUNNING protocol, and the crash-safety of the whole-trial path.

Journal records are read as optuna writes them: one JSON object per line with an ``op_code`` of
optuna's ``JournalOperation`` (optuna/storages/journal/_storage.py, optuna 4–5: 0 CREATE_STUDY, 4 CREATE_TRIAL,
6 SET_TRIAL_STATE_VALUES, 9 SET_TRIAL_SYSTEM_ATTR; a CREATE_TRIAL record carries the trial's
``state``, 1 = COMPLETE, 0 = RUNNING, as optuna's ``TrialState``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.optimizers import optimize
from mounttune.optimizers.contract import Evaluation, Variable

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"
ENV = dict(os.environ, MPLBACKEND="Agg")
CREATE_STUDY, CREATE_TRIAL, SET_TRIAL_STATE_VALUES, SET_TRIAL_SYSTEM_ATTR = 0, 4, 6, 9
RUNNING, COMPLETE = 0, 1


def records(journal: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in journal.read_bytes().splitlines()]


def states(journal: Path) -> Counter[str]:
    """Trial states of the journal's only study, read with optuna's own journal reader."""
    import optuna

    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    (name,) = optuna.get_all_study_names(storage)
    trials = optuna.load_study(study_name=name, storage=storage).get_trials(deepcopy=False)
    assert len({t.number for t in trials}) == len(trials), "duplicate trial numbers"
    return Counter(t.state.name for t in trials)


def test_fast_batches_are_stored_as_one_finished_record_per_trial_in_one_append(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The default study evaluates a batch of 50 in milliseconds: after the first batch of a run
    (RUNNING protocol: a record for the trial, four constraints, the tell — each its own append),
    every trial is one COMPLETE record holding its values, parameters and constraints, and each
    batch goes out in one append (one ``fsync``)."""
    p = QuarterCarProblem(load_study(DEFAULT))
    journal = tmp_path / "optuna.journal"
    optimize(p, "optuna", {"trials": 50, "batch": 50}, seed=1, results_dir=tmp_path, study_name="s")
    before = len(records(journal))
    fsyncs = [0]
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: fsyncs.__setitem__(0, fsyncs[0] + 1) or real(fd))
    front = optimize(p, "optuna", {"trials": 250, "batch": 50}, seed=1, results_dir=tmp_path, study_name="s")
    new = records(journal)[before:]
    created = [r for r in new if r["op_code"] == CREATE_TRIAL]
    assert len(created) == 200 and len(front.candidates) == 250
    first, whole = created[:50], created[50:]
    assert all(r["state"] == RUNNING for r in first)  # this run's first batch: its evaluation time is unknown
    assert all(r["state"] == COMPLETE and len(r["values"]) == 2 for r in whole)
    assert all(set(r["params"]) == {"k3", "c3"} and sum(k.startswith("constraints:") for k in r["system_attrs"]) == 4 for r in whole)
    assert all("NSGAIISampler:generation" in r["system_attrs"] for r in whole)
    tells = Counter(r["op_code"] for r in new if r["op_code"] != CREATE_TRIAL)
    # the first batch's tells only (and optuna's create_study record, which does nothing for a study that exists)
    assert tells == {SET_TRIAL_SYSTEM_ATTR: 4 * 50, SET_TRIAL_STATE_VALUES: 50, CREATE_STUDY: 1}
    # every record of the RUNNING batch is its own append; the 150 whole trials take 3 (one per batch)
    assert fsyncs[0] == (len(new) - 150) + 3
    assert states(journal) == {"COMPLETE": 250}


@dataclass
class SlowToy:
    """Two variables, two objectives, no constraints; each batch takes ``seconds`` to evaluate."""

    seconds: float = 0.6
    variables: tuple[Variable, ...] = (Variable("k3", 0.0, 1.0, "linear"), Variable("c3", 0.0, 1.0, "linear"))
    objectives: tuple[str, ...] = ("contact_force", "body_accel")
    constraint_names: tuple[str, ...] = ()
    limits: Any = field(default_factory=lambda: np.zeros(0))

    def evaluate(self, X: Any) -> Evaluation:
        time.sleep(self.seconds)
        X = np.atleast_2d(X)
        return Evaluation(np.column_stack([X[:, 0] ** 2, (X[:, 0] - 1) ** 2 + X[:, 1]]), np.zeros((len(X), 0)))

    def symbolic(self, x: Any) -> Any:
        raise NotImplementedError

    def fingerprint(self) -> str:
        return repr(self.seconds)


def test_slow_batches_keep_the_running_protocol(tmp_path: Path) -> None:
    """A batch that takes longer than half the heartbeat interval (0.6 s against 0.5 s at interval
    1 s): every trial of every batch is written RUNNING before it is evaluated and told after."""
    front = optimize(SlowToy(), "optuna", {"trials": 30, "batch": 10, "population": 10}, seed=1, results_dir=tmp_path, heartbeat_interval=1)
    assert len(front.candidates) == 30
    rs = records(tmp_path / "optuna.journal")
    created = [r for r in rs if r["op_code"] == CREATE_TRIAL]
    assert len(created) == 30 and all(r["state"] == RUNNING for r in created)
    assert sum(r["op_code"] == SET_TRIAL_STATE_VALUES for r in rs) == 30
    assert states(tmp_path / "optuna.journal") == {"COMPLETE": 30}


def test_same_study_fast_with_a_long_heartbeat_interval_is_stored_whole(tmp_path: Path) -> None:
    """The rule is relative to the heartbeat interval: the same 0.6 s batches at interval 2 s (limit
    1 s) are stored whole from the second batch on."""
    optimize(SlowToy(), "optuna", {"trials": 30, "batch": 10, "population": 10}, seed=1, results_dir=tmp_path, heartbeat_interval=2)
    created = [r for r in records(tmp_path / "optuna.journal") if r["op_code"] == CREATE_TRIAL]
    assert [r["state"] for r in created] == [RUNNING] * 10 + [COMPLETE] * 20


HOLDER = """
import sys, time
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.optimizers import optimize
calls = []
def hold(asked):
    calls.append(asked)
    if len(calls) == 3:  # the third batch: drawn, stored whole only once evaluated
        print("holding", asked, flush=True)
        time.sleep(120)
optimize(QuarterCarProblem(load_study(sys.argv[1])), "optuna", {"trials": 1000, "batch": 50},
         seed=1, results_dir=sys.argv[2], study_name="default", on_batch=hold)
"""


def test_worker_killed_mid_evaluation_of_a_whole_batch_leaves_every_completed_trial_and_nothing_running(tmp_path: Path) -> None:
    """SIGKILL while a whole-trial batch is drawn and being evaluated: the two batches before it
    are in the journal, COMPLETE; the killed batch left no record to fail or retry, and a rerun
    goes on at once to its total."""
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(DEFAULT), str(tmp_path)], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert holder.stdout is not None and holder.stdout.readline().split() == ["holding", "50"]
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
    finally:
        holder.kill()
        holder.wait()
    journal = tmp_path / "optuna.journal"
    assert states(journal) == {"COMPLETE": 100}
    front = optimize(QuarterCarProblem(load_study(DEFAULT)), "optuna", {"trials": 160, "batch": 50}, seed=1, results_dir=tmp_path, study_name="default")
    assert len(front.candidates) == 160 and states(journal) == {"COMPLETE": 160}


def test_mirror_recognises_its_own_stored_trials_once_each() -> None:
    """The sampler's copy tells its draws in place; when the stored study comes back at the next
    sync, each of its own trials is recognised once (by its design) and not copied again, while
    another worker's trial with the same design as one of them is copied."""
    import optuna
    from optuna.trial import create_trial

    from mounttune.optimizers.optuna import _Mirror, _sampler

    toy = SlowToy(seconds=0.0)
    mirror = _Mirror(_sampler("nsga2", 3, 10), toy)
    mirror.sync([])
    drawn = []
    for _ in range(2):
        params, _ = mirror.draw()
        drawn.append(params)
        assert mirror.last is not None
        mirror.finish(mirror.last, [1.0, 2.0], {})
    space = {v.name: optuna.distributions.FloatDistribution(v.low, v.high) for v in toy.variables}
    stored = [create_trial(values=[1.0, 2.0], params=x, distributions=space) for x in (drawn[0], drawn[1], drawn[0])]
    for number, t in enumerate(stored):
        t.number = number
    mirror.sync(stored)
    complete = mirror.study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    assert [t.params for t in complete] == [drawn[0], drawn[1], drawn[0]]  # two own, one other worker's


def test_nsga2_population_50_over_six_generations_draws_optunas_own_loop() -> None:
    """At population 50 NSGA-II draws exact copies of parents (a child without crossover or
    mutation), so several draws of one batch share a design; the worker loop still draws optuna's
    own batched ask/tell loop, trial for trial (once it did not: its copy took designs for names)."""
    import optuna

    p = QuarterCarProblem(load_study(DEFAULT))
    limits = np.asarray(p.limits, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.NSGAIISampler(population_size=50, seed=1, crossover=optuna.samplers.nsgaii.SBXCrossover())
    own = optuna.create_study(directions=["minimize"] * 2, sampler=sampler)
    for _ in range(6):  # optuna's own loop: ask a generation, evaluate it, set_constraint, tell
        asked = [own.ask() for _ in range(50)]
        X = np.array([[t.suggest_float(v.name, v.low, v.high, log=v.log) for v in p.variables] for t in asked])
        ev = p.evaluate(X)
        for t, f, c in zip(asked, np.asarray(ev.F), np.asarray(ev.C)):
            for name, value, limit in zip(p.constraint_names, c, limits):
                t.set_constraint(name, float((value - limit) / abs(limit)))
            own.tell(t, [float(x) for x in f])
    own_X = np.array([[t.params[v.name] for v in p.variables] for t in own.trials])
    assert len({tuple(x) for x in own_X}) < len(own_X)  # the case this test is about: repeated designs
    front = optimize(p, "optuna", {"trials": 300, "population": 50, "batch": 50}, seed=1, study_name="s")
    assert np.array_equal(front.candidates.X, own_X)
    assert np.array_equal(front.candidates.F, np.array([t.values for t in own.trials]))
