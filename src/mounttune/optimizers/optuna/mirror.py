"""The sampler's in-memory copy of a stored study (:class:`_Mirror`)."""

from __future__ import annotations

from collections import Counter
from typing import Any

from ..contract import Problem


class _Mirror:
    """A study's sampler, run on an in-memory copy of the study's trials (every store).

    Drawing a trial's parameters on a database itself makes the sampler read every unfinished
    trial of the study back (NSGA-II once or twice per trial: its parent population, its generation;
    TPE and GP on every draw: they take in-flight trials as pending points), and all workers'
    in-flight batches are unfinished: the cost per trial grows with the number of workers. Here the
    trials the worker counts before each batch anyway are copied into an in-memory study where the
    sampler draws; the worker writes each draw to the stored study itself (no ask, no suggest, no
    read-back there). The journal and the in-memory store take the same path (one worker loop).

    The copy holds what the sampler would read on the database while it draws the batch, in the
    order of optuna's own batched ask/tell loop:

    * this worker's draws, each told in place once evaluated (:meth:`finish`: COMPLETE with its
      values and constraints, or FAIL) — the copy then holds its own trials once, in draw order,
      and no trial is copied (the copies were deep copies, and twice the trials NSGA-II scans for
      its parents on every draw);
    * the COMPLETE trials of other workers (and of earlier runs), copied once each at :meth:`sync`
      in number order with their system attributes (NSGA-II's generation, the constraints); this
      worker's own stored trials are recognised by their parameters and not copied again;
    * the batch drawn so far, RUNNING: TPE (``constant_liar``, optuna 5's default) and GP read the
      RUNNING trials and their relative parameters, so each draw of a batch sees the earlier ones;
    * stand-ins, RUNNING, for the RUNNING trials of the count (other workers' in-flight trials),
      as of that count — for TPE and GP only (``pending``): NSGA-II reads only COMPLETE trials.

    Stand-ins and draws never finished (a draw that only filled an enqueued trial's missing
    parameters) are told FAIL at the next :meth:`sync`: TPE, GP and NSGA-II read no FAIL trial. With
    one worker the trials the sampler reads are those of optuna's own loop, in its order (a test
    compares every store and sampler); with several, a trial that completes after higher-numbered
    ones is copied after them: the draws then take other random numbers from the same distribution.
    Telling goes through the copy's storage (after the sampler's ``after_trial``, as optuna's tell
    does), not ``study.tell``, which deep-copies the trial it returns.
    """

    def __init__(self, sampler: Any, problem: Problem, pending: bool = True) -> None:
        import optuna

        self.storage = optuna.storages.InMemoryStorage()
        self.study = optuna.create_study(storage=self.storage, directions=["minimize"] * len(problem.objectives), sampler=sampler)
        self._study_id = self.storage.get_study_id_from_name(self.study.study_name)
        self._variables = problem.variables
        # the problem's distributions in the variables' order: the order optuna's suggest draws them in
        self._space: dict[str, Any] = {v.name: optuna.distributions.FloatDistribution(v.low, v.high, log=v.log) for v in problem.variables}
        self._seen: set[int] = set()  # numbers of the database's COMPLETE trials in the copy
        self._open: list[int] = []  # ids in the copy of its RUNNING trials (draws, stand-ins)
        self.last: int | None = None  # the id in the copy of the last draw: the handle :meth:`finish` takes
        # parameters of this worker's draws told COMPLETE here, not yet seen stored, with their multiplicity
        # (NSGA-II may draw a parent's exact design again: a child without crossover or mutation)
        self._own: Counter[tuple[float, ...]] = Counter()
        self._pending = pending  # stand-ins for RUNNING trials (samplers that read them: TPE, GP)

    def _key(self, params: dict[str, float]) -> tuple[float, ...]:
        return tuple(float(params[v.name]) for v in self._variables)

    def _tell(self, tid: int, state: Any, values: list[float] | None = None) -> None:
        self.study.sampler.after_trial(self.study, self.storage.get_trial(tid), state, values)
        self.storage.set_trial_state_values(tid, state, values)

    def sync(self, trials: list[Any]) -> None:
        """Bring the copy to ``trials`` (frozen trials of the database study, counted before the
        batch): the stand-ins and unfinished draws of the last batch are told FAIL, the COMPLETE
        trials not in the copy yet are copied, and each RUNNING one gets a RUNNING stand-in.

        Called before every batch, with no trial of this worker's batch RUNNING among ``trials``
        (its RUNNING draws stand for them).
        """
        from optuna.trial import TrialState, create_trial

        for tid in self._open:
            self._tell(tid, TrialState.FAIL)
        self._open.clear()
        new = sorted((t for t in trials if t.state == TrialState.COMPLETE and t.number not in self._seen), key=lambda t: t.number)
        for t in new:
            self._seen.add(t.number)
            key = self._key(t.params) if len(t.params) == len(self._variables) else None
            if key is not None and self._own[key] > 0:  # this worker's draw, already told in the copy
                self._own[key] -= 1
                continue
            self.study.add_trial(create_trial(values=t.values, params=t.params, distributions=t.distributions, system_attrs=t.system_attrs))
        for t in sorted((t for t in trials if self._pending and t.state == TrialState.RUNNING), key=lambda t: t.number):
            # its relative parameters (system attributes) or parameters are what TPE and GP read
            stand_in = create_trial(state=TrialState.RUNNING, params=t.params, distributions=t.distributions, system_attrs=t.system_attrs)
            self._open.append(self.storage.create_new_trial(self._study_id, template_trial=stand_in))

    def draw(self) -> tuple[dict[str, float], dict[str, Any]]:
        """One trial's parameters (the problem's variables) and the system attributes the sampler set;
        the draw stays RUNNING in the copy until :meth:`finish` or the next :meth:`sync`."""
        t = self.study.ask(fixed_distributions=self._space)  # suggests every variable, in order
        tid = self.storage.get_trial_id_from_study_id_trial_number(self._study_id, t.number)
        frozen = self.storage.get_trial(tid)  # the copy's own record (Trial.params deep-copies)
        params = {v.name: float(frozen.params[v.name]) for v in self._variables}
        attrs = frozen.system_attrs
        self._open.append(tid)
        self.last = tid
        return params, dict(attrs)

    def finish(self, draw: int, values: list[float] | None, system_attrs: dict[str, Any]) -> None:
        """Tell the draw ``draw`` (:attr:`last` after its :meth:`draw`) in the copy: COMPLETE with
        ``values`` and the extra ``system_attrs`` (the constraints), or FAIL when ``values`` is None."""
        from optuna.trial import TrialState

        tid = draw
        self._open.remove(tid)
        if values is None:
            self._tell(tid, TrialState.FAIL)
            return
        for attr, value in system_attrs.items():
            self.storage.set_trial_system_attr(tid, attr, value)
        self._tell(tid, TrialState.COMPLETE, values)
        self._own[self._key(self.storage.get_trial(tid).params)] += 1
