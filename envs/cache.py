"""Where sb3-aux keeps files it builds once and reuses (textures, the bundled dataset)."""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV_VAR = "SB3_AUX_CACHE"


def cache_dir() -> Path:
    """``$SB3_AUX_CACHE`` if set, else ``~/.cache/sb3-aux``; created on first use."""
    path = Path(os.environ.get(CACHE_ENV_VAR) or Path.home() / ".cache" / "sb3-aux").expanduser()
    path.mkdir(parents=True, exist_ok=True)
    return path
