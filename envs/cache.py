"""Where sb3-aux keeps files it builds once and reuses (textures, the bundled dataset)."""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import sys
from pathlib import Path

CACHE_ENV_VAR = "SB3_AUX_CACHE"


def cache_dir() -> Path:
    """``$SB3_AUX_CACHE`` if set, else ``~/.cache/sb3-aux``; created on first use."""
    path = Path(os.environ.get(CACHE_ENV_VAR) or Path.home() / ".cache" / "sb3-aux").expanduser()
    path.mkdir(parents=True, exist_ok=True)
    return path


def source_files(module: str) -> dict[str, Path]:
    """Source file of ``module`` and of every module of its own top-level package that it imports,
    transitively (imports inside functions included), by module name. Nothing is imported.

    Packages' ``__init__`` files are not followed: they register and re-export, they do not make
    the files a module builds.
    """
    top_level = module.partition(".")[0]
    files: dict[str, Path] = {}
    pending = [module]
    while pending:
        name = pending.pop()
        if name in files:
            continue
        spec = _find_spec(name)
        if spec is None or not spec.has_location:
            raise ModuleNotFoundError(f"source_files: no source file for module {name!r}.")
        files[name] = Path(spec.origin)
        for node in ast.walk(ast.parse(files[name].read_bytes())):
            if isinstance(node, ast.Import):
                imported = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = importlib.util.resolve_name("." * node.level + (node.module or ""), name.rpartition(".")[0])
                imported = [base, *(f"{base}.{alias.name}" for alias in node.names)]
            else:
                continue
            for candidate in imported:
                if candidate.partition(".")[0] == top_level:
                    found = _find_spec(candidate)
                    if found is not None and found.submodule_search_locations is None:  # a module, not a package
                        pending.append(candidate)
    return files


def _find_spec(name: str) -> importlib.machinery.ModuleSpec | None:
    """``name``'s module spec as the import system would find it, without importing its parents
    (``importlib.util.find_spec`` imports them); ``None`` where ``name`` is no module."""
    parent = name.rpartition(".")[0]
    path = None
    if parent:
        parent_spec = _find_spec(parent)
        if parent_spec is None or parent_spec.submodule_search_locations is None:
            return None
        path = parent_spec.submodule_search_locations
    for finder in sys.meta_path:
        spec = finder.find_spec(name, path) if hasattr(finder, "find_spec") else None
        if spec is not None:
            return spec
    return None


@functools.cache
def source_digest(module: str) -> str:
    """Hex SHA-1 of the sources :func:`source_files` lists, taken once per process (the code it
    runs).

    Cached files carry it in their names, so an edit to the code that builds them (a texture, the
    house mesh, the renderer's camera) builds new files instead of reusing stale ones.
    """
    digest = hashlib.sha1()
    for name, path in sorted(source_files(module).items()):
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()
