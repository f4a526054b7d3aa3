"""The ready studies shipped with mounttune: listed, found by name, copied to start from.

They are the files of ``mounttune/studies/`` in the installed package (in the repository
``src/mounttune/studies/``, which ``studies/`` at the repository's root points to): one TOML file per
study (``mounttune pareto``) or designs file (``mounttune compare``), and ``data/`` with the files they
name (a fitted mount file, its measured data and the script that wrote it). A file a study names is
relative to the study file, so the packaged copy and a copy made by :func:`copy_ready_study` both
resolve it.

A command argument that names an existing file is that file; otherwise it may be a ready study's name
(:func:`study_argument`), so ``mounttune pareto vehicle`` runs the packaged ``vehicle.toml`` unless a
file ``./vehicle`` exists.

Listing reads the files with :mod:`tomllib` only (no model is built): ``mounttune studies`` stays as
quick as ``mounttune --help``.
"""

from __future__ import annotations

import shutil
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["READY_DIR", "RUN_TIME_S", "ReadyStudy", "copy_ready_study", "ready_studies", "ready_study", "study_argument"]

READY_DIR = "studies"  # the folder of ready studies inside the package

# Run time (s) of the study's command with its own settings (``mounttune pareto NAME --out DIR``, for
# compare ``mounttune compare NAME --out DIR``), report included: the process's user + system CPU
# time, measured one study at a time by ``benchmarks/bench_studies.py`` (benchmarks/bench_studies.json,
# 2026-12-18, on the project's 2-core machine while other jobs kept its load average at 7-11; their
# wall times there were 2-5 x longer). On an idle machine the wall time is about the CPU time (the
# default study: 7.4 s CPU here, 5.98 s wall idle in benchmarks/bench_pareto.json). Rounded to two
# significant digits; tests/test_ready_studies.py keeps this table equal to the benchmark's file.
RUN_TIME_S: dict[str, float] = {
    "co-design": 5.3,
    "compare": 2.5,
    "default": 7.4,
    "heavy-motor": 6.9,
    "inerter-b3": 3.9,
    "inerter-mount": 4.6,
    "road-mix": 6.8,
    "robust": 56,
    "rubber-mount": 5.5,
    "three-objectives": 8.4,
    "vehicle": 19,
    "vehicle-robust": 18,
}


@dataclass(frozen=True)
class ReadyStudy:
    """One ready study of the package.

    Attributes
    ----------
    name : str
        The file's stem, the name ``mounttune pareto NAME`` and ``mounttune init NAME`` accept.
    description : str
        The file's ``description`` (one line).
    command : str
        The command that runs it: ``"pareto"`` (a study) or ``"compare"`` (a designs file, ``[[designs]]``).
    optimizer : str or None
        The study's ``[optimizer] method`` (``"grid"`` when it names none, as a study's default); None for
        a designs file.
    run_time_s : float or None
        Measured run time of its command (s, CPU time; :data:`RUN_TIME_S`); None when never measured.
    path : Path
        The packaged file.
    """

    name: str
    description: str
    command: str
    optimizer: str | None
    run_time_s: float | None
    path: Path


def _ready_dir() -> Path:
    return Path(str(resources.files("mounttune") / READY_DIR))


def _read(path: Path) -> dict[str, Any]:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def ready_studies() -> tuple[ReadyStudy, ...]:
    """Every ready study of the package, by name.

    Examples
    --------
    >>> [s.name for s in ready_studies()][:3]
    ['co-design', 'compare', 'default']
    >>> next(s for s in ready_studies() if s.name == "vehicle").optimizer
    'optuna'
    """
    out = []
    for path in sorted(_ready_dir().glob("*.toml"), key=lambda p: p.stem):
        data = _read(path)
        designs = "designs" in data
        method = data.get("optimizer", {}).get("method", "grid")
        out.append(ReadyStudy(
            name=path.stem,
            description=str(data.get("description", "")),
            command="compare" if designs else "pareto",
            optimizer=None if designs else str(method),
            run_time_s=RUN_TIME_S.get(path.stem),
            path=path,
        ))
    return tuple(out)


def ready_study(name: str, field: str = "study", rule: str = "name a ready study") -> ReadyStudy:
    """The ready study called ``name``.

    Raises
    ------
    InputError
        ``field`` when no ready study has that name: ``rule`` and the names.
    """
    studies = ready_studies()
    for study in studies:
        if study.name == name:
            return study
    raise InputError(field, name, f"{rule} ({', '.join(s.name for s in studies)}; see `mounttune studies`)")


def study_argument(value: str, field: str = "study") -> Path:
    """The file a command's study argument means: a file that exists wins over a ready study's name.

    ``value`` is taken as a path when that path exists or has a folder part (``studies/x.toml``: the
    loader then says what is wrong with it); a bare name is ``NAME.toml`` in the working directory
    when that file exists (the copy ``mounttune init NAME`` makes), else the ready study ``NAME``.

    Parameters
    ----------
    value : str
        The argument as typed: a path, or a ready study's name (``vehicle`` or ``vehicle.toml``).
    field : str
        Its name in an error message.

    Raises
    ------
    InputError
        When a bare ``value`` is neither an existing file nor a ready study's name.

    Examples
    --------
    >>> study_argument("vehicle").name
    'vehicle.toml'
    """
    path = Path(value)
    if path.exists() or len(path.parts) != 1:
        return path
    name = value.removesuffix(".toml")
    local = Path(name + ".toml")
    if local.is_file():
        return local
    try:
        return ready_study(name, field, "be an existing TOML file or a ready study's name").path
    except InputError as exc:  # echo the value as typed
        raise InputError(field, value, exc.rule) from None


def named_files(path: Path) -> tuple[str, ...]:
    """The files a study file names, as written (relative to it): mount file, vehicle file, event roads."""
    from .tables.car import vehicle_file_named

    data = _read(path)
    out: list[str] = []
    car = data.get("car")
    if isinstance(car, dict) and isinstance(car.get("mount"), str):
        out.append(car["mount"])
    vehicle = vehicle_file_named(data)
    if vehicle is not None:
        out.append(vehicle)
    for event in data.get("events", []) if isinstance(data.get("events"), list) else []:
        road = event.get("road") if isinstance(event, dict) else None
        if isinstance(road, str) and road.lower().endswith(".csv"):
            out.append(road)
    return tuple(out)


def copy_ready_study(name: str, folder: Path) -> list[Path]:
    """Copy the ready study ``name`` and the files it names into ``folder`` (created if missing).

    The files keep their paths relative to the study file (``data/rubber-mount.toml``), so the copy
    runs as the packaged study does. Nothing is written when any target exists.

    Returns
    -------
    list of Path
        The files written, the study file first.

    Raises
    ------
    InputError
        ``NAME`` for an unknown study; ``DIR`` when a target file exists (nothing is overwritten) or
        ``folder`` is a file.
    """
    study = ready_study(name, "NAME")
    base = study.path.parent
    sources = [study.path] + [base / f for f in named_files(study.path)]
    targets = [folder / src.relative_to(base) for src in sources]
    if folder.exists() and not folder.is_dir():
        raise InputError("DIR", str(folder), "be a folder (it is a file)")
    for target in targets:
        if target.exists():
            raise InputError("DIR", str(folder), f"not already hold {target.relative_to(folder)} (init never overwrites; remove it or choose another DIR)")
    for src, target in zip(sources, targets):
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, target)
    return targets
