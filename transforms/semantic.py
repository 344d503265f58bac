"""Prime-product semantic codes for graph nodes (paper eq. (2)).

Class ``i`` of ``C`` detected classes is given the ``i``-th of ``C`` distinct primes; a set of
classes is encoded as the product of its primes, and the empty set as 0. Unique prime
factorisation makes the code invertible, so one scalar per node carries any subset of classes and
the policy's input width does not grow with ``C``.

:func:`prime_encode` / :func:`prime_decode` are the pure functions (numpy or torch);
:class:`SemanticPrimeEncoding` is the TorchRL transform that gives every lattice node the code of
the classes found in the map cells it stands for.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal, TypeVar

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec

from rasls.config import SEMANTIC_NORMALIZATIONS, is_finite_number, require

from .keys import NODE_CODES, NODE_MASK, NODE_SEMANTIC_FEATURE, NODE_XY, SEMANTIC
from .node_feature import NodeFeatureTransform

DEFAULT_PRIMES: tuple[int, ...] = (2, 3, 5, 7, 11, 13)
"""The primes of the six classes of ``rasls.scene.model.SEMANTIC_CLASSES``, in that order."""

Normalization = Literal["scaled", "log", "index"]
NORMALIZATIONS: tuple[str, ...] = SEMANTIC_NORMALIZATIONS
"""How :class:`SemanticPrimeEncoding` turns a code into a feature in ``[0, 1]``:

- ``"scaled"``: ``code / prod(primes)`` (the paper's raw code, rescaled; single classes land
  close to 0);
- ``"log"``: ``log(code) / log(prod(primes))``, 0 for code 0 (spreads the codes more evenly);
- ``"index"``: the rank of the code among the ``2**C`` possible codes, over ``2**C - 1``.
"""
DEFAULT_NORMALIZATION: Normalization = "log"

_INT64_MAX = np.iinfo(np.int64).max
_ROUNDING_DECIMALS = 9
"""Cell boundaries are rounded to this many decimals (of a cell) before ``ceil``, so that a
lattice square that ends on a cell edge in exact arithmetic keeps that edge in floating point."""

ArrayT = TypeVar("ArrayT", np.ndarray, torch.Tensor)

SEMANTIC_IN_KEYS: tuple[NestedKey, ...] = (SEMANTIC, NODE_XY, NODE_MASK)
"""Default ``in_keys`` of :class:`SemanticPrimeEncoding`."""
SEMANTIC_OUT_KEYS: tuple[NestedKey, ...] = (NODE_CODES, NODE_SEMANTIC_FEATURE)
"""Default ``out_keys`` of :class:`SemanticPrimeEncoding`."""


# ---------------------------------------------------------------------------------- primes
def _is_prime(n: int) -> bool:
    if n < 2:
        return False
    if n % 2 == 0:
        return n == 2
    return all(n % d for d in range(3, math.isqrt(n) + 1, 2))


def validate_primes(primes: Sequence[int], owner: str = "prime_encode") -> tuple[int, ...]:
    """Check that ``primes`` are distinct primes whose product fits in int64; return a tuple.

    Raises :class:`rasls.config.ConfigError` (a ``ValueError``) naming ``owner.primes``.

    Example:
        >>> validate_primes([2, 3, 5])
        (2, 3, 5)
    """
    values = tuple(primes)
    require(len(values) >= 1, owner, "primes", "must hold at least one prime", primes)
    require(all(isinstance(p, (int, np.integer)) and not isinstance(p, bool) for p in values),
            owner, "primes", "must be integers", primes)
    values = tuple(int(p) for p in values)
    not_prime = [p for p in values if not _is_prime(p)]
    require(not not_prime, owner, "primes", f"must all be prime; {not_prime} are not", primes)
    require(len(set(values)) == len(values), owner, "primes", "must be distinct (a repeated "
            "prime makes codes ambiguous)", primes)
    require(math.prod(values) <= _INT64_MAX, owner, "primes",
            "their product must fit in int64 (at most 2**63 - 1)", primes)
    return values


def _check_num_classes(num_classes: int, primes: tuple[int, ...], owner: str) -> None:
    require(num_classes <= len(primes), owner, "primes",
            f"more classes ({num_classes}) than primes ({len(primes)}): give one prime per class",
            primes)
    require(num_classes >= len(primes), owner, "primes",
            f"fewer classes ({num_classes}) than primes ({len(primes)}): give one prime per "
            "class", primes)


# ---------------------------------------------------------------------------------- encode
def prime_encode(bits: ArrayT, primes: Sequence[int] = DEFAULT_PRIMES) -> ArrayT:
    """Class bits ``[..., C]`` to int64 codes ``[...]``: the product of the primes of the set bits,
    0 where no bit is set.

    ``bits`` is a bool (or 0/1 integer) numpy array or torch tensor; the result is of the same
    kind. ``primes`` must be ``C`` distinct primes.

    Example:
        >>> prime_encode(np.array([[True, True, False, False, False, False],
        ...                        [False] * 6]), (2, 3, 5, 7, 11, 13)).tolist()
        [6, 0]
    """
    primes = validate_primes(primes, "prime_encode")
    is_torch = isinstance(bits, torch.Tensor)
    array = bits.detach().cpu().numpy() if is_torch else np.asarray(bits)
    if array.ndim == 0:
        raise ValueError("prime_encode: bits must have a class axis [..., C], got a scalar")
    _check_num_classes(array.shape[-1], primes, "prime_encode")
    if array.dtype != np.bool_:
        if not np.issubdtype(array.dtype, np.integer) or np.any((array != 0) & (array != 1)):
            raise ValueError(f"prime_encode: bits must be bool or 0/1 integers, got dtype "
                             f"{array.dtype}")
        array = array.astype(bool)
    factors = np.where(array, np.asarray(primes, dtype=np.int64), np.int64(1))
    codes = np.prod(factors, axis=-1, dtype=np.int64)
    codes = np.where(array.any(axis=-1), codes, np.int64(0))
    if is_torch:
        return torch.from_numpy(np.ascontiguousarray(codes)).to(bits.device)
    return codes


def prime_decode(codes: ArrayT, primes: Sequence[int] = DEFAULT_PRIMES) -> ArrayT:
    """Int codes ``[...]`` to bool class bits ``[..., C]``, the inverse of :func:`prime_encode`.

    A code 0 decodes to all False. A code that is not a product of distinct primes of ``primes``
    raises ``ValueError`` naming it.

    Example:
        >>> prime_decode(np.array([143]), (2, 3, 5, 7, 11, 13)).astype(int).tolist()
        [[0, 0, 0, 0, 1, 1]]
    """
    primes = validate_primes(primes, "prime_decode")
    is_torch = isinstance(codes, torch.Tensor)
    array = codes.detach().cpu().numpy() if is_torch else np.asarray(codes)
    if not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"prime_decode: codes must be integers, got dtype {array.dtype}")
    array = array.astype(np.int64)
    prime_arr = np.asarray(primes, dtype=np.int64)
    bits = (array[..., None] % prime_arr) == 0
    bits &= array[..., None] > 0
    rebuilt = np.where(bits, prime_arr, np.int64(1)).prod(axis=-1, dtype=np.int64)
    rebuilt = np.where(bits.any(axis=-1), rebuilt, np.int64(0))
    bad = rebuilt != array
    if np.any(bad):
        first = int(array[bad].flat[0])
        raise ValueError(f"prime_decode: code {first} is not 0 nor a product of distinct primes "
                         f"of {list(primes)}")
    if is_torch:
        return torch.from_numpy(bits).to(codes.device)
    return bits


def code_table(primes: Sequence[int] = DEFAULT_PRIMES) -> np.ndarray:
    """int64 ``[2**C]``: the code of every class bitmask (bit ``i`` = class ``i``).

    Example:
        >>> code_table((2, 3)).tolist()
        [0, 2, 3, 6]
    """
    primes = validate_primes(primes, "code_table")
    masks = np.arange(2 ** len(primes), dtype=np.int64)
    bits = (masks[:, None] >> np.arange(len(primes))) & 1
    return prime_encode(bits.astype(bool), primes)


def normalize_codes(codes: np.ndarray, primes: Sequence[int] = DEFAULT_PRIMES,
                    normalization: Normalization = DEFAULT_NORMALIZATION) -> np.ndarray:
    """Valid codes ``[...]`` to float32 features in ``[0, 1]`` (see :data:`NORMALIZATIONS`).

    Example:
        >>> features = normalize_codes(np.array([0, 2, 30030]), normalization="log")
        >>> [round(float(v), 3) for v in features]
        [0.0, 0.067, 1.0]
    """
    primes = validate_primes(primes, "normalize_codes")
    require(normalization in NORMALIZATIONS, "normalize_codes", "normalization",
            f"must be one of {NORMALIZATIONS}", normalization)
    codes = np.asarray(codes, dtype=np.int64)
    full = math.prod(primes)
    if normalization == "scaled":
        out = codes / full
    elif normalization == "log":
        safe = np.maximum(codes, 1)
        out = np.where(codes > 0, np.log(safe) / math.log(full), 0.0)
    else:
        table = np.sort(code_table(primes))
        out = np.searchsorted(table, codes) / (table.size - 1)
    return np.asarray(out, dtype=np.float32)


# ---------------------------------------------------------------------------------- lattice
def lattice_cell_index(node_xy: np.ndarray, map_shape: tuple[int, int],
                       origin_xy_m: tuple[float, float], resolution_m: float,
                       cell_size_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The map cells each node stands for, laid out for one ``np.bitwise_or.reduceat``.

    A node at ``(x, y)`` stands for the map cells whose centres lie in the half-open square
    ``[x - s/2, x + s/2) x [y - s/2, y + s/2)``, ``s = cell_size_m`` (half-open so that a lattice
    of spacing ``s`` tiles the map without sharing cells). Returns ``(cells, starts, empty)``:
    ``cells`` int64 ``[M]`` flat indices into the ``H * W`` map, with index ``H * W`` standing for
    an extra all-zero cell that fills the segment of a node outside the map; ``starts`` int64
    ``[N]`` the first position of each node's segment in ``cells``; ``empty`` bool ``[N]`` nodes
    with no map cell.

    Example:
        >>> cells, starts, empty = lattice_cell_index(np.array([[0.05, 0.05]]), (4, 4),
        ...                                           (0.0, 0.0), 0.05, 0.1)
        >>> cells.tolist(), starts.tolist(), empty.tolist()
        ([0, 1, 4, 5], [0], [False])
    """
    height, width = map_shape
    xy = np.asarray(node_xy, dtype=np.float64).reshape(-1, 2)
    half = cell_size_m / 2.0

    def bounds(centre: np.ndarray, origin: float, size: int) -> tuple[np.ndarray, np.ndarray]:
        # cell c (centre origin + (c + 0.5) res) lies in [centre - half, centre + half)
        lo = np.round((centre - half - origin) / resolution_m - 0.5, _ROUNDING_DECIMALS)
        hi = np.round((centre + half - origin) / resolution_m - 0.5, _ROUNDING_DECIMALS)
        lo = np.clip(np.ceil(lo), 0, size).astype(np.int64)
        hi = np.clip(np.ceil(hi), 0, size).astype(np.int64)
        return lo, np.maximum(hi, lo)

    c_lo, c_hi = bounds(xy[:, 0], origin_xy_m[0], width)
    r_lo, r_hi = bounds(xy[:, 1], origin_xy_m[1], height)
    n_rows, n_cols = r_hi - r_lo, c_hi - c_lo
    counts = n_rows * n_cols
    empty = counts == 0
    seg = np.where(empty, 1, counts)  # an empty node reads the one zero cell
    starts = np.concatenate([[0], np.cumsum(seg)[:-1]]).astype(np.int64)
    node = np.repeat(np.arange(xy.shape[0]), seg)
    local = np.arange(seg.sum()) - starts[node]
    n_cols_safe = np.maximum(n_cols[node], 1)
    rows = r_lo[node] + local // n_cols_safe
    cols = c_lo[node] + local % n_cols_safe
    cells = np.where(empty[node], height * width, rows * width + cols).astype(np.int64)
    return cells, starts, empty


class SemanticPrimeEncoding(NodeFeatureTransform):
    """Give each lattice node the prime code of the classes in the map cells it stands for.

    Reads ``in_keys`` = ``[semantic, node_xy, node_mask]``: the semantic layer (``uint8 [H, W]``
    class bits, bit ``i`` = class ``i``), the lattice positions (``float32 [N, 2]`` metres) and,
    when present, the active-node mask (``bool [N]``). A node's class bits are the OR of the bits
    of the map cells whose centres lie in the square of side ``cell_size_m`` centred on it;
    inactive nodes get 0. Writes ``out_keys`` = ``[node_codes, node_semantic_feature]``: the raw
    :func:`prime_encode` codes (``int64 [N]``) and the normalised code as a one-column feature
    (``float32 [N, 1]``, in ``[0, 1]``; left out with ``feature=False``). The transform writes
    only its own keys, so it may run once or twice, before or after others, with the same
    result; the chain concatenates the feature onto the graph's with ``CatTensors``.

    The map cells of every node are computed once per map shape and lattice, so each call is one
    gather and one ``np.bitwise_or.reduceat``. Leading batch dimensions are supported.

    Args:
        origin_xy_m: the map's minimum corner ``(x0, y0)`` in metres (cell ``(0, 0)`` starts there).
        resolution_m: map cell side in metres.
        cell_size_m: side of the square a node stands for (the lattice spacing, for a tiling).
        primes: one distinct prime per class (default :data:`DEFAULT_PRIMES`).
        normalization: ``"scaled"``, ``"log"`` or ``"index"`` (see :data:`NORMALIZATIONS`).
        feature: whether to write the normalised feature (the second of ``out_keys``).
        in_keys: ``[semantic, node_xy, node_mask]`` (default :data:`SEMANTIC_IN_KEYS`).
        out_keys: ``[node_codes, node_semantic_feature]``, or ``[node_codes]`` without the
            feature (default :data:`SEMANTIC_OUT_KEYS`, cut to one key without it).

    Example:
        >>> from tensordict import TensorDict
        >>> semantic = torch.zeros(40, 40, dtype=torch.uint8)
        >>> semantic[0, 0] = 0b000011                 # a desk and a chair in the first cell
        >>> xy = torch.tensor([[0.5, 0.5], [1.5, 1.5]])
        >>> t = SemanticPrimeEncoding((0.0, 0.0), resolution_m=0.05, cell_size_m=1.0)
        >>> td = t(TensorDict({"semantic": semantic, "node_xy": xy}, []))
        >>> td["node_codes"].tolist(), td["node_semantic_feature"].shape
        ([6, 0], torch.Size([2, 1]))
        >>> torch.equal(t(td.clone())["node_semantic_feature"], td["node_semantic_feature"])
        True
    """

    def __init__(self, origin_xy_m: tuple[float, float], resolution_m: float, cell_size_m: float,
                 primes: Sequence[int] = DEFAULT_PRIMES,
                 normalization: Normalization = DEFAULT_NORMALIZATION,
                 feature: bool = True, *, in_keys: Sequence[NestedKey] | None = None,
                 out_keys: Sequence[NestedKey] | None = None) -> None:
        owner = type(self).__name__
        require(len(origin_xy_m) == 2 and all(is_finite_number(float(v)) for v in origin_xy_m),
                owner, "origin_xy_m", "must be two finite numbers (x0, y0)", origin_xy_m)
        require(is_finite_number(resolution_m) and resolution_m > 0, owner, "resolution_m",
                "must be a finite positive number", resolution_m)
        require(is_finite_number(cell_size_m) and cell_size_m > 0, owner, "cell_size_m",
                "must be a finite positive number", cell_size_m)
        require(normalization in NORMALIZATIONS, owner, "normalization",
                f"must be one of {NORMALIZATIONS}", normalization)
        self.primes = validate_primes(primes, owner)
        in_keys = list(SEMANTIC_IN_KEYS if in_keys is None else in_keys)
        wanted = 2 if feature else 1
        out_keys = list(SEMANTIC_OUT_KEYS[:wanted] if out_keys is None else out_keys)
        require(len(in_keys) == len(SEMANTIC_IN_KEYS), owner, "in_keys",
                "must be [semantic, node_xy, node_mask]", in_keys)
        require(len(out_keys) == wanted, owner, "out_keys",
                "must be [node_codes, node_semantic_feature] (with feature=True) or "
                "[node_codes] (without)", out_keys)
        super().__init__(in_keys=in_keys, out_keys=out_keys)
        self.semantic_key, self.node_xy_key, self.node_mask_key = in_keys
        self.origin_xy_m = (float(origin_xy_m[0]), float(origin_xy_m[1]))
        self.resolution_m = float(resolution_m)
        self.cell_size_m = float(cell_size_m)
        self.normalization: Normalization = normalization
        self.feature = bool(feature)
        self.num_classes = len(self.primes)
        self._codes_of_bits = code_table(self.primes)
        self._code_bound = math.prod(self.primes)
        self._index_key: tuple[tuple[int, int], bytes] | None = None
        self._index: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ core
    def _cell_index(self, map_shape: tuple[int, int],
                    node_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = (map_shape, node_xy.tobytes())
        if self._index is None or self._index_key != key:
            self._index = lattice_cell_index(node_xy, map_shape, self.origin_xy_m,
                                             self.resolution_m, self.cell_size_m)
            self._index_key = key
        return self._index

    def node_bits(self, semantic: np.ndarray, node_xy: np.ndarray) -> np.ndarray:
        """Per-node OR of the class bits, ``semantic [..., H, W]``, ``node_xy [..., N, 2]`` to
        ``[..., N]`` (same integer dtype as ``semantic``)."""
        batch = semantic.shape[:-2]
        map_shape = (int(semantic.shape[-2]), int(semantic.shape[-1]))
        flat_maps = semantic.reshape(-1, map_shape[0] * map_shape[1])
        lattices = np.broadcast_to(node_xy, (*batch, *node_xy.shape[-2:])).reshape(
            -1, *node_xy.shape[-2:])
        padded = np.concatenate([flat_maps, np.zeros_like(flat_maps[:, :1])], axis=1)
        if lattices.shape[0] and np.all(lattices == lattices[:1]):
            cells, starts, _ = self._cell_index(map_shape, np.ascontiguousarray(lattices[0]))
            out = np.bitwise_or.reduceat(padded[:, cells], starts, axis=1)
        else:  # lattices that differ across the batch: one reduction per element
            out = np.stack([
                np.bitwise_or.reduceat(row[self._cell_index(map_shape, lat)[0]],
                                       self._cell_index(map_shape, lat)[1])
                for row, lat in zip(padded, np.ascontiguousarray(lattices), strict=True)
            ]) if lattices.shape[0] else np.zeros((0, lattices.shape[1]), padded.dtype)
        return out.reshape(*batch, -1)

    def encode(self, semantic: torch.Tensor, node_xy: torch.Tensor,
               node_mask: torch.Tensor | None = None) -> torch.Tensor:
        """int64 codes ``[..., N]`` of the nodes of lattice ``node_xy`` over ``semantic``."""
        sem = semantic.detach().cpu().numpy()
        if not np.issubdtype(sem.dtype, np.integer):
            raise ValueError(f"{type(self).__name__}: {self.semantic_key!r} must hold integer "
                             f"class bits, got dtype {sem.dtype}")
        xy = node_xy.detach().cpu().numpy()
        if xy.ndim < 2 or xy.shape[-1] != 2:
            raise ValueError(f"{type(self).__name__}: {self.node_xy_key!r} must be [..., N, 2], "
                             f"got shape {tuple(xy.shape)}")
        bits = self.node_bits(sem, xy).astype(np.int64)
        if np.any(bits >> self.num_classes):
            raise ValueError(f"{type(self).__name__}: {self.semantic_key!r} sets class bits "
                             f"beyond the {self.num_classes} classes of primes {list(self.primes)}")
        codes = self._codes_of_bits[bits]
        if node_mask is not None:
            codes = np.where(node_mask.detach().cpu().numpy(), codes, 0)
        return torch.from_numpy(np.ascontiguousarray(codes)).to(node_xy.device)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for key in (self.semantic_key, self.node_xy_key):
            if key not in next_tensordict.keys(True):
                raise KeyError(f"{type(self).__name__}: the tensordict has no {key!r} entry")
        mask = next_tensordict.get(self.node_mask_key, None)
        codes = self.encode(next_tensordict.get(self.semantic_key),
                            next_tensordict.get(self.node_xy_key), mask)
        next_tensordict.set(self.out_keys[0], codes)
        if self.feature:
            feature = torch.from_numpy(
                normalize_codes(codes.cpu().numpy(), self.primes, self.normalization)
            ).to(codes.device).unsqueeze(-1)
            next_tensordict.set(self.out_keys[1], feature)
        return next_tensordict

    @property
    def trigger_key(self) -> NestedKey:
        return self.semantic_key

    # ------------------------------------------------------------------ specs
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        if self.node_xy_key not in observation_spec.keys(True):
            raise KeyError(f"{type(self).__name__} needs {self.node_xy_key!r} in the observation "
                           "spec (put GraphAugmentation before it)")
        xy_spec = observation_spec[self.node_xy_key]
        shape = xy_spec.shape[:-1]
        device = xy_spec.device
        observation_spec[self.out_keys[0]] = Bounded(0, self._code_bound, shape=shape,
                                                     dtype=torch.int64, device=device)
        if self.feature:
            observation_spec[self.out_keys[1]] = Bounded(0.0, 1.0, shape=(*shape, 1),
                                                         dtype=torch.float32, device=device)
        return observation_spec


__all__ = [
    "DEFAULT_NORMALIZATION",
    "DEFAULT_PRIMES",
    "NORMALIZATIONS",
    "SEMANTIC_IN_KEYS",
    "SEMANTIC_OUT_KEYS",
    "SemanticPrimeEncoding",
    "code_table",
    "lattice_cell_index",
    "normalize_codes",
    "prime_decode",
    "prime_encode",
    "validate_primes",
]
