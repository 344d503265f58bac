"""Multi-head attention of each row over its own short list of rows, as fused CPU kernels.

The graph encoder's attention has, for every node, a list of at most ``k + 1`` keys (itself and
its neighbour slots). Computed with tensor operations, it either gathers an ``[M, S, d]``
tensor of keys and multiplies tiny per-row matrices (memory traffic, and per-row overheads), or
pads to a dense ``[A, A]`` attention per sample and masks most of it away (work that grows
with the square of the nodes). These numba kernels walk the lists instead: for each row and
head, the scores of its listed rows, their softmax and the weighted sum of their values, and
the exact gradients of all three inputs, without materialising anything larger than the
inputs.

The kernels run on as many threads as torch does (``torch.get_num_threads()``): the forward pass
splits the rows between them, the backward pass the heads (each head's gradients are written by
one thread only, so the scattered accumulation into keys and values needs no locks). With one
torch thread (training's learner and every collector worker) they run compiled without
parallelism, so numba's OpenMP pool is never started: GNU OpenMP does not survive ``fork``, and
collector workers may be forked.

:class:`SlotAttention` is the ``torch.autograd.Function``; :func:`slot_attention` its entry
point. CPU float32 tensors only (the encoder uses the dense form on other devices).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
import torch
from torch import Tensor

__all__ = ["SlotAttention", "slot_attention"]


def _forward_kernel(qkv: np.ndarray, slots: np.ndarray, scale: float, out: np.ndarray,
                    weights: np.ndarray, row_groups: int) -> None:
    """``out[m, h] = sum_s w[m, s, h] v[slots[m, s], h]`` with ``w`` the softmax over the listed
    rows of ``scale * q[m, h] . k[slots[m, s], h]``; ``slots[m, s] < 0`` is not listed (weight
    0). ``qkv``: C-contiguous ``[M, 3, H, D]`` (queries, keys, values); ``out``: ``[M, H, D]``;
    ``weights``: ``[M, S, H]`` (kept for the backward). Indexed on the 4-d array itself, so
    that the innermost loops run over contiguous memory and vectorise. The rows are split into
    ``row_groups`` contiguous runs, one per thread (1: a single pass in row order)."""
    rows, _, heads, width = qkv.shape
    listed = slots.shape[1]
    per_group = -(-rows // row_groups)
    for group in numba.prange(row_groups):
        scores = np.empty(listed, dtype=np.float32)
        for m in range(group * per_group, min(rows, (group + 1) * per_group)):
            for h in range(heads):
                top = -np.inf
                for s in range(listed):
                    j = slots[m, s]
                    if j < 0:
                        continue
                    acc = np.float32(0.0)
                    for e in range(width):
                        acc += qkv[m, 0, h, e] * qkv[j, 1, h, e]
                    scores[s] = acc * scale
                    top = max(top, scores[s])
                total = np.float32(0.0)
                for s in range(listed):
                    if slots[m, s] < 0:
                        weights[m, s, h] = 0.0
                    else:
                        weights[m, s, h] = math.exp(scores[s] - top)
                        total += weights[m, s, h]
                for e in range(width):
                    out[m, h, e] = 0.0
                for s in range(listed):
                    j = slots[m, s]
                    if j < 0:
                        continue
                    w = weights[m, s, h] / total
                    weights[m, s, h] = w
                    for e in range(width):
                        out[m, h, e] += w * qkv[j, 2, h, e]


def _backward_kernel(qkv: np.ndarray, slots: np.ndarray, scale: float, weights: np.ndarray,
                     grad_out: np.ndarray, grad_qkv: np.ndarray, head_groups: int) -> None:
    """The gradient of :func:`_forward_kernel` with respect to ``qkv`` (keys and values
    accumulated over every row that lists them; ``grad_qkv`` zeroed by the caller). The heads
    are split into ``head_groups`` groups, one per thread, each walking every row for its own
    heads (so no two threads write one gradient entry); with 1, one pass over the rows."""
    rows, _, heads, width = qkv.shape
    listed = slots.shape[1]
    per_group = -(-heads // head_groups)
    for group in numba.prange(head_groups):
        grad_w = np.empty(listed, dtype=np.float32)
        for m in range(rows):
            for h in range(group * per_group, min(heads, (group + 1) * per_group)):
                mean = np.float32(0.0)
                for s in range(listed):
                    j = slots[m, s]
                    if j < 0:
                        continue
                    acc = np.float32(0.0)
                    w = weights[m, s, h]
                    for e in range(width):
                        acc += grad_out[m, h, e] * qkv[j, 2, h, e]
                        grad_qkv[j, 2, h, e] += w * grad_out[m, h, e]
                    grad_w[s] = acc
                    mean += w * acc
                for s in range(listed):
                    j = slots[m, s]
                    if j < 0:
                        continue
                    grad_score = weights[m, s, h] * (grad_w[s] - mean) * scale
                    for e in range(width):
                        grad_qkv[m, 0, h, e] += grad_score * qkv[j, 1, h, e]
                        grad_qkv[j, 1, h, e] += grad_score * qkv[m, 0, h, e]


_KERNEL_OPTIONS = {"nogil": True, "fastmath": True}
_SERIAL = tuple(numba.njit(cache=True, **_KERNEL_OPTIONS)(k)
                for k in (_forward_kernel, _backward_kernel))
# Not cached: numba's on-disk cache keys a function by its source, not by ``parallel``.
_PARALLEL = tuple(numba.njit(parallel=True, **_KERNEL_OPTIONS)(k)
                  for k in (_forward_kernel, _backward_kernel))


def _kernels() -> tuple[Any, Any, int]:
    """The (forward, backward) kernels for torch's thread count and that count: serial for one
    thread, else parallel on that many threads (capped at numba's pool)."""
    threads = max(1, min(torch.get_num_threads(), numba.config.NUMBA_NUM_THREADS))
    if threads == 1:
        return (*_SERIAL, 1)
    numba.set_num_threads(threads)
    return (*_PARALLEL, threads)


class SlotAttention(torch.autograd.Function):
    """``forward(qkv, slots, scale)``: ``qkv`` float32 ``[M, 3, H, D]`` on the CPU (queries,
    keys and values of every row), ``slots`` int64 ``[M, S]`` (row indices; negative: no slot),
    returns ``[M, H, D]``. Differentiable in ``qkv``."""

    @staticmethod
    def forward(ctx: Any, qkv: Tensor, slots: Tensor, scale: float) -> Tensor:
        qkv = qkv.detach().contiguous()
        slots = slots.contiguous()
        rows, _, heads, width = qkv.shape
        out = qkv.new_empty(rows, heads, width)
        weights = qkv.new_empty(rows, slots.shape[1], heads)
        forward, _, threads = _kernels()
        forward(qkv.numpy(), slots.numpy(), float(scale), out.numpy(), weights.numpy(),
                min(threads, rows))
        ctx.save_for_backward(qkv, slots, weights)
        ctx.scale = float(scale)
        return out

    @staticmethod
    def backward(ctx: Any, grad_out: Tensor) -> tuple[Tensor | None, ...]:
        qkv, slots, weights = ctx.saved_tensors
        grad_qkv = torch.zeros_like(qkv)
        _, backward, threads = _kernels()
        backward(qkv.numpy(), slots.numpy(), ctx.scale, weights.numpy(),
                 grad_out.detach().contiguous().numpy(), grad_qkv.numpy(),
                 min(threads, qkv.shape[2]))
        return grad_qkv, None, None


def slot_attention(qkv: Tensor, slots: Tensor, scale: float) -> Tensor:
    """Each row's multi-head attention over the rows of its slot list (see
    :class:`SlotAttention`): ``qkv [M, 3, H, D]``, ``slots [M, S]``, returns ``[M, H, D]``.

    Example:
        >>> rows = torch.eye(3).view(3, 1, 1, 3).expand(3, 3, 1, 3)  # q = k = v
        >>> slots = torch.tensor([[0, 1], [1, -1], [2, 0]])
        >>> slot_attention(rows, slots, scale=0.0)[:, 0]  # equal scores: plain means
        tensor([[0.5000, 0.5000, 0.0000],
                [0.0000, 1.0000, 0.0000],
                [0.5000, 0.0000, 0.5000]])
    """
    return SlotAttention.apply(qkv, slots, scale)
