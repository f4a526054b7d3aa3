"""Every example under ``examples/`` runs as a script from the repository root, as the docs say.

The examples are jupytext percent-format scripts; the documentation site executes the same files
as notebooks (``docs/_ext/mounttune_pages.py``), so an example that breaks fails here first. Each
run checks the exit status only: the numbers an example prints are the library's, tested in the
library's own test files.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_examples_exist() -> None:
    names = {p.stem for p in EXAMPLES}
    assert {"rms_sweep", "study_from_python", "vehicle_study", "results_folder", "robust_study"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# %% [markdown]\n# # "), f"{path.name}: not a jupytext percent script opening with a title cell"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    run = subprocess.run([sys.executable, str(path)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"{path.name} failed:\n{run.stderr[-3000:]}"
    assert run.stdout.strip(), f"{path.name} printed nothing"
