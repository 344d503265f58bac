"""Layout matching: layout_match_count on hand-built graphs and the LayoutMatchReward transform."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import StubEnv
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.scene.model import SEMANTIC_CLASSES
from rasls.transforms.keys import (
    NEIGHBOR_MASK,
    NEIGHBORS,
    NODE_CODES,
    NODE_MASK,
    NODE_XY,
    REWARD,
    SEMANTIC,
)
from rasls.transforms.layout import (
    DEFAULT_LAYOUT_PRIOR,
    LAYOUT_TERM,
    LayoutMatchReward,
    layout_match_count,
)
from rasls.transforms.semantic import DEFAULT_PRIMES, SemanticPrimeEncoding

C = len(SEMANTIC_CLASSES)
DESK, CHAIR, BTABLE, BCHAIR, SOFA, CTABLE = (DEFAULT_PRIMES[i] for i in range(C))


def path_graph(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes 0 - 1 - ... - n-1; slot 0 the left neighbour, slot 1 the right (padding: self)."""
    idx = np.arange(n)
    nbr = np.stack([np.maximum(idx - 1, 0), np.minimum(idx + 1, n - 1)], axis=1)
    mask = np.stack([idx > 0, idx < n - 1], axis=1)
    return nbr, mask


def grid_graph(side: int) -> tuple[np.ndarray, np.ndarray]:
    """A 4-connected side x side grid, node r * side + c; slots left, right, down, up."""
    r, c = np.divmod(np.arange(side * side), side)
    nbr, mask = [], []
    for dr, dc in ((0, -1), (0, 1), (-1, 0), (1, 0)):
        rr, cc = r + dr, c + dc
        ok = (rr >= 0) & (rr < side) & (cc >= 0) & (cc < side)
        nbr.append(np.where(ok, rr * side + cc, r * side + c))
        mask.append(ok)
    return np.stack(nbr, axis=1), np.stack(mask, axis=1)


def count(nbr, mask, codes, new, explored, depth=3, **kwargs) -> int:
    n = len(codes)
    new_b = np.zeros(n, dtype=bool)
    new_b[list(new)] = True
    exp_b = np.zeros(n, dtype=bool)
    exp_b[list(explored)] = True
    return layout_match_count(nbr, mask, np.asarray(codes, dtype=np.int64), new_b, exp_b,
                              DEFAULT_LAYOUT_PRIOR, DEFAULT_PRIMES, depth=depth, **kwargs)


def test_default_prior():
    k = DEFAULT_LAYOUT_PRIOR
    assert k.shape == (C, C) and k.dtype == np.bool_ and (k == k.T).all()
    names = SEMANTIC_CLASSES
    pairs = {(names[i], names[j]) for i, j in zip(*np.nonzero(np.triu(k)), strict=True)}
    assert pairs == {("office_desk", "office_chair"), ("breakfast_table", "breakfast_chair"),
                     ("sofa", "coffee_table"), ("office_desk", "office_desk"),
                     ("office_chair", "office_chair"), ("breakfast_chair", "breakfast_chair"),
                     ("sofa", "sofa")}
    assert not DEFAULT_LAYOUT_PRIOR.flags.writeable


@pytest.mark.parametrize(("hops", "depth", "expected"), [
    (1, 3, 1), (2, 3, 1), (3, 3, 1), (4, 3, 0), (3, 1, 0), (1, 1, 1), (3, 2, 0), (1, 0, 0),
])
def test_path_graph_hops(hops, depth, expected):
    nbr, mask = path_graph(6)
    codes = [0] * 6
    codes[0], codes[hops] = DESK, CHAIR
    assert count(nbr, mask, codes, new=[0], explored=range(1, 6), depth=depth) == expected


def test_grid_graph_hops():
    nbr, mask = grid_graph(4)
    codes = [0] * 16
    codes[0] = DESK                # corner (0, 0), new
    codes[1 * 4 + 2] = CHAIR       # (1, 2): 3 hops
    codes[3 * 4 + 3] = CHAIR       # (3, 3): 6 hops
    codes[2 * 4 + 2] = CHAIR       # (2, 2): 4 hops
    explored = range(1, 16)
    assert count(nbr, mask, codes, [0], explored, depth=3) == 1
    assert count(nbr, mask, codes, [0], explored, depth=4) == 2
    assert count(nbr, mask, codes, [0], explored, depth=6) == 3
    assert count(nbr, mask, codes, [0], explored, depth=2) == 0


def test_non_matching_classes_count_zero():
    nbr, mask = path_graph(3)
    assert count(nbr, mask, [DESK, SOFA, CTABLE], [0], [1, 2]) == 0
    assert count(nbr, mask, [CHAIR, BTABLE, 0], [0], [1, 2]) == 0


def test_unexplored_or_empty_nodes_do_not_count():
    nbr, mask = path_graph(4)
    # the chair at 1 is new too (not explored); the chair at 2 explored; node 3 empty
    assert count(nbr, mask, [DESK, CHAIR, CHAIR, 0], new=[0, 1], explored=[2, 3]) == 2
    assert count(nbr, mask, [DESK, CHAIR, 0, 0], new=[0, 1], explored=[2, 3]) == 0
    assert count(nbr, mask, [0, 0, CHAIR, 0], new=[0, 1], explored=[2, 3]) == 0


def test_one_cluster_counts_an_explored_node_once():
    nbr, mask = path_graph(3)  # desks at 0 and 2, both beside the chair at 1
    assert count(nbr, mask, [DESK, CHAIR, DESK], new=[0, 2], explored=[1]) == 1


def test_two_clusters_count_an_explored_node_once_each():
    nbr, mask = path_graph(3)  # a chair (matches desk) and a desk (desk-desk) beside a desk
    assert count(nbr, mask, [CHAIR, DESK, DESK], new=[0, 2], explored=[1]) == 2


def test_multi_class_codes_match_through_any_class():
    nbr, mask = path_graph(2)
    assert count(nbr, mask, [SOFA * CHAIR, CTABLE], [0], [1]) == 1   # via sofa - coffee table
    assert count(nbr, mask, [CHAIR, CTABLE], [0], [1]) == 0
    assert count(nbr, mask, [BTABLE, BCHAIR * SOFA], [0], [1]) == 1  # explored side multi-class
    assert count(nbr, mask, [DESK * CHAIR, CHAIR], [0], [1]) == 1


def test_edges_are_undirected_and_masked():
    nbr = np.array([[0], [0]])           # only node 1 lists node 0
    mask = np.array([[False], [True]])
    assert count(nbr, mask, [DESK, CHAIR], [0], [1]) == 1
    nbr, mask = path_graph(3)
    mask[1, 1] = mask[2, 0] = False      # cut the edge 1 - 2
    assert count(nbr, mask, [DESK, 0, CHAIR], [0], [1, 2]) == 0


def test_accepts_torch_inputs():
    nbr, mask = path_graph(3)
    got = layout_match_count(torch.from_numpy(nbr), torch.from_numpy(mask),
                             torch.tensor([DESK, 0, CHAIR]), torch.tensor([True, False, False]),
                             torch.tensor([False, True, True]), torch.from_numpy(
                                 DEFAULT_LAYOUT_PRIOR.copy()), DEFAULT_PRIMES)
    assert got == 1


@pytest.mark.parametrize(("change", "message"), [
    (dict(prior=np.ones((C, C - 1), dtype=bool)), "square"),
    (dict(prior=np.triu(np.ones((C, C), dtype=bool))), "symmetric"),
    (dict(prior=np.ones((C - 1, C - 1), dtype=bool)), "primes"),
    (dict(depth=-1), "depth"),
    (dict(codes=np.array([2, 0], dtype=np.int64)), "codes"),
    (dict(codes=np.array([4, 0, 3], dtype=np.int64)), "code 4"),
    (dict(neighbor_mask=np.ones((3, 1), dtype=bool)), "neighbor_mask"),
    (dict(neighbors=np.array([[1, 0], [0, 2], [1, 9]])), "neighbors"),
    (dict(new_nodes=np.ones(3, dtype=bool)), "disjoint"),
    (dict(explored_nodes=np.ones(2, dtype=bool)), "explored_nodes"),
])
def test_bad_inputs(change, message):
    nbr, mask = path_graph(3)
    args = dict(neighbors=nbr, neighbor_mask=mask, codes=np.array([2, 0, 3], dtype=np.int64),
                new_nodes=np.array([True, False, False]),
                explored_nodes=np.array([False, True, True]), prior=DEFAULT_LAYOUT_PRIOR,
                primes=DEFAULT_PRIMES, depth=3)
    args.update(change)
    with pytest.raises(ValueError, match=message):
        layout_match_count(**args)


# ------------------------------------------------------------------ transform
def graph_td(active: list[bool], codes: list[int], **extra) -> TensorDict:
    nbr, mask = path_graph(len(active))
    act = torch.tensor(active)
    mask_t = torch.from_numpy(mask) & act[:, None] & act[torch.from_numpy(nbr)]
    return TensorDict({NODE_MASK: act, NODE_CODES: torch.tensor(codes),
                       NEIGHBORS: torch.from_numpy(nbr), NEIGHBOR_MASK: mask_t, **extra}, [])


def test_transform_on_hand_built_transition():
    # t: nodes 0-2 known, a chair at 0; t+1: nodes 3, 4 appear, a desk at 3 (3 hops) and at 4
    before = graph_td([True, True, True, False, False, False], [CHAIR, 0, 0, 0, 0, 0])
    after = graph_td([True, True, True, True, True, False], [CHAIR, 0, 0, DESK, DESK, 0],
                     reward=torch.tensor([1.5]))
    out = LayoutMatchReward(alpha=0.25)._step(before, after.clone())
    assert out[LAYOUT_TERM].dtype == torch.float32 and out[LAYOUT_TERM].shape == (1,)
    assert out[LAYOUT_TERM].item() == pytest.approx(0.25)
    assert out[REWARD].item() == pytest.approx(1.75)
    deep = LayoutMatchReward(alpha=0.25, depth=2)._step(before, after.clone())
    assert deep[LAYOUT_TERM].item() == 0.0 and deep[REWARD].item() == pytest.approx(1.5)


def test_transform_uses_codes_of_explored_nodes_at_t():
    # the chair at 0 is only recognised at t+1: not a previously known object
    before = graph_td([True, True, False], [0, 0, 0])
    after = graph_td([True, True, True], [CHAIR, 0, DESK], reward=torch.zeros(1))
    assert LayoutMatchReward()._step(before, after)[LAYOUT_TERM].item() == 0.0


def test_transform_batched():
    before = torch.stack([graph_td([True, False], [CHAIR, 0]), graph_td([True, False], [SOFA, 0])])
    after = torch.stack([graph_td([True, True], [CHAIR, DESK], reward=torch.zeros(1)),
                         graph_td([True, True], [SOFA, DESK], reward=torch.zeros(1))])
    out = LayoutMatchReward(alpha=2.0)._step(before, after)
    assert out[LAYOUT_TERM].shape == (2, 1)
    assert out[LAYOUT_TERM].flatten().tolist() == [2.0, 0.0]


def test_transform_bad_config():
    with pytest.raises(ValueError, match="alpha"):
        LayoutMatchReward(alpha=float("nan"))
    with pytest.raises(ValueError, match="depth"):
        LayoutMatchReward(depth=-1)
    with pytest.raises(ValueError, match="symmetric"):
        LayoutMatchReward(prior=np.triu(np.ones((C, C), dtype=bool)))
    with pytest.raises(ValueError, match="primes"):
        LayoutMatchReward(prior=np.ones((3, 3), dtype=bool))
    with pytest.raises(KeyError, match=r"'node_codes' not found .* at t\+1"):
        LayoutMatchReward()._step(graph_td([True], [0]), TensorDict({NODE_MASK: torch.ones(1)}))


def test_forward_on_a_stored_transition():
    before = graph_td([True, False], [CHAIR, 0])
    before["next"] = graph_td([True, True], [CHAIR, DESK], reward=torch.ones(1))
    out = LayoutMatchReward(alpha=2.0)(before)
    assert out["next", LAYOUT_TERM].tolist() == [2.0]
    assert out["next", REWARD].tolist() == [3.0]


N_PATH = 6
PATH_CODES = [CHAIR, 0, DESK, 0, 0, SOFA * CTABLE]
"""Node t becomes active at step t; the chair at 0 is active from the reset."""


class GrowingPathEnv(StubEnv):
    """A path graph of six nodes revealed one per step, with fixed codes (emits the graph keys)."""

    def __init__(self) -> None:
        super().__init__(Composite(
            node_mask=Categorical(2, shape=(N_PATH,), dtype=torch.bool),
            node_codes=Bounded(0, 30030, shape=(N_PATH,), dtype=torch.int64),
            neighbors=Bounded(0, N_PATH - 1, shape=(N_PATH, 2), dtype=torch.int64),
            neighbor_mask=Categorical(2, shape=(N_PATH, 2), dtype=torch.bool),
        ))
        self._t = 0

    def _obs(self) -> dict[str, torch.Tensor]:
        active = [i <= self._t for i in range(N_PATH)]
        codes = [c if a else 0 for c, a in zip(PATH_CODES, active, strict=True)]
        td = graph_td(active, codes)
        return {**td.to_dict(), "done": torch.tensor([self._t >= N_PATH - 1]),
                "terminated": torch.tensor([self._t >= N_PATH - 1])}

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        self._t = 0
        return TensorDict(self._obs(), [])

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        self._t += 1
        return TensorDict({**self._obs(), REWARD: torch.ones(1)}, [])


def test_transformed_env_specs_and_rollout():
    env = TransformedEnv(GrowingPathEnv(), LayoutMatchReward(alpha=0.5))
    check_env_specs(env)
    assert env.observation_spec[LAYOUT_TERM].shape == (1,)
    reset = env.reset()
    assert reset[LAYOUT_TERM].tolist() == [0.0]
    rollout = env.rollout(10)
    terms = rollout["next", LAYOUT_TERM].flatten().tolist()
    # step 2 reveals the desk (chair 2 hops away); step 5 the sofa + coffee table (no match)
    assert terms == [0.0, 0.5, 0.0, 0.0, 0.0]
    assert rollout["next", REWARD].flatten().tolist() == [1.0, 1.5, 1.0, 1.0, 1.0]


class SemanticPathEnv(StubEnv):
    """Two lattice nodes one cell apart over a 2 x 4 map; a chair is seen at reset, a desk after
    one step (the semantic layer and the graph come from the environment)."""

    def __init__(self) -> None:
        super().__init__(Composite(
            semantic=Bounded(0, 63, shape=(2, 4), dtype=torch.uint8),
            node_xy=Unbounded(shape=(2, 2), dtype=torch.float32),
            node_mask=Categorical(2, shape=(2,), dtype=torch.bool),
            neighbors=Bounded(0, 1, shape=(2, 1), dtype=torch.int64),
            neighbor_mask=Categorical(2, shape=(2, 1), dtype=torch.bool),
        ))
        self._t = 0

    def _obs(self) -> dict[str, torch.Tensor]:
        sem = torch.zeros(2, 4, dtype=torch.uint8)
        sem[0, 0] = 1 << 1                   # office chair under node 0
        both = self._t > 0
        if both:
            sem[1, 3] = 1 << 0               # office desk under node 1
        return {SEMANTIC: sem, NODE_XY: torch.tensor([[0.1, 0.1], [0.3, 0.1]]),
                NODE_MASK: torch.tensor([True, both]), NEIGHBORS: torch.tensor([[1], [0]]),
                NEIGHBOR_MASK: torch.tensor([[both], [both]]),
                "done": torch.tensor([False]), "terminated": torch.tensor([False])}

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        self._t = 0
        return TensorDict(self._obs(), [])

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        self._t += 1
        return TensorDict({**self._obs(), REWARD: torch.zeros(1)}, [])


def test_encoding_then_matching_in_one_chain():
    encode = SemanticPrimeEncoding((0.0, 0.0), resolution_m=0.1, cell_size_m=0.2)
    env = TransformedEnv(SemanticPathEnv(), Compose(encode, LayoutMatchReward(alpha=3.0)))
    check_env_specs(env)
    rollout = env.rollout(2)
    assert rollout["next", NODE_CODES].tolist() == [[3, 2], [3, 2]]
    assert rollout["next", LAYOUT_TERM].flatten().tolist() == [3.0, 0.0]


def test_an_object_detected_on_an_already_active_node_counts():
    """The floor under a node is often known before its desk is detected: a code that changes
    from 0 to a desk next to an explored chair is a new match."""
    graph = {"neighbors": torch.tensor([[1], [0]]),
             "neighbor_mask": torch.ones(2, 1, dtype=torch.bool)}
    before = TensorDict(node_mask=torch.tensor([True, True]), node_codes=torch.tensor([0, 3]),
                        **graph)
    after = TensorDict(node_mask=torch.tensor([True, True]), node_codes=torch.tensor([2, 3]),
                       reward=torch.zeros(1), **graph)
    out = LayoutMatchReward(alpha=0.5)._step(before, after)
    assert out["reward_terms", "layout"].tolist() == [0.5]
    # Nothing changed: no new node, no reward.
    again = LayoutMatchReward(alpha=0.5)._step(after.clone(), after.clone().set(
        "reward", torch.zeros(1)))
    assert again["reward_terms", "layout"].tolist() == [0.0]
