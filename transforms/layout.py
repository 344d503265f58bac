"""Layout-matching reward ``r_o = alpha * Q_m`` (paper Sec. III-B, eq. (5)), paid once per match.

The paper groups the nodes that carry objects into clusters and, from each cluster of newly
discovered nodes, searches the graph up to ``depth`` hops (3 in the paper) for previously explored
nodes whose classes match through the layout prior ``K``; ``Q_m`` counts the matches of the step.
Summed over an episode that count pays for nothing new: a node's code changes as detections
accumulate (a class bit is added when more of an object comes into view), the node is "new" again
and re-pays every match of its cluster, so a robot turning about near its start keeps earning.
Two readings live here:

- :func:`layout_match_count` is the paper's per-step count (new clusters of equal code against
  explored nodes), stateless, kept as a reference and for other projects;
- :class:`LayoutMatchReward` pays ``alpha`` per match *new in the episode*, through a
  :class:`LayoutLedger` of the episode's object clusters and of the matches already paid.

Definitions of the episode reading:

- An *item* is a (node, class) pair: an active node whose code holds the class.
- An *object cluster* of class ``c`` is a connected set of class-``c`` items, two items being
  joined when their nodes are at most ``cluster_hops`` valid edges apart (default 1: neighbours
  in the graph). One object seen from several nodes is one cluster; so is a group of touching
  objects of one class (a row of desks pushed together).
- Two clusters *match* when they are different clusters, their classes pair in ``K`` and some
  node of one lies within ``depth`` hops of some node of the other (a node with a desk and a
  chair is 0 hops from itself, so its desk and chair clusters match).
- Clusters are tracked through the episode as *objects*: items once in one cluster stay one object
  for the rest of the episode (a union-find over items), so an object that grows, is cut in two by
  a changed edge, or whose nodes gain or lose class bits stays the same object; clusters that merge
  join their objects and their paid matches.
- ``r_o`` of a step is ``alpha`` times the number of object pairs that match at ``t+1`` and were
  never paid before in the episode. The matches present in the reset observation are known, not
  paid. So an episode's layout reward is ``alpha`` per distinct pair of matching objects found,
  however the discoveries are split into steps and however often detections repeat: at most
  ``alpha`` times the class-compatible pairs of the objects the episode creates (two objects paid
  apart that later merge into one keep what they were paid; nothing is taken back).

Reading of the paper, fixed here:

- The paper counts a match only between a new cluster and a node explored *before* the step; two
  matching objects first seen in one step never pay, the same two seen one step apart do. The
  episode reading pays a match the first step it exists, so the reward does not depend on how
  the discoveries are split into steps.
- The search reaches every node within ``depth`` hops (the authors' released search stopped after
  one hop); it passes through valid edges only, which join active nodes, and through any node they
  reach (explored or not, with or without objects).
- In the per-step count, "the traversal is stopped, and the matching count is incremented by 1"
  is read as: a matching explored node counts once per cluster however many of the cluster's
  nodes reach it.
- Edges are undirected: node ``i`` and ``j`` are joined when ``j`` is a valid neighbour slot of
  ``i`` or ``i`` one of ``j`` (a k-nearest-neighbour list need not be symmetric; the paper's
  collision-free edge is).
- Two codes match when any class of one and any class of the other have ``K = 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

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
DEFAULT_CLUSTER_HOPS = 1
"""Graph hops that join two nodes carrying one class into one object cluster (1: an edge)."""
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


def _graph_arrays(owner: str, neighbors: np.ndarray | torch.Tensor,
                  neighbor_mask: np.ndarray | torch.Tensor, codes: np.ndarray | torch.Tensor
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Checked numpy ``neighbors [N, k]``, ``neighbor_mask [N, k]`` and ``codes [N]``."""
    nbr, nmask, codes_np = _as_numpy(neighbors), _as_numpy(neighbor_mask), _as_numpy(codes)
    _check(nbr.ndim == 2 and np.issubdtype(nbr.dtype, np.integer), owner, "neighbors",
            f"must be an integer [N, k] array, got {nbr.dtype} {nbr.shape}")
    n = nbr.shape[0]
    _check(nmask.shape == nbr.shape and nmask.dtype == np.bool_, owner, "neighbor_mask",
            f"must be bool of the shape of neighbors {nbr.shape}, got {nmask.dtype} "
            f"{nmask.shape}")
    _check(codes_np.shape == (n,) and np.issubdtype(codes_np.dtype, np.integer), owner, "codes",
            f"must be integer [N] with N = {n}, got {codes_np.dtype} {codes_np.shape}")
    _check(nbr.size == 0 or (int(nbr.min()) >= 0 and int(nbr.max()) < n), owner, "neighbors",
            f"must hold node indices in [0, {n})")
    return nbr, nmask, codes_np


def _node_flags(owner: str, name: str, flags: np.ndarray | torch.Tensor, n: int) -> np.ndarray:
    """A checked bool ``[N]`` numpy array."""
    arr = _as_numpy(flags)
    _check(arr.shape == (n,) and arr.dtype == np.bool_, owner, name,
            f"must be bool [N] with N = {n}, got {arr.dtype} {arr.shape}")
    return arr


def layout_match_count(neighbors: np.ndarray | torch.Tensor,
                       neighbor_mask: np.ndarray | torch.Tensor,
                       codes: np.ndarray | torch.Tensor,
                       new_nodes: np.ndarray | torch.Tensor,
                       explored_nodes: np.ndarray | torch.Tensor,
                       prior: np.ndarray | torch.Tensor = DEFAULT_LAYOUT_PRIOR,
                       primes: Sequence[int] = DEFAULT_PRIMES,
                       depth: int = DEFAULT_DEPTH) -> int:
    """``Q_m`` of one step as the paper counts it: matches between clusters of new nodes and
    explored nodes within ``depth`` hops.

    Stateless: summed over an episode it pays a match again whenever a node of it counts as new
    once more (a code that gains a class bit). :class:`LayoutMatchReward` pays the episode's new
    matches instead, through :class:`LayoutLedger`.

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
    nbr, nmask, codes_np = _graph_arrays(owner, neighbors, neighbor_mask, codes)
    n = nbr.shape[0]
    new = _node_flags(owner, "new_nodes", new_nodes, n)
    explored = _node_flags(owner, "explored_nodes", explored_nodes, n)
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


def _require_hops(owner: str, name: str, value: int, least: int) -> int:
    require(isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            and value >= least, owner, name, f"must be an integer >= {least}", value)
    return int(value)


Edges = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""The valid edges of a graph, both directions, for :func:`_reach`: ``(src, dst_nodes, starts,
dst)`` with the edges sorted by destination, ``dst_nodes`` the distinct destinations and
``starts`` the first edge of each."""


def _edges(nbr: np.ndarray, nmask: np.ndarray) -> Edges:
    """The undirected valid edges of ``neighbors`` / ``neighbor_mask``, without self loops."""
    rows = np.broadcast_to(np.arange(nbr.shape[0])[:, None], nbr.shape)
    src = np.concatenate([rows[nmask], nbr[nmask]])
    dst = np.concatenate([nbr[nmask], rows[nmask]])
    keep = src != dst
    src, dst = src[keep], dst[keep]
    order = np.argsort(dst, kind="stable")
    src, dst = src[order], dst[order]
    dst_nodes, starts = np.unique(dst, return_index=True)
    return src, dst_nodes, starts, dst


def _reach(edges: Edges, seeds: np.ndarray, hops: int) -> np.ndarray:
    """Bool ``[N, M]``: the nodes within ``hops`` edges of each seed set ``seeds[:, m]``."""
    src, dst_nodes, starts, _ = edges
    reached = seeds.copy()
    frontier = seeds
    for _ in range(hops):
        if src.size == 0:
            break
        step = np.zeros_like(seeds)
        step[dst_nodes] = np.logical_or.reduceat(frontier[src], starts, axis=0)
        frontier = step & ~reached
        if not frontier.any():
            break
        reached |= frontier
    return reached


@dataclass(frozen=True)
class ObjectClusters:
    """The object clusters of one graph observation (see the module docstring).

    Attributes:
        labels: int64 ``[N, C]``, the cluster of item (node, class), -1 where the node (or an
            inactive node) does not hold the class. Clusters are numbered class by class, and
            within a class by their smallest node index.
        classes: int64 ``[M]``, the class index of each cluster.
    """

    labels: np.ndarray
    classes: np.ndarray

    @property
    def count(self) -> int:
        """``M``, the number of clusters."""
        return int(self.classes.shape[0])

    def members(self, cluster: int) -> np.ndarray:
        """Int64 node indices of ``cluster``, ascending."""
        return np.flatnonzero(self.labels[:, int(self.classes[cluster])] == cluster)

    def membership(self) -> np.ndarray:
        """Bool ``[N, M]``: node ``i`` belongs to cluster ``m``."""
        n = self.labels.shape[0]
        out = np.zeros((n, self.count), dtype=bool)
        nodes, cls = np.nonzero(self.labels >= 0)
        out[nodes, self.labels[nodes, cls]] = True
        return out


def _clusters(edges: Edges, bits: np.ndarray, hops: int) -> ObjectClusters:
    n, c = bits.shape
    labels = np.full((n, c), -1, dtype=np.int64)
    classes: list[int] = []
    for cls in range(c):
        nodes = np.flatnonzero(bits[:, cls])
        if nodes.size == 0:
            continue
        seeds = np.zeros((n, nodes.size), dtype=bool)
        seeds[nodes, np.arange(nodes.size)] = True
        joined = _reach(edges, seeds, hops)[nodes]  # [n_c, n_c], symmetric
        # connected components: each item takes the smallest index it is joined to, until stable
        comp = np.arange(nodes.size)
        while True:
            lowest = np.where(joined, comp[None, :], nodes.size).min(axis=1)
            updated = np.minimum(comp, lowest)
            if np.array_equal(updated, comp):
                break
            comp = updated
        _, dense = np.unique(comp, return_inverse=True)
        labels[nodes, cls] = len(classes) + dense
        classes += [cls] * (int(dense.max()) + 1)
    return ObjectClusters(labels, np.asarray(classes, dtype=np.int64))


def _matches(edges: Edges, clusters: ObjectClusters, prior: np.ndarray,
             depth: int) -> np.ndarray:
    if clusters.count < 2:
        return np.zeros((0, 2), dtype=np.int64)
    member = clusters.membership()
    near = (_reach(edges, member, depth).T.astype(np.float32) @ member.astype(np.float32)) > 0
    pair = near & prior[np.ix_(clusters.classes, clusters.classes)]
    first, second = np.nonzero(np.triu(pair, k=1))
    return np.stack([first, second], axis=1).astype(np.int64)


def object_clusters(neighbors: np.ndarray | torch.Tensor,
                    neighbor_mask: np.ndarray | torch.Tensor,
                    codes: np.ndarray | torch.Tensor,
                    primes: Sequence[int] = DEFAULT_PRIMES,
                    cluster_hops: int = DEFAULT_CLUSTER_HOPS,
                    node_mask: np.ndarray | torch.Tensor | None = None) -> ObjectClusters:
    """The object clusters of one graph: per class, the connected sets of nodes holding it.

    Args:
        neighbors: int ``[N, k]`` node indices of each node's neighbour slots.
        neighbor_mask: bool ``[N, k]`` valid slots (edges, taken as undirected).
        codes: int ``[N]`` prime codes (0: no object).
        primes: the primes of the ``C`` classes.
        cluster_hops: two nodes holding a class are in one cluster when at most this many valid
            edges apart, through any nodes (``>= 1``; 1: graph neighbours).
        node_mask: bool ``[N]`` active nodes; the codes of the others are ignored (default: all).

    Example (a path 0-1-2-3: desks at 0, 1 and 3, a chair with the desk at 1):
        >>> nbr = np.array([[1, 0], [0, 2], [1, 3], [2, 3]])
        >>> mask = np.array([[1, 0], [1, 1], [1, 1], [1, 0]], dtype=bool)
        >>> found = object_clusters(nbr, mask, np.array([2, 6, 0, 2]))
        >>> found.labels[:, :2].tolist(), found.classes.tolist()
        ([[0, -1], [0, 2], [-1, -1], [1, -1]], [0, 0, 1])
        >>> object_clusters(nbr, mask, np.array([2, 6, 0, 2]), cluster_hops=2).count
        2
    """
    owner = "object_clusters"
    primes = validate_primes(primes, owner)
    hops = _require_hops(owner, "cluster_hops", cluster_hops, 1)
    nbr, nmask, codes_np = _graph_arrays(owner, neighbors, neighbor_mask, codes)
    bits = prime_decode(codes_np.astype(np.int64), primes)  # [N, C]; raises on a bad code
    if node_mask is not None:
        bits &= _node_flags(owner, "node_mask", node_mask, nbr.shape[0])[:, None]
    return _clusters(_edges(nbr, nmask), bits, hops)


def cluster_matches(neighbors: np.ndarray | torch.Tensor,
                    neighbor_mask: np.ndarray | torch.Tensor,
                    clusters: ObjectClusters,
                    prior: np.ndarray | torch.Tensor = DEFAULT_LAYOUT_PRIOR,
                    depth: int = DEFAULT_DEPTH) -> np.ndarray:
    """Int64 ``[P, 2]``: the pairs ``(a, b)``, ``a < b``, of matching clusters of one graph.

    Clusters ``a`` and ``b`` match when their classes pair in ``prior`` and some node of one lies
    within ``depth`` valid edges of some node of the other (0 when they share a node).

    Example (the path of :func:`object_clusters`: the chair matches both desk clusters, the two
    desk clusters, 2 hops apart, match each other; within 1 hop only the chair and the desk that
    share node 1 do):
        >>> nbr = np.array([[1, 0], [0, 2], [1, 3], [2, 3]])
        >>> mask = np.array([[1, 0], [1, 1], [1, 1], [1, 0]], dtype=bool)
        >>> found = object_clusters(nbr, mask, np.array([2, 6, 0, 2]))
        >>> cluster_matches(nbr, mask, found).tolist()
        [[0, 1], [0, 2], [1, 2]]
        >>> cluster_matches(nbr, mask, found, depth=1).tolist()
        [[0, 2]]
    """
    owner = "cluster_matches"
    depth = _require_hops(owner, "depth", depth, 0)
    nbr, nmask, _ = _graph_arrays(owner, neighbors, neighbor_mask,
                                  np.zeros(np.shape(neighbors)[0], dtype=np.int64))
    _check(clusters.labels.shape[0] == nbr.shape[0], owner, "clusters",
            f"must be of a graph of {nbr.shape[0]} nodes, got {clusters.labels.shape[0]}")
    k = _as_numpy(prior).astype(bool)
    _check(k.ndim == 2 and k.shape[0] == k.shape[1] == clusters.labels.shape[1], owner, "prior",
            f"must be [C, C] with C = {clusters.labels.shape[1]}, got shape {k.shape}")
    return _matches(_edges(nbr, nmask), clusters, k, depth)


class LayoutLedger:
    """The layout bookkeeping of one episode: its objects so far and the matches already paid.

    Feed it every graph observation of the episode in order with :meth:`observe`, which returns
    the number of matches between objects that it had not seen matched before; the reset
    observation seeds it (the caller ignores that count). Objects are the clusters of
    :func:`object_clusters` tracked through the episode: items (node, class) once in one cluster
    stay one object (a union-find over items), so growing, splitting, merging clusters and codes
    that gain or lose class bits never make an object new again. See the module docstring.

    Args:
        prior: symmetric bool layout prior ``K [C, C]``.
        primes: the primes of the ``C`` classes.
        depth: graph hops within which two objects match.
        cluster_hops: graph hops that join two nodes of one class into one cluster.

    Example (a chair at node 1, then a desk beside it, then a chair bit added to the desk's node):
        >>> nbr = np.array([[1], [0]])
        >>> mask = np.ones((2, 1), dtype=bool)
        >>> ledger = LayoutLedger()
        >>> ledger.observe(nbr, mask, np.array([0, 3]))
        0
        >>> ledger.observe(nbr, mask, np.array([2, 3]))
        1
        >>> ledger.observe(nbr, mask, np.array([6, 3])), ledger.paid_count
        (0, 1)
    """

    def __init__(self, prior: np.ndarray | torch.Tensor = DEFAULT_LAYOUT_PRIOR,
                 primes: Sequence[int] = DEFAULT_PRIMES, depth: int = DEFAULT_DEPTH,
                 cluster_hops: int = DEFAULT_CLUSTER_HOPS) -> None:
        owner = type(self).__name__
        self.primes = validate_primes(primes, owner)
        self.prior = validate_prior(prior, self.primes, owner)
        self.depth = _require_hops(owner, "depth", depth, 0)
        self.cluster_hops = _require_hops(owner, "cluster_hops", cluster_hops, 1)
        self._parent: dict[int, int] = {}
        self._paid: set[tuple[int, int]] = set()

    def reset(self) -> None:
        """Forget the episode: no objects, no paid matches."""
        self._parent = {}
        self._paid = set()

    @property
    def paid_count(self) -> int:
        """Matches paid (or known from the reset) so far in the episode: pairs of objects as they
        are now, after merges (two paid objects that turn out to be one leave no pair)."""
        self._paid = self._current_paid()
        return len(self._paid)

    def _current_paid(self) -> set[tuple[int, int]]:
        """The paid pairs in terms of the current roots, without pairs merged into one object."""
        pairs = (self._pair(a, b) for a, b in self._paid)
        return {pair for pair in pairs if pair[0] != pair[1]}

    def _find(self, item: int) -> int:
        parent = self._parent
        root = item
        while parent[root] != root:
            root = parent[root]
        while parent[item] != root:  # path compression
            parent[item], item = root, parent[item]
        return root

    def _pair(self, a: int, b: int) -> tuple[int, int]:
        ra, rb = self._find(a), self._find(b)
        return (ra, rb) if ra <= rb else (rb, ra)

    def _join(self, items: np.ndarray) -> int:
        """Union ``items`` into one object; returns one of them (a handle, not the root)."""
        parent = self._parent
        first = int(items[0])
        parent.setdefault(first, first)
        root = self._find(first)
        for item in items[1:].tolist():
            parent.setdefault(item, item)
            other = self._find(item)
            if other != root:
                parent[other] = root
        return first

    def observe(self, neighbors: np.ndarray | torch.Tensor,
                neighbor_mask: np.ndarray | torch.Tensor, codes: np.ndarray | torch.Tensor,
                node_mask: np.ndarray | torch.Tensor | None = None) -> int:
        """Fold one graph observation into the episode; return its number of new matches.

        Arguments as for :func:`object_clusters` (node indices must be those of the episode's
        lattice, stable from step to step).
        """
        owner = f"{type(self).__name__}.observe"
        nbr, nmask, codes_np = _graph_arrays(owner, neighbors, neighbor_mask, codes)
        bits = prime_decode(codes_np.astype(np.int64), self.primes)
        if node_mask is not None:
            bits &= _node_flags(owner, "node_mask", node_mask, nbr.shape[0])[:, None]
        edges = _edges(nbr, nmask)
        clusters = _clusters(edges, bits, self.cluster_hops)
        c = bits.shape[1]
        handles = [self._join(clusters.members(m) * c + int(clusters.classes[m]))
                   for m in range(clusters.count)]
        paid = self._current_paid()  # roots may have moved in the joins
        new: set[tuple[int, int]] = set()
        for a, b in _matches(edges, clusters, self.prior, self.depth).tolist():
            pair = self._pair(handles[a], handles[b])
            if pair[0] != pair[1] and pair not in paid:  # one object split in two: no match
                new.add(pair)
        self._paid = paid | new
        return len(new)


class LayoutMatchReward(RewardTermTransform):
    """The layout-matching reward ``r_o = alpha * (matches new in the episode)`` of a step.

    Reads ``"node_mask"``, ``"node_codes"``, ``"neighbors"`` and ``"neighbor_mask"`` (as written by
    ``GraphAugmentation`` and :class:`~rasls.transforms.semantic.SemanticPrimeEncoding`, which
    must come before it) and keeps one :class:`LayoutLedger` per environment of the batch: the
    reset observation seeds it, each step's ``t+1`` observation pays ``alpha`` for every pair of
    objects that matches for the first time in the episode (see the module docstring). A match
    between the same two object clusters counts once per episode, however often the codes of
    their nodes change. Writes ``r_o`` to ``("reward_terms", "layout")`` (``float32 [1]``,
    declared in the observation spec like ``RewardSum``'s episode reward, 0 after a reset) and
    adds it into ``"reward"``.

    The state is per episode: ``reset`` (with a partial ``"_reset"`` mask, the elements it names)
    starts a fresh ledger; a step with no ledger yet (``_step`` called outside an environment)
    seeds one from the observation at ``t``. On a stored transition (:meth:`forward`, a replay
    buffer sample) the episode is unknown: the transition pays the matches present at ``t+1`` and
    not at ``t``.

    Args:
        alpha: reward per new match (0 turns the term off while keeping its log entry).
        depth: graph hops within which two object clusters match.
        prior: symmetric bool layout prior ``K [C, C]``.
        primes: the primes of the ``C`` classes (as in ``SemanticPrimeEncoding``).
        cluster_hops: graph hops that join two nodes of one class into one object cluster.

    Example (a desk appears beside a known chair, then a chair bit is added to the desk's node):
        >>> from tensordict import TensorDict
        >>> graph = dict(neighbors=torch.tensor([[1], [0]]),
        ...              neighbor_mask=torch.ones(2, 1, dtype=torch.bool))
        >>> def obs(active, codes):
        ...     return TensorDict(node_mask=torch.tensor(active), node_codes=torch.tensor(codes),
        ...                       reward=torch.zeros(1), **graph)
        >>> reward = LayoutMatchReward(alpha=0.5)
        >>> out = reward._step(obs([False, True], [0, 3]), obs([True, True], [2, 3]))
        >>> out["reward_terms", "layout"].tolist(), out["reward"].tolist()
        ([0.5], [0.5])
        >>> reward._step(out, obs([True, True], [6, 3]))["reward_terms", "layout"].tolist()
        [0.0]
    """

    def __init__(self, alpha: float = DEFAULT_ALPHA, depth: int = DEFAULT_DEPTH,
                 prior: np.ndarray | torch.Tensor = DEFAULT_LAYOUT_PRIOR,
                 primes: Sequence[int] = DEFAULT_PRIMES,
                 cluster_hops: int = DEFAULT_CLUSTER_HOPS) -> None:
        owner = type(self).__name__
        require(is_finite_number(alpha), owner, "alpha", "must be a finite number", alpha)
        require(isinstance(depth, int) and not isinstance(depth, bool) and depth >= 0, owner,
                "depth", "must be an integer >= 0", depth)
        require(isinstance(cluster_hops, int) and not isinstance(cluster_hops, bool)
                and cluster_hops >= 1, owner, "cluster_hops", "must be an integer >= 1",
                cluster_hops)
        self.primes = validate_primes(primes, owner)
        self.prior = validate_prior(prior, self.primes, owner)
        super().__init__(LAYOUT_TERM[1], in_keys=[NODE_MASK, NODE_CODES, NEIGHBORS, NEIGHBOR_MASK])
        self.alpha = float(alpha)
        self.depth = depth
        self.cluster_hops = cluster_hops
        self._ledgers: list[LayoutLedger | None] = []

    # ------------------------------------------------------------------ episode state
    def new_ledger(self) -> LayoutLedger:
        """An empty ledger with this transform's prior, primes, depth and cluster hops."""
        return LayoutLedger(self.prior, self.primes, self.depth, self.cluster_hops)

    def _observe(self, ledger: LayoutLedger, tensordict: TensorDictBase, when: str) -> int:
        codes = self._read(tensordict, NODE_CODES, when)
        active = self._read(tensordict, NODE_MASK, when).to(torch.bool)
        return ledger.observe(self._read(tensordict, NEIGHBORS, when),
                              self._read(tensordict, NEIGHBOR_MASK, when), codes, active)

    def _ledger_slots(self, size: int) -> list[LayoutLedger | None]:
        if len(self._ledgers) != size:
            self._ledgers = [None] * size
        return self._ledgers

    def match_count(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase,
                    index: int = 0) -> int:
        """New matches of one unbatched transition, against ledger ``index`` (seeded from ``t``
        when it has none)."""
        ledgers = self._ledger_slots(max(len(self._ledgers), index + 1))
        ledger = ledgers[index]
        if ledger is None:
            ledger = ledgers[index] = self.new_ledger()
            self._observe(ledger, tensordict, "t")
        return self._observe(ledger, next_tensordict, "t+1")

    # ------------------------------------------------------------------ TorchRL hooks
    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        batch = next_tensordict.batch_size
        flat_t, flat_n = tensordict.reshape(-1), next_tensordict.reshape(-1)
        size = flat_n.batch_size[0]
        self._ledger_slots(size)
        counts = [self.match_count(flat_t[i], flat_n[i], i) for i in range(size)]
        return (self.alpha * torch.tensor(counts, dtype=torch.float32)).reshape(*batch, 1)

    def _reset(self, tensordict: TensorDictBase,
               tensordict_reset: TensorDictBase) -> TensorDictBase:
        tensordict_reset = super()._reset(tensordict, tensordict_reset)
        flat = tensordict_reset.reshape(-1)
        size = flat.batch_size[0]
        partial = None if tensordict is None else tensordict.get("_reset", None)
        chosen = (torch.ones(size, dtype=torch.bool) if partial is None
                  else partial.reshape(size, -1).any(-1).cpu())
        ledgers = self._ledger_slots(size)
        has_graph = all(key in tensordict_reset.keys(True) for key in self.in_keys)
        for i in torch.nonzero(chosen).flatten().tolist():
            ledgers[i] = self.new_ledger()
            if has_graph:
                self._observe(ledgers[i], flat[i], "reset")
        return tensordict_reset

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Add ``r_o`` to a stored transition: the matches at ``t+1`` that are not at ``t``
        (a transition alone does not know its episode); the episode state is left untouched."""
        episode, self._ledgers = self._ledgers, []
        try:
            return super().forward(tensordict)
        finally:
            self._ledgers = episode

    def clone(self) -> LayoutMatchReward:
        """A copy for another environment, with no episode state (TorchRL's default clone is
        shallow and would share the ledgers)."""
        copy = super().clone()
        copy._ledgers = []
        return copy


__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_CLUSTER_HOPS",
    "DEFAULT_DEPTH",
    "DEFAULT_LAYOUT_PRIOR",
    "LAYOUT_PAIRS",
    "LAYOUT_TERM",
    "LayoutLedger",
    "LayoutMatchReward",
    "ObjectClusters",
    "cluster_matches",
    "layout_match_count",
    "layout_prior",
    "object_clusters",
    "validate_prior",
]
