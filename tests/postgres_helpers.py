"""A real PostgreSQL server for the tests that need one (Debian's ``postgresql`` package, which
``.ci/run`` installs): a throwaway cluster on a Unix socket, started once per test session."""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

PORT = 54329


def _server_binaries() -> Path | None:
    """The folder of ``initdb`` and ``pg_ctl`` (Debian keeps them under /usr/lib/postgresql/<v>/bin)."""
    on_path = shutil.which("initdb")
    if on_path:
        return Path(os.path.realpath(on_path)).parent
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    return Path(found[-1]).parent if found else None


@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """SQLAlchemy URL of a fresh database on a server of its own, stopped and removed after the session."""
    binaries = _server_binaries()
    if binaries is None:
        pytest.skip("PostgreSQL is not installed (Debian: apt-get install postgresql; .ci/run does it)")
    pytest.importorskip("psycopg2", reason="the PostgreSQL driver is a dev dependency: pip install -e '.[dev]'")
    # Not under pytest's temporary folder: that one is private to this user, and the server may run as another.
    folder = Path(tempfile.mkdtemp(prefix="sb3-aux-postgres-"))
    # PostgreSQL refuses to run as root: as root, run it as the package's postgres user.
    as_user = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
    if as_user:
        shutil.chown(folder, "postgres")
    data, socket_dir = folder / "data", folder

    def run(*command: str) -> None:
        subprocess.run([*as_user, *command], check=True, capture_output=True, text=True)

    run(str(binaries / "initdb"), "-D", str(data), "-A", "trust", "-U", "postgres")
    run(str(binaries / "pg_ctl"), "-D", str(data), "-l", str(folder / "server.log"), "-w", "start",
        "-o", f"-p {PORT} -k {socket_dir} -c listen_addresses=''")
    try:
        run(str(binaries / "createdb"), "-h", str(socket_dir), "-p", str(PORT), "-U", "postgres", "optuna")
        yield f"postgresql+psycopg2://postgres@/optuna?host={socket_dir}&port={PORT}"
    finally:
        run(str(binaries / "pg_ctl"), "-D", str(data), "-w", "-m", "immediate", "stop")
        shutil.rmtree(folder, ignore_errors=True)
