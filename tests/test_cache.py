"""The cache's source digests: which sources they cover, that an edit changes them, and the cached
files that carry them (the texture atlas; the default dataset's name is checked in
test_house_capture.py, where it is built)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from sb3_aux.envs import textures
from sb3_aux.envs.cache import source_digest, source_files


@pytest.fixture
def package(tmp_path, monkeypatch) -> Path:
    """A package ``digestpkg`` on ``sys.path`` whose module ``a`` imports ``b`` (absolute), ``e`` through
    ``b`` (relative), ``sub.d`` inside a function, a standard module and a name of ``b``; ``c`` is
    imported only by the package's ``__init__``."""
    root = tmp_path / "digestpkg"
    (root / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "from digestpkg import c\n",
        "a.py": ("import os\nfrom digestpkg import b\nfrom digestpkg.b import NAME\n\n"
                 "def f():\n    from digestpkg.sub.d import VALUE\n"),
        "b.py": "from .e import x\nNAME = 1\n",
        "c.py": "",
        "e.py": "x = 1\n",
        "sub/__init__.py": "",
        "sub/d.py": "VALUE = 2\n",
    }
    for name, text in files.items():
        (root / name).write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    source_digest.cache_clear()
    yield root
    source_digest.cache_clear()


def test_source_files_follow_the_imports_of_modules_and_import_nothing(package):
    files = source_files("digestpkg.a")
    assert set(files) == {"digestpkg.a", "digestpkg.b", "digestpkg.e", "digestpkg.sub.d"}
    assert files["digestpkg.sub.d"] == package / "sub" / "d.py"
    assert "digestpkg" not in sys.modules and "digestpkg.a" not in sys.modules


def test_source_digest_changes_with_an_imported_source_only(package):
    before = source_digest("digestpkg.a")
    (package / "c.py").write_text("changed = True\n")
    source_digest.cache_clear()
    assert source_digest("digestpkg.a") == before
    (package / "e.py").write_text("x = 2\n")
    source_digest.cache_clear()
    assert source_digest("digestpkg.a") != before


def test_a_missing_module_is_named():
    with pytest.raises(ModuleNotFoundError, match="'sb3_aux.envs.no_such_module'"):
        source_files("sb3_aux.envs.no_such_module")


def test_the_default_dataset_and_the_atlas_are_keyed_by_the_code_that_makes_them(tmp_path, monkeypatch):
    capture_sources = set(source_files("sb3_aux.envs.house_capture"))
    renderer = {"sb3_aux.envs.house_env", "sb3_aux.envs.house_scene", "sb3_aux.envs.house_layout",
                "sb3_aux.envs.textures", "sb3_aux.envs.dataset_format"}
    assert renderer <= capture_sources
    # The environment that reads the file is no part of making it: editing it reuses the file.
    assert not capture_sources & {"sb3_aux.envs.dataset_env", "sb3_aux.envs.augmentation", "sb3_aux.envs.dataset_tools"}
    # Of the shared modules only the atomic writer, which writes the files.
    assert not any(name.startswith(("sb3_aux.aux_a2c", "sb3_aux.common")) for name in capture_sources - {"sb3_aux.common.files"})
    assert set(source_files("sb3_aux.envs.textures")) == {"sb3_aux.envs.textures", "sb3_aux.envs.cache", "sb3_aux.common.files"}
    monkeypatch.setenv("SB3_AUX_CACHE", str(tmp_path))
    atlas = Path(textures.atlas_path())
    assert atlas.name == f"texture_atlas_{source_digest('sb3_aux.envs.textures')[:10]}.png" and atlas.exists()
