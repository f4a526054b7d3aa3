"""A results folder as ``mounttune pareto`` writes it, and as ``mounttune report`` reads it back.

Besides ``front.json``, ``front.csv`` and ``pareto.svg`` the folder holds what a report needs to be
rebuilt later without the original study file or a rerun:

``study.toml``
    a byte-for-byte copy of the study file (its sha256 is ``study_sha256`` in front.json);
``candidates.npz``
    every evaluated candidate: ``X`` (n, v), ``F`` (n, m), ``C`` (n, c) in SI units, and
    ``front_index`` (k,), the rows of the front among them;
``decision.json``
    the decision of the run (``mounttune.review.decision``: the recommended design, rounded,
    re-evaluated and checked over its tolerance box, its gains against every baseline, the
    warnings with their evidence, the rules applied), read back as ``Results.decision`` (None in
    a folder without one).

A study that names a mount file (``[car] mount = "file.toml"``) is read back with the mount table
front.json records under ``mount`` (the mount file itself is not copied).

A vehicle study that names a vehicle file (``[car] vehicle = "../cars/car.toml"``, relative to the
study file) gets the file copied byte for byte as ``vehicle.toml`` (``VEHICLE_FILE``), and its
``study.toml`` is the study file with that one string changed to ``"vehicle.toml"`` (every other
byte as the user wrote it), so the folder is read back without the original files, from any working
directory. front.json then also records ``vehicle_file`` (``file``, ``sha256``, ``named``: the path
as the study wrote it) and ``study_source_sha256`` (the sha256 of the study file as written);
``study_sha256`` is always that of ``study.toml`` in the folder.

``front.json`` gains ``format`` (``FORMAT``), ``mounttune_version``, ``study_sha256`` and
``study_file``; its other fields are unchanged. A folder written by another format or mounttune
version is refused (one line, exit 2) rather than misread.
"""

from __future__ import annotations

import hashlib
import io
import json
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..design.study import Study, parse_study, vehicle_file_named
from ..display import header, html_table
from ..errors import InputError
from ..optimizers.front import Candidates, Front, Provenance
from ..units import unit_of
from .front_json import check_front_json

__all__ = ["CANDIDATES_FILE", "DECISION_FILE", "FORMAT", "STUDY_FILE", "Results", "load_results", "provenance_fields", "study_sha256", "input_writers",
           "INPUT_FILES", "StudyCopy", "study_copy", "VEHICLE_FILE"]

FORMAT = "mounttune-results/1"


def _installed_version() -> str:
    """mounttune's version from the package metadata (as ``mounttune.__version__``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mounttune")
    except PackageNotFoundError:  # pragma: no cover - running from a bare source tree
        return "0+unknown"


__version__ = _installed_version()
STUDY_FILE = "study.toml"
CANDIDATES_FILE = "candidates.npz"
DECISION_FILE = "decision.json"  # the decision of the run, beside front.json (part of the result set)
VEHICLE_FILE = "vehicle.toml"  # a vehicle study's vehicle file, copied beside study.toml
INPUT_FILES: tuple[str, ...] = (STUDY_FILE, CANDIDATES_FILE, VEHICLE_FILE)  # what a report reads beside front.json


def study_sha256(data: bytes) -> str:
    """Hex sha256 of the study file's bytes."""
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class StudyCopy:
    """What a results folder keeps of a study: ``study.toml`` and the files the study names.

    Attributes
    ----------
    study : bytes
        ``study.toml`` as written into the folder: the study file's bytes, with a named vehicle
        file's path replaced by ``VEHICLE_FILE``.
    source_sha256 : str
        Hex sha256 of the study file as the user wrote it.
    vehicle : bytes or None
        The named vehicle file's bytes (``vehicle.toml`` in the folder), None for a preset.
    vehicle_named : str or None
        ``car.vehicle`` as the study file wrote it (relative to the study file).
    """

    study: bytes
    source_sha256: str
    vehicle: bytes | None = None
    vehicle_named: str | None = None


def study_copy(path: Path) -> StudyCopy:
    """The results folder's copy of the study file ``path`` (already validated by ``load_study``).

    Called before any work, so that a problem is one line and nothing is written.

    Raises
    ------
    InputError
        ``car.vehicle`` when the vehicle file cannot be read again, or when its path is not written
        as a one-line TOML string that can be replaced in the copy.
    """
    raw = path.read_bytes()
    data = tomllib.loads(raw.decode("utf-8"))
    named = vehicle_file_named(data)
    if named is None:
        return StudyCopy(raw, study_sha256(raw))
    file = path.parent / named
    try:
        vehicle = file.read_bytes()
    except OSError as exc:
        raise InputError("car.vehicle", named, f"name a readable vehicle file relative to the study file ({file}: {exc.strerror})") from None
    return StudyCopy(_renamed_vehicle(raw, data, named), study_sha256(raw), vehicle, named)


def _toml_basic(value: str) -> str:
    """``value`` as a TOML basic string (escapes as TOML 1.0 spells them)."""
    out = []
    for ch in value:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append({"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}.get(ch, f"\\u{ord(ch):04X}"))
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _renamed_vehicle(raw: bytes, data: dict[str, Any], named: str) -> bytes:
    """The study's bytes with the string token of ``car.vehicle`` replaced by ``"vehicle.toml"``.

    The token is found as text (a basic or literal string equal to ``named``); an occurrence is
    taken only if the edited text parses to the same tables with ``car.vehicle`` changed alone,
    so a comment or another key holding the same string is never edited.
    """
    if named == VEHICLE_FILE:
        return raw
    text = raw.decode("utf-8")
    want = {**data, "car": {**data["car"], "vehicle": VEHICLE_FILE}}
    tokens = [_toml_basic(named)] + (["'" + named + "'"] if "'" not in named and "\n" not in named else [])
    for token in tokens:
        start = text.find(token)
        while start >= 0:
            edited = text[:start] + '"' + VEHICLE_FILE + '"' + text[start + len(token):]
            try:
                if tomllib.loads(edited) == want:
                    return edited.encode("utf-8")
            except tomllib.TOMLDecodeError:
                pass
            start = text.find(token, start + 1)
    raise InputError("car.vehicle", named, "be written as a one-line TOML string (\"...\" or '...') so that the results "
                     "folder's copy of the study can name its copy of the vehicle file")


def provenance_fields(copy: StudyCopy) -> dict[str, Any]:
    """The fields ``mounttune pareto`` adds to front.json so that a report can check what it reads."""
    fields: dict[str, Any] = {
        "format": FORMAT,
        "mounttune_version": __version__,
        "study_sha256": study_sha256(copy.study),
        "study_file": STUDY_FILE,
    }
    if copy.vehicle is not None:
        fields["study_source_sha256"] = copy.source_sha256
        fields["vehicle_file"] = {"file": VEHICLE_FILE, "sha256": study_sha256(copy.vehicle), "named": copy.vehicle_named}
    return fields


def input_writers(out: Path, copy: StudyCopy, front: Front) -> dict[Path, Callable[[Path], object]]:
    """Writers of ``study.toml``, ``candidates.npz`` and (a named vehicle file) ``vehicle.toml`` for
    the results folder ``out``, to go into the run's all-or-nothing result set
    (:func:`mounttune.report.files.write_set`; :func:`~mounttune.report.pareto.write_results`
    removes an older run's ``vehicle.toml`` that this one does not write)."""
    cand = front.candidates
    buf = io.BytesIO()
    # uncompressed: the default study's 160 000 candidates compress only to 61 % (6.3 of 10.2 MB)
    # in 1.25 s, against 0.03 s to store them (measured on the 2-core CI machine)
    np.savez(
        buf,
        X=np.asarray(cand.X, dtype=float),
        F=np.asarray(cand.F, dtype=float),
        C=np.asarray(cand.C, dtype=float),
        front_index=np.asarray(front.candidate_index, dtype=np.int64),
    )
    data = buf.getvalue()
    writers: dict[Path, Callable[[Path], object]] = {
        out / STUDY_FILE: lambda tmp: tmp.write_bytes(copy.study), out / CANDIDATES_FILE: lambda tmp: tmp.write_bytes(data)}
    vehicle = copy.vehicle
    if vehicle is not None:
        writers[out / VEHICLE_FILE] = lambda tmp: tmp.write_bytes(vehicle)
    return writers


@dataclass(frozen=True)
class Results:
    """A results folder read back (:func:`load_results`).

    Attributes
    ----------
    folder : Path
        The results folder.
    data : dict
        front.json's content (``docs/optimisation.md`` lists its fields).
    study : Study
        The study, parsed from the folder's ``study.toml``.
    study_text : str
        ``study.toml`` as written.
    front : Front
        The front rebuilt from ``candidates.npz`` (checked against front.json).
    decision : dict or None
        decision.json's content; None when the folder has none.

    Examples
    --------
    >>> import contextlib, io, tempfile
    >>> from mounttune.cli import main
    >>> out = tempfile.mkdtemp()
    >>> with contextlib.redirect_stdout(io.StringIO()):  # a 12 × 12 grid of the default study
    ...     status = main(["pareto", "--points", "12", "--no-report", "--no-plot", "--out", out])
    >>> status
    0
    >>> res = load_results(out)
    >>> res.study.name, res.front.provenance.evaluations, len(res.front) == len(res.data["front"])
    ('default', 144, True)
    >>> "<th>k3 (N/m)</th>" in res._repr_html_()
    True
    """

    folder: Path
    data: dict[str, Any]
    study: Study
    study_text: str
    front: Front
    decision: dict[str, Any] | None = None

    def to_html(self, max_rows: int = 50) -> str:
        """The results as escaped HTML (what Jupyter shows): the run, the recommended design, the front.

        Parameters
        ----------
        max_rows : int
            At most this many rows of the front (evenly spaced; see :meth:`Front.to_html <mounttune.Front.to_html>`).

        Returns
        -------
        str
            Three ``<table>`` elements: the run (study, optimiser, evaluations, wall time), the
            recommended design of decision.json (when the folder has one) and the front, every
            column headed with its unit (a constraint's is its metric's).
        """
        s, prov = self.study, self.front.provenance
        run_rows: list[list[Any]] = [
            ["study", s.name], ["description", s.description], ["model", s.model], ["folder", str(self.folder)],
            ["optimizer", prov.optimizer], ["seed", "" if prov.seed is None else prov.seed],
            ["evaluations", prov.evaluations], ["front designs", len(self.front)],
            ["wall time (s)", float(self.data.get("wall_time_s", prov.wall_time))],
            ["mounttune", str(self.data.get("mounttune_version", ""))],
        ]
        parts = [html_table(["results folder", "value"], run_rows, f"Results of study {s.name}")]
        units = {c.name: unit_of(c.metric) for c in s.constraints}
        rec = (self.decision or {}).get("recommended")
        if isinstance(rec, dict):
            names = [*rec.get("design", {}), *rec.get("objectives", {}), *rec.get("constraints", {})]
            values = [*rec.get("design", {}).values(), *rec.get("objectives", {}).values(), *rec.get("constraints", {}).values()]
            parts.append(html_table([header(n, units.get(n)) for n in names], [values], f"Recommended design ({rec.get('name', '')}, rounded)"))
        parts.append(self.front.to_html(units, max_rows))
        return "".join(parts)

    def _repr_html_(self) -> str:
        return self.to_html()


def load_results(folder: str | Path) -> Results:
    """Read and check a results folder; raise :class:`~mounttune.InputError` (one line) on any problem.

    Parameters
    ----------
    folder : str or Path
        A folder written by ``mounttune pareto`` (``--out``, default ``results/<study>``).

    Returns
    -------
    Results
        front.json, the study, the rebuilt front and the decision; refused (``InputError``) when a
        file is missing, changed since the run, or written by another format or mounttune version.

    Examples
    --------
    >>> load_results("no/such/folder")
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: RESULTS_DIR must be an existing results folder written by mounttune pareto, got 'no/such/folder'

    A folder written by ``mounttune pareto`` is read back as in :class:`Results`.
    """
    d = Path(folder)
    if not d.is_dir():
        raise InputError("RESULTS_DIR", str(folder), "be an existing results folder written by mounttune pareto")
    fj = d / "front.json"
    if not fj.is_file():
        raise InputError(str(fj), "missing", "exist (run mounttune pareto --out DIR first)")
    try:
        data = json.loads(fj.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(fj), "unreadable", f"be valid JSON ({exc})") from None
    except RecursionError:
        raise InputError(str(fj), "unreadable", "be valid JSON nested less deeply than Python's parser allows") from None
    if not isinstance(data, dict):
        raise InputError(str(fj), type(data).__name__, "hold a JSON object")
    fmt = data.get("format")
    if fmt != FORMAT:
        raise InputError(f"{fj} format", fmt, f"be {FORMAT!r} (results of mounttune {__version__}; rerun mounttune pareto)")
    version = data.get("mounttune_version")
    if version != __version__:
        raise InputError(f"{fj} mounttune_version", version, f"be {__version__!r}, this mounttune (rerun mounttune pareto)")
    check_front_json(data, str(fj))  # every field a reader uses has its JSON type from here on
    sp = d / str(data.get("study_file", STUDY_FILE))
    if not sp.is_file():
        raise InputError(str(sp), "missing", "exist (mounttune pareto copies the study there)")
    raw = sp.read_bytes()
    if study_sha256(raw) != data.get("study_sha256"):
        raise InputError(f"{sp} sha256", study_sha256(raw), f"equal front.json's study_sha256 {data.get('study_sha256')!r}")
    try:
        text = raw.decode("utf-8")
        table = tomllib.loads(text)
    except UnicodeDecodeError as exc:
        raise InputError(str(sp), f"byte {exc.start}", "be UTF-8 text (a study file is TOML)") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(sp), "unreadable", f"be valid TOML ({exc})") from None
    named = vehicle_file_named(table)
    if named is not None:
        _check_vehicle_copy(d, data, named)
    car = table.get("car")
    if isinstance(car, dict) and isinstance(car.get("mount"), str) and isinstance(data.get("mount"), dict):
        # a study naming a mount file: front.json holds the mount as used (the file is not copied)
        table["car"] = {**car, "mount": data["mount"]}
    study = parse_study(table, default_name=str(data.get("study", "study")), path=sp)
    front = _front(d, data, study)
    return Results(d, data, study, text, front, _read_decision(d / DECISION_FILE))


def _read_decision(path: Path) -> dict[str, Any] | None:
    """decision.json's object, None without the file; InputError (one line) when it is not one."""
    if not path.is_file():
        return None
    try:
        decision = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(path), "unreadable", f"be valid JSON ({exc})") from None
    if not isinstance(decision, dict) or not {"recommended", "warnings", "rules"} <= set(decision):
        raise InputError(str(path), type(decision).__name__, "hold the decision object (recommended, warnings, rules)")
    return decision


def _check_vehicle_copy(d: Path, data: dict[str, Any], named: str) -> None:
    """The vehicle file study.toml names must be the folder's copy, unchanged since the run."""
    rec = data.get("vehicle_file")
    if named != VEHICLE_FILE or not isinstance(rec, dict) or rec.get("file") != VEHICLE_FILE:
        raise InputError(f"{d / STUDY_FILE} car.vehicle", named, f"be the folder's copy {VEHICLE_FILE!r} recorded in front.json (rerun mounttune pareto)")
    vp = d / VEHICLE_FILE
    if not vp.is_file():
        raise InputError(str(vp), "missing", "exist (mounttune pareto copies the study's vehicle file there)")
    sha = study_sha256(vp.read_bytes())
    if sha != rec.get("sha256"):
        raise InputError(f"{vp} sha256", sha, f"equal front.json's vehicle_file sha256 {rec.get('sha256')!r}")


def _front(d: Path, data: dict[str, Any], study: Study) -> Front:
    path = d / CANDIDATES_FILE
    if not path.is_file():
        raise InputError(str(path), "missing", "exist (mounttune pareto writes it beside front.json)")
    try:
        with np.load(path, allow_pickle=False) as z:
            X, F, C, idx = (np.asarray(z[k]) for k in ("X", "F", "C", "front_index"))
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(str(path), "unreadable", f"be the candidates file mounttune pareto wrote ({exc})") from None
    variables = tuple(data.get("variables", {}))
    objectives = tuple(data.get("objectives", []))
    constraints = tuple(data.get("constraints", {}))
    if variables != study.variable_names or objectives != study.objectives:
        raise InputError(f"{d / 'front.json'} variables/objectives", f"{variables}/{objectives}", "match study.toml")
    if constraints != tuple(c.name for c in study.constraints):
        raise InputError(f"{d / 'front.json'} constraints", list(constraints), "name the constraints of study.toml")
    n = X.shape[0]
    if X.shape != (n, len(variables)) or F.shape != (n, len(objectives)) or C.shape != (n, len(constraints)):
        raise InputError(str(path), f"X{X.shape} F{F.shape} C{C.shape}", "match front.json's variables, objectives and constraints")
    if len(idx) != len(data.get("front", [])) or (idx.size and (idx.min() < 0 or idx.max() >= n)):
        raise InputError(str(path), f"front_index of {len(idx)} rows", f"index the {len(data.get('front', []))} front designs of front.json")
    p = data.get("provenance", {})
    prov = Provenance(
        optimizer=str(p.get("optimizer", "")), settings=dict(p.get("settings", {})), seed=p.get("seed"),
        evaluations=int(p.get("evaluations", n)), wall_time=float(p.get("wall_time_s", 0.0)), notes=str(p.get("notes", "")),
    )
    limits = np.array([data["constraints"][c]["max"] for c in constraints], dtype=float)
    cand = Candidates(X, F, C)
    status = tuple(str(r.get("status", "ok")) for r in data.get("front", []))
    front = Front(
        variables=variables, objectives=objectives, constraints=constraints, limits=limits,
        X=X[idx], F=F[idx], C=C[idx], status=status, candidates=cand, provenance=prov, candidate_index=idx,
    )
    # the candidates file and front.json must describe the same front
    for i, rec in enumerate(data.get("front", [])):
        stored = [rec[v] for v in variables] + [rec[o] for o in objectives]
        if stored != [float(x) for x in front.X[i]] + [float(f) for f in front.F[i]]:
            raise InputError(str(path), f"front row {i}", "hold the same designs as front.json (rerun mounttune pareto)")
    return front
