"""The sampler's in-memory copy of a stored study (:class:`_Mirror`)."""

from __future__ import annotations

from typing import Any

from ..contract import Problem


class _Mirror:
    """A study's sampler, run on an in-memory copy of the study's trials (every store).

    Drawing a trial's parameters on a database itself makes the sampler read every unfinished
    trial of the study back (NSGA-II once or twice per trial: its parent population, its generation;
    TPE and GP on every draw: they take in-flight trials as pending points), and all workers'
    in-flight batches are unfinished: the cost per trial grows with the number of workers. Here the
    trials the worker counts before each batch anyway are copied into an in-memory study where the
    sampler draws; each draw becomes a RUNNING trial of the stored study holding its parameters and
    the sampler's system attributes (written through the storage: no ask, no suggest, no read-back).
    The journal and the in-memory store take the same path (one worker loop; on the journal one
    record per new trial instead of four).

    The copy holds what the sampler would read on the database while it draws the batch:

    * the COMPLETE trials, copied once each in number order with their system attributes
      (NSGA-II's generation, the constraints);
    * the batch drawn so far, RUNNING: TPE (``constant_liar``, optuna 5's default) and GP read the
      RUNNING trials and their relative parameters, so each draw of a batch sees the earlier ones
      (a draw told FAIL at once hid it from the later ones: their draws differed from the journal's);
    * stand-ins, RUNNING, for the RUNNING trials of the count (other workers' in-flight trials),
      as of that count — for TPE and GP only (``pending``): NSGA-II reads only COMPLETE trials.

    The batch and the stand-ins are told FAIL at the next :meth:`sync`, whose trials bring the
    completed ones back as COMPLETE copies: TPE, GP and NSGA-II read no FAIL trial, and the trials
    they read keep their order (number order on the database) in the copy for one worker. With
    several workers a trial that completes after higher-numbered ones is copied after them: the
    draws then take other random numbers from the same distribution, not the journal path's.
    """

    def __init__(self, sampler: Any, problem: Problem, pending: bool = True) -> None:
        import optuna

        self.storage = optuna.storages.InMemoryStorage()
        self.study = optuna.create_study(storage=self.storage, directions=["minimize"] * len(problem.objectives), sampler=sampler)
        self._study_id = self.storage.get_study_id_from_name(self.study.study_name)
        self._variables = problem.variables
        self._seen: set[int] = set()  # numbers of the database's COMPLETE trials copied
        self._open: list[int] = []  # numbers in the copy of its RUNNING trials (draws, stand-ins)
        self._pending = pending  # stand-ins for RUNNING trials (samplers that read them: TPE, GP)

    def sync(self, trials: list[Any]) -> None:
        """Bring the copy to ``trials`` (frozen trials of the database study, counted before the
        batch): the draws and stand-ins of the last batch are told FAIL, the COMPLETE trials not
        copied yet are copied, and each RUNNING one gets a RUNNING stand-in.

        Called before every batch, with no trial of this worker's batch RUNNING among ``trials``
        (its RUNNING draws stand for them).
        """
        from optuna.trial import TrialState, create_trial

        for number in self._open:
            self.study.tell(number, state=TrialState.FAIL)
        self._open.clear()
        new = sorted((t for t in trials if t.state == TrialState.COMPLETE and t.number not in self._seen), key=lambda t: t.number)
        for t in new:
            self.study.add_trial(create_trial(values=t.values, params=t.params, distributions=t.distributions, system_attrs=t.system_attrs))
            self._seen.add(t.number)
        for t in sorted((t for t in trials if self._pending and t.state == TrialState.RUNNING), key=lambda t: t.number):
            # its relative parameters (system attributes) or parameters are what TPE and GP read
            stand_in = create_trial(state=TrialState.RUNNING, params=t.params, distributions=t.distributions, system_attrs=t.system_attrs)
            self._open.append(self.storage.get_trial_number_from_id(self.storage.create_new_trial(self._study_id, template_trial=stand_in)))

    def draw(self) -> tuple[dict[str, float], dict[str, Any]]:
        """One trial's parameters (the problem's variables) and the system attributes the sampler set;
        the draw stays RUNNING in the copy until the next :meth:`sync`."""
        t = self.study.ask()
        params = {v.name: t.suggest_float(v.name, v.low, v.high, log=v.log) for v in self._variables}
        attrs = self.storage.get_trial_system_attrs(self.storage.get_trial_id_from_study_id_trial_number(self._study_id, t.number))
        self._open.append(t.number)
        return params, dict(attrs)
