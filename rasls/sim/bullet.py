"""pybullet, imported without the build banner its C module prints on standard error.

``import pybullet`` writes ``pybullet build time: ...`` straight to file descriptor 2, past
``sys.stderr``; every command that builds a world would start with it (training three times,
once per process), and warnings and errors would drown in it. The simulator imports :data:`pb`
from here instead.
"""

from __future__ import annotations

import ctypes
import os
import sys
from types import ModuleType

__all__ = ["pb"]


def _import_quietly() -> ModuleType:
    """Import pybullet with file descriptor 2 pointed at ``os.devnull`` (the C library's output
    buffers flushed before it points back, in case the banner still sits in one)."""
    libc = ctypes.CDLL(None)
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet

        libc.fflush(None)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


pb = sys.modules.get("pybullet") or _import_quietly()
"""The ``pybullet`` module."""
