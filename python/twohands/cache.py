"""Where the package caches what it builds (reachability maps, collision models)."""

from __future__ import annotations

import os
from pathlib import Path

from platformdirs import user_cache_dir


def cache_dir() -> Path:
    """The cache root: $TWOHANDS_CACHE_DIR, else the user cache directory; each cache keeps a subfolder."""
    override = os.environ.get("TWOHANDS_CACHE_DIR")
    if override:
        return Path(override)
    return Path(user_cache_dir("twohands"))
