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


# ----- a throwaway PostgreSQL cluster -------------------------------------------------------------
def _pg_bin() -> Path | None:
    import glob

    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if found:
        return Path(found[-1]).parent
    which = shutil.which("initdb")
    return Path(which).parent if which else None


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class PgCluster:
    """A PostgreSQL cluster of the machine's server binaries in a temporary directory, listening on a
    Unix socket only (``port`` names the socket file), run as the ``postgres`` user when we are root."""

    def __init__(self, bindir: Path) -> None:
        import pwd
        import tempfile

        self.bindir = bindir
        # short: Unix socket paths are limited to 107 bytes
        self.root = Path(tempfile.mkdtemp(prefix="mt-pg-", dir="/tmp"))
        self.data, self.sock = self.root / "data", self.root / "sock"
        self.sock.mkdir()
        self.prefix: list[str] = []
        if os.geteuid() == 0:
            pw = pwd.getpwnam("postgres")
            for d in (self.root, self.sock):
                os.chown(d, pw.pw_uid, pw.pw_gid)
            self.prefix = ["runuser", "-u", "postgres", "--"]
        self.port = _free_port()
        self._ctl("initdb", "-D", str(self.data), "-A", "trust", "-U", "postgres")
        self._databases = 0

    def _ctl(self, exe: str, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
        return subprocess.run(self.prefix + [str(self.bindir / exe), *args], check=check, capture_output=True, text=True, timeout=120)

    def start(self) -> None:
        # a throwaway cluster: no fsync (a clean "fast" stop, the only one the tests use, still writes everything)
        opts = f"-p {self.port} -k {self.sock} -c listen_addresses='' -c max_connections=200 -c fsync=off -c synchronous_commit=off"
        self._ctl("pg_ctl", "-D", str(self.data), "-o", opts, "-w", "-t", "60", "-l", str(self.root / "log"), "start")

    def stop(self, mode: str = "fast") -> None:
        self._ctl("pg_ctl", "-D", str(self.data), "-m", mode, "-w", "stop", check=False)

    def restart(self) -> None:
        """Stop the server (dropping every connection) and start it again."""
        self.stop("fast")
        self.start()

    def url(self, database: str = "postgres") -> str:
        return f"postgresql+psycopg2://postgres@/{database}?host={self.sock}&port={self.port}"

    def new_database(self) -> str:
        """A fresh, empty database (no optuna schema yet); its URL."""
        self._databases += 1
        name = f"db{self._databases}"
        self._ctl("createdb", "-h", str(self.sock), "-p", str(self.port), "-U", "postgres", name)
        return self.url(name)

    def remove(self) -> None:
        self.stop("immediate")
        shutil.rmtree(self.root, ignore_errors=True)


@pytest.fixture(scope="session")
def postgres() -> Any:
    """One throwaway PostgreSQL cluster for the session, stopped and removed afterwards."""
    bindir = _pg_bin()
    if bindir is None:
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) are not installed")
    pytest.importorskip("psycopg2", reason="psycopg2 (test extra) is not installed")
    cluster = PgCluster(bindir)
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.remove()


@pytest.fixture
def postgres_url(postgres: PgCluster) -> str:
    """The URL of a fresh database on the session's cluster."""
    return postgres.new_database()


@pytest.fixture(scope="module")
def chromium() -> str:
    """The system Chromium for the browser tests (playwright drives it; no browser is downloaded)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("Chromium not found on PATH (Debian: apt-get install chromium; .ci/run installs it)")
    pytest.importorskip("playwright.sync_api", reason="playwright not installed (pip install -e '.[test]')")
    return exe
