"""Prime-product semantic codes: the pure functions and the SemanticPrimeEncoding transform."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch
from conftest import StubEnv
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Composite, LazyTensorStorage, TensorDictReplayBuffer, Unbounded
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.scene.model import SEMANTIC_CLASSES
from rasls.transforms.keys import (
    NODE_CODES,
    NODE_FEATURES,
    NODE_MASK,
    NODE_SEMANTIC_FEATURE,
    NODE_XY,
    SEMANTIC,
)
from rasls.transforms.semantic import (
    DEFAULT_PRIMES,
    SemanticPrimeEncoding,
    code_table,
    lattice_cell_index,
    normalize_codes,
    prime_decode,
    prime_encode,
)

C = len(SEMANTIC_CLASSES)
DESK, CHAIR, BTABLE, BCHAIR, SOFA, CTABLE = range(C)
FULL = math.prod(DEFAULT_PRIMES)  # 30030

# A 4 x 4-node lattice over a 2 m x 2 m map at 0.05 m: node r * 4 + c at (0.25 + 0.5 c,
# 0.25 + 0.5 r) stands for map rows 10 r .. 10 r + 9 and columns 10 c .. 10 c + 9.
RES_M, MAP_CELLS, NODES_PER_SIDE, CELL_M = 0.05, 40, 4, 0.5


def lattice_xy() -> torch.Tensor:
    centres = (torch.arange(NODES_PER_SIDE, dtype=torch.float32) + 0.5) * CELL_M
    ys, xs = torch.meshgrid(centres, centres, indexing="ij")
    return torch.stack([xs.flatten(), ys.flatten()], dim=-1)


def bits(*classes: int) -> int:
    return sum(1 << c for c in classes)


def painted_map() -> tuple[torch.Tensor, dict[int, int]]:
    """Class bits in known cells, and the codes expected per node by hand."""
    sem = torch.zeros(MAP_CELLS, MAP_CELLS, dtype=torch.uint8)
    sem[0, 0] = bits(DESK, CHAIR)      # node 0: 2 * 3
    sem[10, 10] = bits(DESK)           # first cell of node 5 (not node 0): 2
    sem[12, 35] = bits(SOFA)           # node 7 ...
    sem[19, 39] = bits(CTABLE)         # ... and its last cell: 11 * 13
    sem[20, 20] = bits(BTABLE)         # node 10 ...
    sem[29, 29] = bits(BCHAIR)         # ... 5 * 7
    sem[30, 0] = bits(CHAIR)           # node 12: 3
    expected = {0: 6, 5: 2, 7: 143, 10: 35, 12: 3}
    return sem, expected


def expected_codes() -> np.ndarray:
    codes = np.zeros(NODES_PER_SIDE ** 2, dtype=np.int64)
    for node, code in painted_map()[1].items():
        codes[node] = code
    return codes


def make_transform(**kwargs) -> SemanticPrimeEncoding:
    return SemanticPrimeEncoding((0.0, 0.0), resolution_m=RES_M, cell_size_m=CELL_M, **kwargs)


# ------------------------------------------------------------------ prime_encode / decode
def test_worked_examples():
    def one(*classes: int) -> np.ndarray:
        b = np.zeros(C, dtype=bool)
        b[list(classes)] = True
        return b

    assert prime_encode(one(DESK, CHAIR), DEFAULT_PRIMES) == 6
    assert prime_encode(one(SOFA, CTABLE), DEFAULT_PRIMES) == 143
    assert prime_encode(one(), DEFAULT_PRIMES) == 0
    assert prime_decode(np.array(143), DEFAULT_PRIMES).tolist() == one(SOFA, CTABLE).tolist()
    assert not prime_decode(np.array(0), DEFAULT_PRIMES).any()


def test_all_subsets_unique_and_round_trip():
    subsets = np.array(list(itertools.product([False, True], repeat=C)))
    codes = prime_encode(subsets, DEFAULT_PRIMES)
    assert codes.dtype == np.int64 and codes.shape == (2 ** C,)
    assert len(set(codes.tolist())) == 2 ** C
    assert (prime_decode(codes, DEFAULT_PRIMES) == subsets).all()
    assert sorted(code_table(DEFAULT_PRIMES).tolist()) == sorted(codes.tolist())


@settings(max_examples=50, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(0, 4), st.integers(0, 5), st.just(C))))
def test_round_trip_random_batches(batch: np.ndarray):
    codes = prime_encode(batch, DEFAULT_PRIMES)
    assert codes.shape == batch.shape[:-1]
    assert (prime_decode(codes, DEFAULT_PRIMES) == batch).all()
    as_torch = prime_encode(torch.from_numpy(batch), DEFAULT_PRIMES)
    assert isinstance(as_torch, torch.Tensor) and as_torch.dtype == torch.int64
    assert (as_torch.numpy() == codes).all()
    assert (prime_decode(as_torch, DEFAULT_PRIMES).numpy() == batch).all()


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(0, 2 ** C - 1), min_size=2, max_size=2, unique=True))
def test_distinct_subsets_distinct_codes(masks: list[int]):
    subsets = (np.array(masks)[:, None] >> np.arange(C)) & 1
    a, b = prime_encode(subsets.astype(bool), DEFAULT_PRIMES)
    assert a != b


@settings(max_examples=30, deadline=None)
@given(st.lists(st.sampled_from([2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31]), min_size=1,
                max_size=8, unique=True), st.data())
def test_round_trip_other_primes(primes: list[int], data):
    batch = data.draw(arrays(np.bool_, st.tuples(st.integers(1, 6), st.just(len(primes)))))
    assert (prime_decode(prime_encode(batch, primes), primes) == batch).all()


@pytest.mark.parametrize(("primes", "message"), [
    ((2, 3, 4, 7, 11, 13), "prime"),
    ((2, 3, 3, 7, 11, 13), "distinct"),
    ((2, 3, 5, 7, 11), "more classes"),
    ((2, 3, 5, 7, 11, 13, 17), "fewer classes"),
    ((), "at least one"),
])
def test_bad_primes(primes, message):
    with pytest.raises(ValueError, match=message):
        prime_encode(np.zeros((2, C), dtype=bool), primes)


def test_overflow_guard():
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53]  # product > 2**63
    with pytest.raises(ValueError, match="int64"):
        prime_encode(np.zeros((1, len(primes)), dtype=bool), primes)


@pytest.mark.parametrize("code", [4, 17, -6, 12])
def test_undecodable_code_is_named(code):
    with pytest.raises(ValueError, match=f"code {code} "):
        prime_decode(np.array([6, code]), DEFAULT_PRIMES)


def test_bad_bits():
    with pytest.raises(ValueError, match="0/1"):
        prime_encode(np.full((1, C), 2), DEFAULT_PRIMES)
    with pytest.raises(ValueError, match="class axis"):
        prime_encode(np.array(True), DEFAULT_PRIMES)


# ------------------------------------------------------------------ lattice and transform
def test_lattice_cells_tile_the_map():
    cells, starts, empty = lattice_cell_index(lattice_xy().numpy(), (MAP_CELLS, MAP_CELLS),
                                              (0.0, 0.0), RES_M, CELL_M)
    assert not empty.any()
    assert sorted(cells.tolist()) == list(range(MAP_CELLS * MAP_CELLS))
    assert np.diff(np.append(starts, cells.size)).tolist() == [100] * 16


def test_node_outside_map_gets_zero():
    sem = torch.full((MAP_CELLS, MAP_CELLS), bits(DESK), dtype=torch.uint8)
    xy = torch.tensor([[5.0, 5.0], [0.25, 0.25], [-3.0, 0.25]])
    td = make_transform()(TensorDict({SEMANTIC: sem, NODE_XY: xy}, []))
    assert td[NODE_CODES].tolist() == [0, 2, 0]


@pytest.mark.parametrize("normalization", ["scaled", "log", "index"])
def test_transform_on_hand_built_lattice(normalization):
    sem, _ = painted_map()
    td = TensorDict({SEMANTIC: sem, NODE_XY: lattice_xy(),
                     NODE_FEATURES: torch.ones(16, 2)}, [])
    out = make_transform(normalization=normalization)(td)
    codes = expected_codes()
    assert out[NODE_CODES].dtype == torch.int64
    assert out[NODE_CODES].tolist() == codes.tolist()
    assert torch.equal(out[NODE_FEATURES], torch.ones(16, 2))  # another transform's key: kept
    features = out[NODE_SEMANTIC_FEATURE]
    assert features.shape == (16, 1) and features.dtype == torch.float32
    assert torch.equal(make_transform(normalization=normalization)(out.clone())
                       [NODE_SEMANTIC_FEATURE], features)  # applied twice: the same column
    if normalization == "scaled":
        want = codes / FULL
    elif normalization == "log":
        want = np.where(codes > 0, np.log(np.maximum(codes, 1)) / math.log(FULL), 0.0)
    else:
        table = sorted(code_table().tolist())
        want = np.array([table.index(c) for c in codes]) / (2 ** C - 1)
    np.testing.assert_allclose(features[:, 0].numpy(), want, rtol=1e-6)
    assert ((features >= 0) & (features <= 1)).all()


def test_transform_creates_features_and_masks_inactive_nodes():
    sem, _ = painted_map()
    mask = torch.ones(16, dtype=torch.bool)
    mask[7] = False
    out = make_transform()(TensorDict({SEMANTIC: sem, NODE_XY: lattice_xy(), NODE_MASK: mask}, []))
    want = expected_codes()
    want[7] = 0
    assert out[NODE_CODES].tolist() == want.tolist()
    assert out[NODE_SEMANTIC_FEATURE].shape == (16, 1) and out[NODE_SEMANTIC_FEATURE][7] == 0


def test_transform_refuses_unknown_class_bits_and_bad_config():
    sem = torch.zeros(MAP_CELLS, MAP_CELLS, dtype=torch.uint8)
    sem[0, 0] = 1 << C
    with pytest.raises(ValueError, match="beyond"):
        make_transform()(TensorDict({SEMANTIC: sem, NODE_XY: lattice_xy()}, []))
    with pytest.raises(ValueError, match="normalization"):
        make_transform(normalization="raw")
    with pytest.raises(ValueError, match="cell_size_m"):
        SemanticPrimeEncoding((0.0, 0.0), resolution_m=RES_M, cell_size_m=0.0)
    with pytest.raises(ValueError, match="prime"):
        make_transform(primes=(2, 3, 4))


def test_batched_lattices_equal_and_different():
    sem, _ = painted_map()
    sems = torch.stack([sem, torch.zeros_like(sem)])
    t = make_transform()
    same = t(TensorDict({SEMANTIC: sems, NODE_XY: lattice_xy().expand(2, 16, 2)}, [2]))
    assert same[NODE_CODES].tolist() == [expected_codes().tolist(), [0] * 16]
    shifted = lattice_xy().flip(0)  # the same nodes in reverse order
    mixed = t(TensorDict({SEMANTIC: sems[:1].expand(2, -1, -1),
                          NODE_XY: torch.stack([lattice_xy(), shifted])}, [2]))
    assert mixed[NODE_CODES][0].tolist() == expected_codes().tolist()
    assert mixed[NODE_CODES][1].tolist() == expected_codes()[::-1].tolist()


class LatticeEnv(StubEnv):
    """A fixed 4 x 4 lattice over a map whose semantic bits are redrawn at random each step."""

    def __init__(self) -> None:
        super().__init__(Composite(
            semantic=Bounded(0, 2 ** C - 1, shape=(MAP_CELLS, MAP_CELLS), dtype=torch.uint8),
            node_xy=Unbounded(shape=(16, 2), dtype=torch.float32),
        ))
        self._gen = torch.Generator().manual_seed(0)

    def _obs(self) -> dict[str, torch.Tensor]:
        sem = torch.randint(0, 2 ** C, (MAP_CELLS, MAP_CELLS), generator=self._gen)
        sem = sem * (torch.rand(MAP_CELLS, MAP_CELLS, generator=self._gen) < 0.002)
        return {SEMANTIC: sem.to(torch.uint8), NODE_XY: lattice_xy()}

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        return TensorDict({**self._obs(), "done": torch.tensor([False]),
                           "terminated": torch.tensor([False])}, [])

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        return TensorDict({**self._obs(), "reward": torch.zeros(1), "done": torch.tensor([False]),
                           "terminated": torch.tensor([False])}, [])

    def _set_seed(self, seed: int | None) -> None:
        self._gen.manual_seed(seed or 0)


def reference_codes(sem: torch.Tensor) -> list[int]:
    """Per-node codes by a plain loop over the 4 x 4 blocks."""
    out = []
    for r, c in itertools.product(range(NODES_PER_SIDE), repeat=2):
        block = sem[10 * r:10 * r + 10, 10 * c:10 * c + 10].numpy()
        mask = int(np.bitwise_or.reduce(block, axis=None))
        out.append(int(prime_encode(((mask >> np.arange(C)) & 1).astype(bool), DEFAULT_PRIMES)))
    return out


def test_transformed_env_specs_and_rollout():
    env = TransformedEnv(LatticeEnv(), make_transform(normalization="index"))
    check_env_specs(env)
    spec = env.observation_spec
    assert spec[NODE_CODES].shape == (16,) and spec[NODE_CODES].dtype == torch.int64
    assert spec[NODE_SEMANTIC_FEATURE].shape == (16, 1)
    rollout = env.rollout(4)
    for t in range(4):
        assert rollout[NODE_CODES][t].tolist() == reference_codes(rollout[SEMANTIC][t])
        nxt = rollout["next"]
        assert nxt[NODE_CODES][t].tolist() == reference_codes(nxt[SEMANTIC][t])


def test_replay_buffer_sample():
    rollout = LatticeEnv().rollout(6)
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(16), batch_size=4,
                                transform=make_transform())
    rb.extend(rollout)
    sample = rb.sample()
    assert sample[NODE_CODES].shape == (4, 16)
    assert sample["next", NODE_CODES].shape == (4, 16)
    assert sample[NODE_SEMANTIC_FEATURE].shape == (4, 16, 1)
    for i in range(4):
        assert sample[NODE_CODES][i].tolist() == reference_codes(sample[SEMANTIC][i])
    assert NODE_CODES not in rb.storage[:]  # storage unchanged


def test_normalize_codes_bounds():
    table = code_table()
    for mode in ("scaled", "log", "index"):
        values = normalize_codes(table, normalization=mode)
        assert values.min() == 0.0 and values.max() == pytest.approx(1.0)
        order = np.argsort(table)
        assert (np.diff(values[order]) > 0).all()  # strictly increasing in the code
