"""Shared fixtures: the CLI is tested as users run it, through the installed command."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _mounttune_command() -> list[str]:
    exe = Path(sys.executable).with_name("mounttune")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("mounttune")
    return [found] if found else [sys.executable, "-m", "mounttune.cli"]


class CliResult:
    def __init__(self, proc: subprocess.CompletedProcess[str]) -> None:
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.stderr = proc.stderr

    def json(self) -> Any:
        return json.loads(self.stdout)


@pytest.fixture
def cli(tmp_path: Path):
    """Run ``mounttune ARGS`` in a temporary working directory; returns a CliResult."""

    def run(*args: str, cwd: Path | None = None, timeout: float = 120.0) -> CliResult:
        env = dict(os.environ, MPLBACKEND="Agg")
        proc = subprocess.run(
            _mounttune_command() + list(args),
            cwd=cwd or tmp_path,
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env,
        )
        return CliResult(proc)

    return run
