"""Wall-clock cost of one policy forward (for ``rasls.bench``)."""

from __future__ import annotations

import time

import torch

from rasls.models.config import model_config
from rasls.models.observations import random_observation
from rasls.models.policy import make_actor

__all__ = ["policy_forward_ms"]


def policy_forward_ms(preset: str, num_nodes: int = 900, k: int = 20, num_features: int = 5,
                      repeats: int = 50, *, warmup: int = 5, num_threads: int | None = None,
                      seed: int = 0) -> float:
    """Mean milliseconds of one actor forward (logits and action) at batch ``[1]``.

    Builds ``make_actor(preset, num_features, k)`` on random valid observations of
    ``num_nodes`` nodes (:func:`rasls.models.observations.random_observation`), runs ``warmup``
    untimed forwards, then times ``repeats`` forwards under ``torch.no_grad()``. ``num_threads``
    sets torch's intra-op threads for the measurement (restored afterwards); ``None`` keeps the
    current setting.

    Example:
        >>> policy_forward_ms("cpu", num_nodes=50, k=4, repeats=2) > 0
        True
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    torch.manual_seed(seed)
    actor = make_actor(model_config(preset), num_features, k).eval()
    td = random_observation(num_nodes, k, num_features, batch_shape=(1,),
                            generator=torch.Generator().manual_seed(seed))
    previous = torch.get_num_threads()
    if num_threads is not None:
        torch.set_num_threads(num_threads)
    try:
        with torch.no_grad():
            for _ in range(warmup):
                actor(td)
            start = time.perf_counter()
            for _ in range(repeats):
                actor(td)
            elapsed = time.perf_counter() - start
    finally:
        torch.set_num_threads(previous)
    return 1000.0 * elapsed / repeats
