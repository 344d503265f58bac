"""Layout-matching reward ``r_o = alpha * Q_m`` (paper Sec. III-B, eq. (5)).

Newly discovered nodes that carry objects are grouped into clusters of equal semantic code. From
each cluster a search over the graph's edges reaches every node within ``depth`` hops (3 in the
paper); each previously explored node with a non-zero code whose classes match the cluster's
classes through the layout prior ``K`` counts 1 for that cluster. ``Q_m`` is the sum over
clusters.

Reading of the paper, fixed here:

- "the traversal is stopped, and the matching count is incremented by 1" is read as: a matching
  explored node is counted once per cluster however many of the cluster's nodes reach it, and the
  search reaches every node within ``depth`` hops (the authors' released search stopped after one
  hop; this one honours ``depth``).
- Edges are undirected: node ``i`` and ``j`` are joined when ``j`` is a valid neighbour slot of
  ``i`` or ``i`` one of ``j`` (a k-nearest-neighbour list need not be symmetric; the paper's
  collision-free edge is). The search passes through valid edges only, which join active nodes,
  and through any node they reach (explored or not, with or without objects).
- Two codes match when any class of one and any class of the other have ``K = 1``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from rasls.config import ConfigError, is_finite_number, require
from rasls.scene.model import SEMANTIC_CLASSES

from .keys import NEIGHBOR_MASK, NEIGHBORS, NODE_CODES, NODE_MASK, REWARD_TERMS
from .reward_term import RewardTermTransform
from .semantic import DEFAULT_PRIMES, prime_decode, validate_primes

LAYOUT_PAIRS: tuple[tuple[str, str], ...] = (
    ("office_desk", "office_chair"),
    ("breakfast_table", "breakfast_chair"),
    ("sofa", "coffee_table"),
    ("office_desk", "office_desk"),
    ("office_chair", "office_chair"),
    ("breakfast_chair", "breakfast_chair"),
    ("sofa", "sofa"),
)
"""The class pairs the paper expects near each other: a chair at a desk, a breakfast chair at a
breakfast table, a coffee table at a sofa, and the classes that stand in groups (rows of desks,
of office chairs, of breakfast chairs, sofas facing each other). Breakfast tables and coffee
tables are not self-paired: an office has one per corner, so a second one is not a layout cue."""

DEFAULT_DEPTH = 3
"""Graph hops searched from each cluster (the paper's "3-layer depth")."""
DEFAULT_ALPHA = 1.0
"""Reward per layout match."""
LAYOUT_TERM = (REWARD_TERMS, "layout")
"""Where :class:`LayoutMatchReward` writes ``r_o`` (``float32 [1]``)."""


def layout_prior(pairs: Sequence[tuple[str, str]] = LAYOUT_PAIRS,
                 classes: Sequence[str] = SEMANTIC_CLASSES) -> np.ndarray:
    """The symmetric bool matrix ``K [C, C]`` with ``K[i, j] = K[j, i] = True`` for each pair.

    Example:
        >>> k = layout_prior()
        >>> bool(k[0, 1]), bool(k[1, 0]), bool(k[0, 4])
        (True, True, False)
    """
    classes = list(classes)
    prior = np.zeros((len(classes), len(classes)), dtype=bool)
    for a, b in pairs:
        for name in (a, b):
            if name not in classes:
                raise ValueError(f"layout_prior: unknown class {name!r} in pair ({a!r}, {b!r}); "
                                 f"classes are {classes}")
        i, j = classes.index(a), classes.index(b)
        prior[i, j] = prior[j, i] = True
    return prior


DEFAULT_LAYOUT_PRIOR: np.ndarray = layout_prior()
"""``K`` over :data:`rasls.scene.model.SEMANTIC_CLASSES` from :data:`LAYOUT_PAIRS` (read-only)."""
DEFAULT_LAYOUT_PRIOR.flags.writeable = False


def _check(cond: bool, owner: str, name: str, rule: str) -> None:
    """Raise :class:`rasls.config.ConfigError` ``"<owner>.<name>: <rule>"`` unless ``cond``
    (for array arguments, whose value is too long to quote)."""
    if not cond:
        raise ConfigError(f"{owner}.{name}: {rule}")


def validate_prior(prior: np.ndarray | torch.Tensor | Sequence[Sequence[bool]],
                   primes: Sequence[int], owner: str = "layout_match_count") -> np.ndarray:
    """Check ``prior`` is a square, symmetric 0/1 matrix with one row per prime; return it bool."""
    if isinstance(prior, torch.Tensor):
        prior = prior.detach().cpu().numpy()
    k = np.asarray(prior)
    _check(k.ndim == 2 and k.shape[0] == k.shape[1], owner, "prior",
            f"must be a square [C, C] matrix, got shape {k.shape}")
    _check(k.dtype == np.bool_ or bool(np.all((k == 0) | (k == 1))), owner, "prior",
            "must hold only 0/1 (or bool) entries")
    k = k.astype(bool)
    _check(bool(np.array_equal(k, k.T)), owner, "prior", "must be symmetric (K == K.T)")
    _check(k.shape[0] == len(primes), owner, "prior",
            f"has {k.shape[0]} classes but there are {len(primes)} primes")
    return k


def _as_numpy(value: np.ndarray | torch.Tensor) -> np.ndarray:
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().numpy()
    return np.asarray(value)


def layout_match_count(neighbors: np.ndarray | torch.Tensor,
                       neighbor_mask: np.ndarray | torch.Tensor,
                       codes: np.ndarray | torch.Tensor,
                       new_nodes: np.ndarray | torch.Tensor,
                       explored_nodes: np.ndarray | torch.Tensor,
                       prior: np.ndarray | torch.Tensor = DEFAULT_LAYOUT_PRIOR,
                       primes: Sequence[int] = DEFAULT_PRIMES,
                       depth: int = DEFAULT_DEPTH) -> int:
    """``Q_m``: matches between clusters of new nodes and explored nodes within ``depth`` hops.

    Args:
        neighbors: int ``[N, k]`` node indices of each node's neighbour slots.
        neighbor_mask: bool ``[N, k]`` valid slots (edges, taken as undirected).
        codes: int ``[N]`` prime codes (0: no object).
        new_nodes: bool ``[N]`` nodes discovered this step; those with a non-zero code form one
            cluster per distinct code.
        explored_nodes: bool ``[N]`` nodes explored before this step (disjoint from
            ``new_nodes``); those with a non-zero code can match.
        prior: symmetric bool ``[C, C]`` layout prior ``K``, ``C = len(primes)``.
        primes: the primes of the ``C`` classes.
        depth: graph hops searched from each cluster (``>= 0``).

    Each explored node that lies within ``depth`` hops of a cluster and shares a ``K`` pair with
    it counts once for that cluster; ``Q_m`` sums over clusters. See the module docstring for the
    reading of the paper.

    Example (a path 0-1-2-3, a desk discovered at 0, a chair known at 3):
        >>> nbr = np.array([[1, 0], [0, 2], [1, 3], [2, 3]])
        >>> mask = np.array([[1, 0], [1, 1], [1, 1], [1, 0]], dtype=bool)
        >>> codes = np.array([2, 0, 0, 3])
        >>> new = np.array([True, False, False, False])
        >>> layout_match_count(nbr, mask, codes, new, ~new, depth=3)
        1
        >>> layout_match_count(nbr, mask, codes, new, ~new, depth=2)
        0
    """
    owner = "layout_match_count"
    primes = validate_primes(primes, owner)
    k = validate_prior(prior, primes, owner)
    require(isinstance(depth, (int, np.integer)) and not isinstance(depth, bool) and depth >= 0,
            owner, "depth", "must be an integer >= 0", depth)
    nbr, nmask = _as_numpy(neighbors), _as_numpy(neighbor_mask)
    codes_np = _as_numpy(codes)
    new, explored = _as_numpy(new_nodes), _as_numpy(explored_nodes)
    _check(nbr.ndim == 2 and np.issubdtype(nbr.dtype, np.integer), owner, "neighbors",
            f"must be an integer [N, k] array, got {nbr.dtype} {nbr.shape}")
    n = nbr.shape[0]
    _check(nmask.shape == nbr.shape and nmask.dtype == np.bool_, owner, "neighbor_mask",
            f"must be bool of the shape of neighbors {nbr.shape}, got {nmask.dtype} "
            f"{nmask.shape}")
    _check(codes_np.shape == (n,) and np.issubdtype(codes_np.dtype, np.integer), owner, "codes",
            f"must be integer [N] with N = {n}, got {codes_np.dtype} {codes_np.shape}")
    for name, arr in (("new_nodes", new), ("explored_nodes", explored)):
        _check(arr.shape == (n,) and arr.dtype == np.bool_, owner, name,
                f"must be bool [N] with N = {n}, got {arr.dtype} {arr.shape}")
    _check(nbr.size == 0 or (int(nbr.min()) >= 0 and int(nbr.max()) < n), owner, "neighbors",
            f"must hold node indices in [0, {n})")
    _check(not bool(np.any(new & explored)), owner, "new_nodes",
            "must be disjoint from explored_nodes")

    bits = prime_decode(codes_np.astype(np.int64), primes)  # [N, C]; raises on a bad code
    has_object = codes_np != 0
    candidates = explored & has_object
    if not candidates.any():
        return 0
    # classes each node matches through K: [N, C]
    matchable = (bits.astype(np.int64) @ k.astype(np.int64)) > 0
    cluster_codes = np.unique(codes_np[new & has_object])
    nbr_masked = np.where(nmask, nbr, n)  # invalid slots point at a sentinel node n
    total = 0
    for code in cluster_codes:
        reached = np.zeros(n + 1, dtype=bool)
        reached[:n] = new & (codes_np == code)
        frontier = reached.copy()
        for _ in range(int(depth)):
            step = np.zeros(n + 1, dtype=bool)
            step[nbr_masked[frontier[:n]]] = True                # edges out of the frontier
            step[:n] |= (frontier[nbr_masked] & nmask).any(axis=1)  # edges into it
            step[n] = False
            frontier = step & ~reached
            if not frontier.any():
                break
            reached |= frontier
        cluster_bits = bits[np.flatnonzero(codes_np == code)[0]]
        hits = reached[:n] & candidates & (matchable & cluster_bits).any(axis=1)
        total += int(np.count_nonzero(hits))
    return total


class LayoutMatchReward(RewardTermTransform):
    """The layout-matching reward ``r_o = alpha * Q_m`` of a step, from the graph at t and t+1.

    Reads ``"node_mask"`` and ``"node_codes"`` at t and t+1 and ``"neighbors"`` /
    ``"neighbor_mask"`` at t+1 (as written by ``GraphAugmentation`` and
    :class:`~rasls.transforms.semantic.SemanticPrimeEncoding`, which must come before it). New
    nodes carry objects at t+1 and either became active in the step or changed their code (an
    object is often detected after the floor under its node is known); explored nodes are the
    other nodes active at t, with their codes at t (objects known before the step). Writes
    ``r_o`` to ``("reward_terms", "layout")`` (``float32 [1]``, declared in the observation spec
    like ``RewardSum``'s episode reward, 0 after a reset) and adds it into ``"reward"``.

    Args:
        alpha: reward per match (0 turns the term off while keeping its log entry).
        depth: graph hops searched from each cluster.
        prior: symmetric bool layout prior ``K [C, C]``.
        primes: the primes of the ``C`` classes (as in ``SemanticPrimeEncoding``).

    Example:
        >>> from tensordict import TensorDict
        >>> nbr = torch.tensor([[1], [0]])
        >>> graph = dict(neighbors=nbr, neighbor_mask=torch.ones(2, 1, dtype=torch.bool))
        >>> before = TensorDict(node_mask=torch.tensor([False, True]),
        ...                     node_codes=torch.tensor([0, 3]), **graph)
        >>> after = TensorDict(node_mask=torch.tensor([True, True]),
        ...                    node_codes=torch.tensor([2, 3]), reward=torch.zeros(1), **graph)
        >>> after = LayoutMatchReward(alpha=0.5)._step(before, after)
        >>> after["reward_terms", "layout"].tolist(), after["reward"].tolist()
        ([0.5], [0.5])
    """

    def __init__(self, alpha: float = DEFAULT_ALPHA, depth: int = DEFAULT_DEPTH,
                 prior: np.ndarray | torch.Tensor = DEFAULT_LAYOUT_PRIOR,
                 primes: Sequence[int] = DEFAULT_PRIMES) -> None:
        owner = type(self).__name__
        require(is_finite_number(alpha), owner, "alpha", "must be a finite number", alpha)
        require(isinstance(depth, int) and not isinstance(depth, bool) and depth >= 0, owner,
                "depth", "must be an integer >= 0", depth)
        self.primes = validate_primes(primes, owner)
        self.prior = validate_prior(prior, self.primes, owner)
        super().__init__(LAYOUT_TERM[1], in_keys=[NODE_MASK, NODE_CODES, NEIGHBORS, NEIGHBOR_MASK])
        self.alpha = float(alpha)
        self.depth = depth

    def match_count(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> int:
        """``Q_m`` of one unbatched transition."""
        mask_t = self._read(tensordict, NODE_MASK, "t").cpu().numpy().astype(bool)
        mask_n = self._read(next_tensordict, NODE_MASK, "t+1").cpu().numpy().astype(bool)
        codes_t = self._read(tensordict, NODE_CODES, "t").cpu().numpy()
        codes_n = self._read(next_tensordict, NODE_CODES, "t+1").cpu().numpy()
        # New: nodes that became active, or whose objects changed, with objects at t+1. An object
        # is often detected after the floor under its node is known, so a changed code on an
        # already active node is a discovery too. Explored: the other nodes active at t.
        new = mask_n & (codes_n != 0) & (~mask_t | (codes_n != codes_t))
        explored = mask_t & ~new
        codes = np.where(new, codes_n, codes_t)
        return layout_match_count(self._read(next_tensordict, NEIGHBORS, "t+1"),
                                  self._read(next_tensordict, NEIGHBOR_MASK, "t+1"), codes, new,
                                  explored, self.prior, self.primes, self.depth)

    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        batch = next_tensordict.batch_size
        flat_t, flat_n = tensordict.reshape(-1), next_tensordict.reshape(-1)
        counts = [self.match_count(flat_t[i], flat_n[i]) for i in range(flat_n.batch_size[0])]
        return (self.alpha * torch.tensor(counts, dtype=torch.float32)).reshape(*batch, 1)


__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_DEPTH",
    "DEFAULT_LAYOUT_PRIOR",
    "LAYOUT_PAIRS",
    "LAYOUT_TERM",
    "LayoutMatchReward",
    "layout_match_count",
    "layout_prior",
    "validate_prior",
]
