"""The built wheel, installed with its extras into a new virtual environment, used with no repository (issue 23).

The wheel is built from this tree (``pip wheel --no-deps --no-build-isolation``: setuptools and wheel
come with the test extra, so no network is needed) and installed as ``WHEEL[all]`` into a new
virtual environment in a temporary folder; the commands then run from another temporary folder
with ``PYTHONPATH`` unset, so only the installed package can answer.

Dependencies: by default the new environment sees the dependencies already installed in this one
(a ``.pth`` file naming a folder of links to this environment's site-packages, mounttune's own
entries left out) and pip installs with ``--no-index``, so it resolves ``mounttune[all]``'s
requirements, extras included, against them without downloading anything; ``mounttune`` itself
comes from the wheel alone. ``MOUNTTUNE_WHEEL_FROM_REGISTRY=1`` installs everything from the package
registry instead (an isolated environment: 5 min 41 s here on 2026-12-18 under a load average of
about 11, so it is not part of ``make test``). The default mode took 49–108 s here (load average 8–10).
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FROM_REGISTRY = os.environ.get("MOUNTTUNE_WHEEL_FROM_REGISTRY") == "1"


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 600) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    return proc


def _borrowed_site(target: Path) -> Path:
    """A folder of links to this environment's site-packages entries, mounttune's own left out."""
    target.mkdir()
    here = Path(next(p for p in site.getsitepackages() if p.startswith(sys.prefix)))
    for entry in here.iterdir():
        if entry.name.startswith(("mounttune", "__editable__")) or entry.suffix == ".pth":
            continue  # the editable install of this repository, and .pth hooks (not processed there anyway)
        (target / entry.name).symlink_to(entry)
    return target


@pytest.mark.slow
def test_wheel_with_extras_in_a_fresh_environment(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["MPLBACKEND"] = "Agg"
    # built from a copy of the sources: setuptools' build/ folder in the tree could carry stale files
    source = tmp_path / "source"
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copyfile(ROOT / name, source / name)
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", *([] if FROM_REGISTRY else ["--no-build-isolation"]),
          "--wheel-dir", str(dist), str(source)], tmp_path, env)
    (wheel,) = dist.glob("mounttune-*.whl")

    # every file of the ready studies is in the wheel, byte for byte
    shipped = ROOT / "src" / "mounttune" / "studies"
    with zipfile.ZipFile(wheel) as zf:
        names = {n for n in zf.namelist() if n.startswith("mounttune/studies/")}
        expected = {f"mounttune/studies/{p.relative_to(shipped).as_posix()}" for p in shipped.rglob("*")
                    if p.is_file() and "__pycache__" not in p.parts}
        assert names == expected
        assert all(zf.read(n) == (shipped / n.removeprefix("mounttune/studies/")).read_bytes() for n in names)
        metadata = zf.read(next(n for n in zf.namelist() if n.endswith(".dist-info/METADATA"))).decode()
    for extra in ("postgresql", "dashboard", "all"):
        assert f"Provides-Extra: {extra}" in metadata

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], tmp_path, env)
    py = venv / "bin" / "python"
    if FROM_REGISTRY:
        _run([str(py), "-m", "pip", "install", "--quiet", f"{wheel}[all]"], tmp_path, env, timeout=1800)
    else:
        borrowed = _borrowed_site(tmp_path / "borrowed")
        purelib = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path, env).stdout.strip())
        (purelib / "zz_borrowed.pth").write_text(f"{borrowed}\n")  # after the environment's own entries
        _run([str(py), "-m", "pip", "install", "--quiet", "--no-index", f"{wheel}[all]"], tmp_path, env)

    work = tmp_path / "work"  # no repository here: no studies/, no src/
    work.mkdir()
    exe = str(venv / "bin" / "mounttune")
    where = _run([str(py), "-c", "import mounttune, psycopg2, optuna_dashboard; print(mounttune.__file__)"], work, env).stdout.strip()
    assert Path(where).is_relative_to(venv), where  # the installed wheel, not this tree

    listed = _run([exe, "studies", "--json"], work, env)
    names_listed = [s["name"] for s in json.loads(listed.stdout)]
    assert names_listed == sorted(p.stem for p in shipped.glob("*.toml"))
    assert _run([exe, "--version"], work, env).stdout.startswith("mounttune ")

    init = _run([exe, "init", "vehicle", "mine"], work, env)
    assert (work / "mine" / "vehicle.toml").read_bytes() == (shipped / "vehicle.toml").read_bytes(), init.stdout
    refused = subprocess.run([exe, "init", "vehicle", "mine"], cwd=work, env=env, capture_output=True, text=True)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1

    # the packaged vehicle study by name (100 trials instead of its 1000: the run, not the front, is tested here)
    _run([exe, "pareto", "vehicle", "--trials", "100", "--out", str(work / "out")], work, env)
    front = json.loads((work / "out" / "front.json").read_text())
    assert front["study"] == "vehicle" and front["provenance"]["optimizer"] == "optuna"
    assert {"front.json", "decision.json", "report.html", "study.toml", "pareto.svg"} <= {p.name for p in (work / "out").iterdir()}

    code = ("import mounttune, numpy as np; from importlib import resources; "
            "s = mounttune.load_study(str(resources.files('mounttune') / 'studies' / 'rubber-mount.toml')); "
            "car = mounttune.preset('seed-low', 'suspended', k3=np.array([20000.0, 32000.0])); "
            "r = mounttune.rms(car, mounttune.RoadSpectrum.iso('C', 20.0), ['contact_force']); "
            "print(s.name, mounttune.__version__, r.method['contact_force'], r.values['contact_force'].shape)")
    out = _run([str(py), "-c", code], work, env).stdout.split()
    assert out[0] == "rubber-mount" and out[2:] == ["exact", "H2", "(2,)"]
