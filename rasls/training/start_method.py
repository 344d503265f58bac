"""The multiprocessing start method of one collector, without changing the process's default.

TorchRL's collectors take their workers' start method from the global default
(``torch.multiprocessing.get_start_method()``) when they start them. :func:`using_start_method`
sets it for the ``with`` block and puts the previous default back afterwards, so that a library
call (training, a benchmark) leaves the start method of a notebook or of other tests as it was.

Example:
    >>> import torch.multiprocessing as mp
    >>> before = mp.get_start_method(allow_none=True)
    >>> with using_start_method("spawn"):
    ...     mp.get_start_method()
    'spawn'
    >>> mp.get_start_method(allow_none=True) == before
    True
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch.multiprocessing as mp

__all__ = ["using_start_method"]


@contextlib.contextmanager
def using_start_method(name: str) -> Iterator[None]:
    """Make ``name`` (``spawn``, ``fork`` or ``forkserver``) the start method inside the block;
    restore the previous one (possibly unset) on leaving it."""
    previous = mp.get_start_method(allow_none=True)
    mp.set_start_method(name, force=True)
    try:
        yield
    finally:
        mp.set_start_method(previous, force=True)
