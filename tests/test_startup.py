"""Start-up: a command imports what it uses (issue 21 item 4). No timing here: which modules load.

Each case runs ``mounttune ARGS`` in a new interpreter through ``mounttune.cli.main`` (what the
installed ``mounttune`` script calls), then prints the exit status, the command's output and the
names in ``sys.modules``. The times are in ``benchmarks/bench_startup.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

import pytest

from mounttune.cli import COMMANDS

# imported where first needed, never by `--help` or `rms --json` (each costs 0.1–1 s of start-up)
HEAVY = (
    "matplotlib", "casadi", "cvxpy", "optuna", "jinja2", "playwright", "psycopg2", "sqlalchemy", "tqdm",
    "scipy.special", "scipy.linalg", "scipy.optimize", "scipy.signal", "scipy.stats", "scipy.integrate",
)

PROBE = """
import contextlib, io, json, sys
from mounttune.cli import main
out, err = io.StringIO(), io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
    try:
        rc = main(sys.argv[1:])
    except SystemExit as exc:  # argparse's --help
        rc = exc.code
print(json.dumps({"rc": rc, "stdout": out.getvalue(), "stderr": err.getvalue(), "modules": sorted(sys.modules)}))
"""


def probe(*args: str) -> dict[str, Any]:
    """Exit status, stdout, stderr and the loaded module names of ``mounttune ARGS`` in a new process."""
    env = dict(os.environ, COLUMNS="300", MPLBACKEND="Agg")  # one help line per option: no wrapping
    proc = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, check=True, env=env, timeout=120)
    result: dict[str, Any] = json.loads(proc.stdout)
    return result


def loaded(modules: list[str], names: tuple[str, ...]) -> list[str]:
    """The ``names`` imported, as a package or one of its submodules."""
    return [n for n in names if any(m == n or m.startswith(n + ".") for m in modules)]


def test_top_level_help_imports_no_command_and_no_numpy() -> None:
    res = probe("--help")
    assert res["rc"] == 0 and res["stderr"] == ""
    assert res["stdout"].startswith("usage: mounttune")
    for name in COMMANDS:
        assert f"\n    {name} " in res["stdout"], name  # the sub-command list: name, then its help line
    assert [m for m in res["modules"] if m.startswith("mounttune.commands.")] == []
    assert loaded(res["modules"], HEAVY + ("numpy", "scipy", "importlib.metadata")) == []


def test_unknown_command_is_one_line_exit_2_without_importing_commands() -> None:
    res = probe("bogus")
    assert res["rc"] == 2 and res["stdout"] == ""
    assert res["stderr"].startswith("mounttune: error: argument command: invalid choice: 'bogus'")
    assert res["stderr"].count("\n") == 1
    assert [m for m in res["modules"] if m.startswith("mounttune.commands.")] == []


def test_rms_json_imports_no_heavy_library() -> None:
    res = probe("rms", "--json")
    assert res["rc"] == 0, res["stderr"]
    values = json.loads(res["stdout"])  # {motor: {output: RMS}} of the three structures
    assert set(values) == {"integral", "detached", "suspended"}
    assert loaded(res["modules"], HEAVY) == []
    assert sorted(m for m in res["modules"] if m.startswith("mounttune.commands.")) == ["mounttune.commands._car", "mounttune.commands.rms"]


def test_rms_table_prints_lift_off_without_scipy_special() -> None:
    """The table prints the lift-off probability, Φ of one design by the C library's erfc: no scipy.special."""
    res = probe("rms", "--motor", "suspended")
    assert res["rc"] == 0, res["stderr"]
    assert "lift_off_probability" in res["stdout"]
    assert loaded(res["modules"], HEAVY) == []


@pytest.fixture(scope="module")
def top_help() -> str:
    text: str = probe("--help")["stdout"]
    return text


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_help_works_without_heavy_libraries(name: str, top_help: str) -> None:
    res = probe(name, "--help")
    assert res["rc"] == 0 and res["stderr"] == "", res["stderr"]
    assert res["stdout"].startswith(f"usage: mounttune {name} ")
    description = res["stdout"].split("\n\n")[1]  # usage, blank line, the description
    line = next(t for t in top_help.splitlines() if t.startswith(f"    {name} "))
    assert line.split(maxsplit=1)[1] == description, f"{name}: its description is not its line in `mounttune --help`"
    assert "options:\n  -h, --help" in res["stdout"]
    assert loaded(res["modules"], HEAVY) == [], name
    imported = {m for m in res["modules"] if m.startswith("mounttune.commands.") and m != "mounttune.commands._car"}
    assert imported <= {f"mounttune.commands.{name.replace('-', '_')}", "mounttune.commands.pareto"}, imported  # limits uses pareto's default study


def test_help_through_the_installed_command(cli) -> None:
    res = cli("--help")
    assert res.returncode == 0 and res.stderr == ""
    assert all(name in res.stdout for name in COMMANDS)
    bad = cli("rms", "--speed", "abc")
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr == "mounttune: error: argument --speed: expected a number, got 'abc' (see 'mounttune rms --help')\n"


def test_studies_list_reads_files_only() -> None:
    """``mounttune studies`` reads the ready studies' TOML: no numpy, no heavy library, its own module only."""
    res = probe("studies")
    assert res["rc"] == 0 and res["stderr"] == "", res["stderr"]
    assert "\nvehicle " in res["stdout"] and "\ndefault " in res["stdout"]
    assert loaded(res["modules"], HEAVY + ("numpy", "scipy")) == []
    assert [m for m in res["modules"] if m.startswith("mounttune.commands.")] == ["mounttune.commands.studies"]


def test_version_imports_no_command() -> None:
    from importlib.metadata import version

    res = probe("--version")
    assert res["rc"] == 0 and res["stderr"] == ""
    assert res["stdout"] == f"mounttune {version('mounttune')}\n"  # the installed distribution's metadata
    assert [m for m in res["modules"] if m.startswith("mounttune.commands.")] == []
    assert loaded(res["modules"], HEAVY + ("numpy",)) == []
