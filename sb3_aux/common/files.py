"""Atomic writes: a file the project writes is either absent, its old version, or complete.

Each write goes to a temporary name in the target's folder (``.<name>.<pid>.<random><suffix>``),
is flushed to disk, and is renamed over the target (``os.replace``, atomic on POSIX and Windows
within one file system); the folder is then synced so that the rename survives a power cut. A
process killed mid-write (SIGKILL cannot be caught) leaves only its temporary behind, which the
next write of the same target removes once its process is gone.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync(path: Path) -> None:
    with open(path, "rb") as file:
        os.fsync(file.fileno())


def _fsync_folder(folder: Path) -> None:
    if os.name == "posix":  # a folder cannot be opened for fsync on Windows
        descriptor = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(descriptor)
        finally:
            os.close(descriptor)


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's: alive
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporaries of ``path`` left by processes that no longer run; return them."""
    path = Path(path)
    removed = []
    for candidate in path.parent.glob(f".{path.name}.*"):
        parts = candidate.name[len(path.name) + 2:].split(".", 1)
        if parts[0].isdigit() and int(parts[0]) != os.getpid() and not _process_alive(int(parts[0])):
            candidate.unlink(missing_ok=True)
            removed.append(candidate)
    return removed


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None, keep_mode: bool = False) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to; on a clean exit it replaces ``path``.

    :param path: the file to write (its folder is created)
    :param suffix: the temporary's suffix, for writers that infer a format from it or append their
        own when it is missing (SB3 appends ``.zip`` / ``.pkl``); by default ``path``'s suffix
    :param keep_mode: keep the permissions the body gave the temporary (a copy's); otherwise the
        usual ones for a new file (0666 less the umask)
    :raises: whatever the body raises; the temporary is removed and ``path`` left as it was
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    descriptor, name = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=path.suffix if suffix is None else suffix,
                                        dir=path.parent)
    os.close(descriptor)
    temporary = Path(name)
    try:
        yield temporary
        if not keep_mode:
            os.chmod(temporary, 0o666 & ~_umask())  # mkstemp's 0600 would survive the rename
        _fsync(temporary)
        os.replace(temporary, path)
        _fsync_folder(path.parent)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return the path."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return Path(path)


def atomic_copy(source: str | os.PathLike, destination: str | os.PathLike) -> Path:
    """Copy a file (content and times) to ``destination`` atomically; ``shutil.copytree``'s
    ``copy_function`` signature."""
    with atomic_path(destination, keep_mode=True) as temporary:
        shutil.copy2(source, temporary)
    return Path(destination)


class _ZooYamlLoader(yaml.SafeLoader):
    """YAML's safe loader, plus the two Python tags rl-zoo3's ``args.yml`` / ``config.yml`` use: an
    OrderedDict as a list of pairs, and a tuple. Any other Python tag is refused: a file from
    elsewhere (an archived run) cannot make loading it run code, as rl-zoo3's own
    ``yaml.unsafe_load`` would."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return dict(pairs)


_ZooYamlLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)
_ZooYamlLoader.add_constructor("tag:yaml.org,2002:python/tuple", yaml.FullLoader.construct_python_tuple)


def read_run_yaml(path: Path) -> dict[str, Any]:
    """A run's ``args.yml`` or ``config.yml``.

    :raises ValueError: the file asks for a Python object other than rl-zoo3's OrderedDict
    """
    try:
        return dict(yaml.load(path.read_text(), Loader=_ZooYamlLoader) or {})
    except yaml.constructor.ConstructorError as error:
        where = f", line {error.problem_mark.line + 1}" if error.problem_mark else ""
        raise ValueError(f"{path}{where}: {error.problem}; sb3-aux reads run files with YAML's "
                         "safe loader, which builds no Python object but rl-zoo3's OrderedDicts and tuples: this file was not "
                         "written by rl-zoo3, or was changed since. Restore the run's own file, or drop the run") from None
