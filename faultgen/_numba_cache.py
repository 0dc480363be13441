"""Where numba keeps faultgen's compiled kernels: one directory per version of their sources.

numba's on-disk cache (``cache=True``) checks only the file of the cached
function itself: when ``model/bearing.py`` changes, the compiled
``solver/newmark.integrate`` that inlines it would still be loaded, stale. So
the cache directory is keyed by a hash of every module that holds numba
kernels; changing any of them compiles afresh. ``NUMBA_CACHE_DIR``, when set,
is left alone.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

_KERNEL_MODULES = ("model/bearing.py", "model/gear.py", "model/waviness.py", "solver/newmark.py")


def configure() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for name in _KERNEL_MODULES:
        try:
            digest.update((here / name).read_bytes())
        except OSError:
            return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "faultgen" / "numba"
    path = base / digest.hexdigest()[:16]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:  # no writable home: numba's own default (beside the sources)
        return
    import numba

    numba.config.CACHE_DIR = str(path)
