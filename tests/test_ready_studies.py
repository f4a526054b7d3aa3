"""The ready studies shipped in the package (issue 23 item 2) and the version in every results folder (item 6).

``mounttune studies`` lists them, ``mounttune init NAME [DIR]`` copies one with the files it names,
``mounttune pareto NAME`` runs one by name (a file that exists wins over a name). The wheel itself is
tested in tests/test_wheel.py; here the editable install of the repository.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

from mounttune.design.catalogue import RUN_TIME_S, ready_studies, study_argument
from mounttune.design.study import load_study

ROOT = Path(__file__).resolve().parents[1]
PACKAGED = ROOT / "src" / "mounttune" / "studies"
VERSION = version("mounttune")  # the installed distribution's metadata, not mounttune's own reader


def test_repository_studies_folder_is_the_packaged_one() -> None:
    """``studies/`` at the root is the package's folder (a link), so every ``studies/NAME.toml`` path still works."""
    assert (ROOT / "studies").resolve() == PACKAGED.resolve()
    assert sorted(p.name for p in (ROOT / "studies").glob("*.toml")) == sorted(p.name for p in PACKAGED.glob("*.toml"))
    assert (ROOT / "studies" / "data" / "rubber-mount.csv").is_file()


def test_every_ready_study_is_listed_with_its_command_optimiser_and_run_time(cli) -> None:
    res = cli("studies", "--json")
    assert res.returncode == 0, res.stderr
    listed = {s["name"]: s for s in res.json()}
    assert sorted(listed) == sorted(p.stem for p in PACKAGED.glob("*.toml"))
    for name, s in listed.items():
        data = tomllib.loads((PACKAGED / f"{name}.toml").read_text(encoding="utf-8"))
        assert s["description"] == data["description"] and "\n" not in s["description"]
        if "designs" in data:
            assert (s["command"], s["optimizer"]) == ("compare", None)
        else:
            assert (s["command"], s["optimizer"]) == ("pareto", data["optimizer"]["method"])
        assert s["run_time_s"] is not None and s["run_time_s"] > 0, name
    table = cli("studies")
    assert table.returncode == 0 and table.stderr == ""
    assert all(f"\n{name} " in table.stdout for name in listed)


def test_run_times_are_the_benchmark_rounded() -> None:
    """The quoted run times are benchmarks/bench_studies.json's CPU times, rounded to two significant digits."""
    measured = json.loads((ROOT / "benchmarks" / "bench_studies.json").read_text())["cpu_time_s"]
    assert set(RUN_TIME_S) == set(measured) == {s.name for s in ready_studies()}
    for name, t in measured.items():
        digits = 1 - math.floor(math.log10(t))
        assert RUN_TIME_S[name] == round(t, digits), name


def test_init_copies_the_study_and_the_files_it_names(cli, tmp_path: Path) -> None:
    res = cli("init", "rubber-mount", "work")
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == "run it: mounttune pareto work/rubber-mount.toml"
    designs = cli("init", "compare", "c")
    assert designs.returncode == 0 and designs.stdout.splitlines()[-1] == "run it: mounttune compare c/compare.toml"
    copied = tmp_path / "work"
    assert sorted(str(p.relative_to(copied)) for p in copied.rglob("*") if p.is_file()) == ["data/rubber-mount.toml", "rubber-mount.toml"]
    for rel in ("rubber-mount.toml", "data/rubber-mount.toml"):
        assert (copied / rel).read_bytes() == (PACKAGED / rel).read_bytes()
    ours, shipped = load_study(copied / "rubber-mount.toml"), load_study(PACKAGED / "rubber-mount.toml")
    assert ours.car == shipped.car and ours.car_label == shipped.car_label  # the mount file resolved beside the copy
    # again: refused, one line, exit 2, nothing written
    again = cli("init", "rubber-mount", "work")
    assert again.returncode == 2 and again.stdout == "" and again.stderr.count("\n") == 1
    assert again.stderr.startswith("mounttune: error: DIR must not already hold rubber-mount.toml (init never overwrites")


def test_init_writes_nothing_when_any_target_exists(cli, tmp_path: Path) -> None:
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "rubber-mount.toml").write_text("mine\n")
    res = cli("init", "rubber-mount")  # DIR defaults to the working directory
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "data/rubber-mount.toml" in res.stderr
    assert not (tmp_path / "rubber-mount.toml").exists()
    assert (tmp_path / "data" / "rubber-mount.toml").read_text() == "mine\n"


@pytest.mark.parametrize("args, message", [
    (("init", "nope"), "NAME must name a ready study (co-design, compare, default,"),
    (("init", "default", "afile"), "DIR must be a folder (it is a file), got 'afile'"),
    (("pareto", "nope"), "study must be an existing TOML file or a ready study's name (co-design,"),
    (("pareto", "studies/nope.toml"), "study must be an existing TOML file, got 'studies/nope.toml'"),
])
def test_bad_names_are_one_line_exit_2(cli, tmp_path: Path, args: tuple[str, ...], message: str) -> None:
    (tmp_path / "afile").write_text("x")
    res = cli(*args)
    assert res.returncode == 2 and res.stdout == "" and res.stderr.count("\n") == 1
    assert res.stderr.startswith("mounttune: error: " + message), res.stderr


def test_an_existing_file_wins_over_a_ready_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert study_argument("vehicle") == PACKAGED / "vehicle.toml" or study_argument("vehicle").samefile(PACKAGED / "vehicle.toml")
    assert study_argument("vehicle.toml").samefile(PACKAGED / "vehicle.toml")
    (tmp_path / "vehicle.toml").write_text("name = 'mine'\n")  # as `mounttune init vehicle` leaves it
    assert study_argument("vehicle") == Path("vehicle.toml") and study_argument("vehicle.toml") == Path("vehicle.toml")
    (tmp_path / "vehicle").write_text("name = 'bare'\n")
    assert study_argument("vehicle") == Path("vehicle")


def _recorders(folder: Path) -> dict[str, str]:
    """The files of a results folder that record the mounttune version: JSON objects' ``mounttune_version``, HTML's generator."""
    out: dict[str, str] = {}
    for p in sorted(folder.iterdir()):
        if p.suffix == ".json":
            data = json.loads(p.read_text())
            if isinstance(data, dict) and "mounttune_version" in data:
                out[p.name] = data["mounttune_version"]
        elif p.suffix == ".html":
            found = re.search(r'<meta name="generator" content="mounttune ([^"]+)">', p.read_text())
            if found:
                out[p.name] = found[1]
    return out


def test_pareto_by_name_and_the_version_in_its_folder(cli, tmp_path: Path) -> None:
    res = cli("pareto", "default", "--points", "5", "--out", "r")
    assert res.returncode == 0, res.stderr
    front = json.loads((tmp_path / "r" / "front.json").read_text())
    assert front["study"] == "default" and (tmp_path / "r" / "study.toml").read_bytes() == (PACKAGED / "default.toml").read_bytes()
    # decision.json keeps exactly issue 20's layout; front.json beside it has the version
    assert _recorders(tmp_path / "r") == {"front.json": VERSION, "report.html": VERSION}


def test_version_in_compare_and_simulate_folders(cli, tmp_path: Path) -> None:
    res = cli("compare", "compare", "--out", "c")
    assert res.returncode == 0, res.stderr
    assert _recorders(tmp_path / "c") == {"compare.html": VERSION}
    sim = cli("simulate", "--road", "jump", "--duration", "2", "--out", "s")
    assert sim.returncode == 0, sim.stderr
    assert _recorders(tmp_path / "s") == {"summary.json": VERSION}


def test_version_flag(cli) -> None:
    res = cli("--version")
    assert res.returncode == 0 and res.stderr == "" and res.stdout == f"mounttune {VERSION}\n"


def test_changelog_top_entry_is_this_version() -> None:
    """CHANGELOG.md is kept: its newest entry is the version pyproject.toml declares."""
    import re

    declared = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]
    entries = re.findall(r"^## (\S+) — \d{4}-\d{2}-\d{2}$", (ROOT / "CHANGELOG.md").read_text(encoding="utf-8"), flags=re.MULTILINE)
    assert entries and entries[0] == declared == VERSION
