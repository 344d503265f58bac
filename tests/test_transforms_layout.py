"""Layout matching: the paper's per-step count and the episode bookkeeping (object clusters, matches
paid once) on hand-built graphs, the LayoutMatchReward transform, and the standard chain on a
validation office."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from conftest import StubEnv
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.scene.model import SEMANTIC_CLASSES
from rasls.transforms.graph import GraphAugmentation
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
    LayoutLedger,
    LayoutMatchReward,
    cluster_matches,
    layout_match_count,
    object_clusters,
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


def test_transform_pays_objects_first_seen_in_one_step():
    """A chair and a desk first seen in the same step match (the paper's per-step count, which
    needs one side explored before the step, pays nothing for them); the next step, with nothing
    new, pays nothing."""
    before = graph_td([True, True, False], [0, 0, 0])
    after = graph_td([True, True, True], [CHAIR, 0, DESK], reward=torch.zeros(1))
    reward = LayoutMatchReward()
    out = reward._step(before, after)
    assert out[LAYOUT_TERM].item() == 1.0
    again = graph_td([True, True, True], [CHAIR, 0, DESK], reward=torch.zeros(1))
    assert reward._step(out, again)[LAYOUT_TERM].item() == 0.0
    nbr, mask = path_graph(3)
    assert count(nbr, mask, [CHAIR, 0, DESK], new=[0, 2], explored=[1]) == 0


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
    # step 2 reveals the desk (the chair 2 hops away); step 5 a sofa and a coffee table on one
    # node, which match each other (0 hops)
    assert terms == [0.0, 0.5, 0.0, 0.0, 0.5]
    assert rollout["next", REWARD].flatten().tolist() == [1.0, 1.5, 1.0, 1.0, 1.5]
    # A reset clears the episode: the second episode pays as the first.
    assert env.rollout(10)["next", LAYOUT_TERM].flatten().tolist() == terms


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


# ------------------------------------------------------------------ object clusters and matches
def clusters_of(found) -> list[tuple[int, list[int]]]:
    """(class index, member nodes) of each cluster, in cluster order."""
    return [(int(found.classes[m]), found.members(m).tolist()) for m in range(found.count)]


def test_object_clusters_join_neighbouring_nodes_of_a_class():
    nbr, mask = path_graph(5)
    # desks at 0, 1 (one desk seen from two nodes) and 3; a chair with the desk at 1; a sofa at 4
    codes = np.array([DESK, DESK * CHAIR, 0, DESK, SOFA])
    found = object_clusters(nbr, mask, codes)
    assert clusters_of(found) == [(0, [0, 1]), (0, [3]), (1, [1]), (4, [4])]
    assert found.labels.shape == (5, C) and found.labels[2].tolist() == [-1] * C
    # two hops join the desks through the empty node 2
    assert clusters_of(object_clusters(nbr, mask, codes, cluster_hops=2)) == [
        (0, [0, 1, 3]), (1, [1]), (4, [4])]
    # a cut edge splits the desk; an inactive node's code is ignored
    cut = mask.copy()
    cut[0, 1] = cut[1, 0] = False
    assert clusters_of(object_clusters(nbr, cut, codes))[:2] == [(0, [0]), (0, [1])]
    active = np.array([True, True, True, False, True])
    assert clusters_of(object_clusters(nbr, mask, codes, node_mask=active)) == [
        (0, [0, 1]), (1, [1]), (4, [4])]


def test_cluster_matches_by_hand():
    nbr, mask = path_graph(6)
    # desk {0, 1}, chair {1}, desk {4}, chair {5}
    codes = np.array([DESK, DESK * CHAIR, 0, 0, DESK, CHAIR])
    found = object_clusters(nbr, mask, codes)
    assert clusters_of(found) == [(0, [0, 1]), (0, [4]), (1, [1]), (1, [5])]
    # within 3 hops: desk{0,1}-desk{4} (3), desk{0,1}-chair{1} (0), desk{4}-chair{1} (3),
    # desk{4}-chair{5} (1), chair{1}-chair{5} (4: too far)
    assert cluster_matches(nbr, mask, found).tolist() == [[0, 1], [0, 2], [1, 2], [1, 3]]
    assert cluster_matches(nbr, mask, found, depth=0).tolist() == [[0, 2]]
    assert cluster_matches(nbr, mask, found, depth=4).tolist() == [
        [0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    # one desk is never its own match; classes outside K never match
    one = object_clusters(nbr, mask, np.array([DESK, DESK, DESK, 0, 0, 0]))
    assert one.count == 1 and cluster_matches(nbr, mask, one).tolist() == []
    apart = object_clusters(nbr, mask, np.array([CHAIR, 0, CTABLE, 0, BTABLE, 0]))
    assert cluster_matches(nbr, mask, apart).tolist() == []


@pytest.mark.parametrize(("call", "message"), [
    (lambda nbr, mask: object_clusters(nbr, mask, np.array([2, 0, 3]), cluster_hops=0),
     "cluster_hops"),
    (lambda nbr, mask: object_clusters(nbr, mask, np.array([4, 0, 3])), "code 4"),
    (lambda nbr, mask: object_clusters(nbr, mask, np.array([2, 0, 3]),
                                       node_mask=np.ones(2, dtype=bool)), "node_mask"),
    (lambda nbr, mask: cluster_matches(nbr, mask, object_clusters(nbr, mask, np.zeros(
        3, dtype=np.int64)), depth=-1), "depth"),
    (lambda nbr, mask: LayoutLedger(cluster_hops=0), "cluster_hops"),
    (lambda nbr, mask: LayoutLedger().observe(nbr, mask, np.array([2, 0])), "codes"),
    (lambda nbr, mask: LayoutMatchReward(cluster_hops=0), "cluster_hops"),
])
def test_cluster_bad_inputs(call, message):
    nbr, mask = path_graph(3)
    with pytest.raises(ValueError, match=message):
        call(nbr, mask)


# ------------------------------------------------------------------ the episode ledger
def ledger_run(observations, nbr, mask, **kwargs) -> list[int]:
    """New matches of each observation after the first (the reset, which seeds the ledger)."""
    ledger = LayoutLedger(**kwargs)
    ledger.observe(nbr, mask, np.asarray(observations[0], dtype=np.int64))
    return [ledger.observe(nbr, mask, np.asarray(codes, dtype=np.int64))
            for codes in observations[1:]]


def test_a_code_that_gains_a_class_bit_does_not_pay_again():
    """The measured defect: a chair bit added to the desk's node, then more of the desk seen on
    the next node. The paper's per-step count re-pays the desk-chair match each time."""
    nbr, mask = path_graph(4)
    steps = [[CHAIR, 0, 0, 0], [CHAIR, DESK, 0, 0], [CHAIR, DESK * CHAIR, 0, 0],
             [CHAIR, DESK * CHAIR, DESK, 0]]
    assert ledger_run(steps, nbr, mask) == [1, 0, 0]
    # the per-step count on the same transitions (changed codes taken as new)
    per_step = [count(nbr, mask, steps[2], new=[1], explored=[0, 2, 3]),
                count(nbr, mask, steps[3], new=[2], explored=[0, 1, 3])]
    assert per_step == [1, 2]


def test_a_genuinely_new_cluster_pays():
    nbr, mask = path_graph(6)
    steps = [[CHAIR, DESK, 0, 0, 0, 0],           # the reset: chair{0}-desk{1} known
             [CHAIR, DESK, 0, DESK, 0, 0],        # a second desk, 2 hops from the first
             [CHAIR, DESK, 0, DESK, 0, CHAIR]]    # a second chair, 2 hops from the second desk
    # step 1: desk{3}-desk{1} (2 hops) and desk{3}-chair{0} (3); step 2: chair{5}-desk{3} (2)
    # only, as chair{5}-desk{1} is 4 hops and chair{5}-chair{0} 5
    assert ledger_run(steps, nbr, mask) == [2, 1]
    assert ledger_run(steps, nbr, mask, depth=1) == [0, 0]


def test_merges_splits_and_lost_bits_do_not_pay_again():
    nbr, mask = path_graph(4)
    ledger = LayoutLedger()
    # the reset: desk{0}-desk{2}, desk{0}-chair{3}, desk{2}-chair{3} are known
    assert ledger.observe(nbr, mask, np.array([DESK, 0, DESK, CHAIR])) == 3
    assert ledger.paid_count == 3
    # the gap fills: the two desks are one object (one desk-chair pair left); nothing new
    assert ledger.observe(nbr, mask, np.array([DESK, DESK, DESK, CHAIR])) == 0
    assert ledger.paid_count == 1
    # an edge disappears and cuts the desk in two: still one object, no desk-desk match
    cut = mask.copy()
    cut[1, 1] = cut[2, 0] = False
    assert ledger.observe(nbr, cut, np.array([DESK, DESK, DESK, CHAIR])) == 0
    # the chair's detection is lost and found again on the same node: the same chair
    assert ledger.observe(nbr, mask, np.array([DESK, DESK, DESK, 0])) == 0
    assert ledger.observe(nbr, mask, np.array([DESK, DESK, DESK, CHAIR])) == 0
    assert ledger.paid_count == 1
    ledger.reset()
    assert ledger.paid_count == 0
    assert ledger.observe(nbr, mask, np.array([DESK, 0, 0, CHAIR])) == 1


def test_two_paid_objects_that_merge_keep_their_matches():
    nbr, mask = path_graph(5)
    steps = [[0, 0, CHAIR, 0, 0], [DESK, 0, CHAIR, 0, 0], [DESK, 0, CHAIR, 0, DESK],
             [DESK, DESK, DESK * CHAIR, DESK, DESK]]
    # desk{0}-chair, then desk{4}-chair and desk{4}-desk{0} (4 hops: no); the last step joins the
    # desks into one object whose matches were all paid
    assert ledger_run(steps, nbr, mask) == [1, 1, 0]


# ------------------------------------------------------------------ the transform's episode state
def test_transform_partial_reset_forward_and_clone_keep_episodes_apart():
    reward = LayoutMatchReward()
    start = torch.stack([graph_td([True, True, False], [CHAIR, 0, 0], reward=torch.zeros(1)),
                         graph_td([True, True, False], [CHAIR, 0, 0], reward=torch.zeros(1))])
    reward._reset(TensorDict({}, [2]), start.clone())
    step = torch.stack([graph_td([True, True, True], [CHAIR, 0, DESK], reward=torch.zeros(1)),
                        graph_td([True, True, True], [CHAIR, 0, DESK], reward=torch.zeros(1))])
    assert reward._step(start, step.clone())[LAYOUT_TERM].flatten().tolist() == [1.0, 1.0]
    # a stored transition is paid on its own, and leaves the episodes alone
    stored = start[0].clone()
    stored["next"] = step[0].clone()
    assert reward(stored)["next", LAYOUT_TERM].tolist() == [1.0]
    # only the second environment starts a new episode (its reset observation sees no objects)
    partial = TensorDict({"_reset": torch.tensor([[False], [True]])}, [2])
    reward._reset(partial, torch.stack([
        step[0].clone(), graph_td([True, True, True], [0, 0, 0], reward=torch.zeros(1))]))
    again = step.clone()
    assert reward._step(step, again)[LAYOUT_TERM].flatten().tolist() == [0.0, 1.0]
    # a clone starts with no episode state (here: seeded from the observation at t)
    twin = reward.clone()
    assert twin._ledgers == [] and reward._ledgers != []
    assert twin._step(start, step.clone())[LAYOUT_TERM].flatten().tolist() == [1.0, 1.0]


# ------------------------------------------------------------------ property
GRID_SIDE = 3
CLASS_CODES = (0, DESK, CHAIR, SOFA, CTABLE, DESK * CHAIR)
"""Codes drawn for the property test: few classes, so that clusters meet often."""


def created_object_bound(observations, prior=DEFAULT_LAYOUT_PRIOR) -> int:
    """Class-compatible pairs of the objects an episode created, from its ``(neighbors,
    neighbor_mask, codes)`` observations: a cluster none of whose (node, class) items was in any
    earlier cluster is a new object."""
    seen: set[tuple[int, int]] = set()
    created = np.zeros(C, dtype=np.int64)
    for nbr, mask, codes in observations:
        for cls, members in clusters_of(object_clusters(nbr, mask, codes)):
            items = {(int(n), cls) for n in members}
            created[cls] += not items & seen
            seen |= items
    bound = 0
    for a in range(C):
        for b in range(a, C):
            if prior[a, b]:
                bound += math.comb(int(created[a]), 2) if a == b else int(created[a] * created[b])
    return bound


@st.composite
def grid_episodes(draw):
    nbr, full = grid_graph(GRID_SIDE)
    n = GRID_SIDE * GRID_SIDE
    steps = draw(st.integers(1, 6))
    out = []
    for _ in range(steps):
        codes = np.array(draw(st.lists(st.sampled_from(CLASS_CODES), min_size=n, max_size=n)),
                         dtype=np.int64)
        keep = np.array(draw(st.lists(st.booleans(), min_size=full.size, max_size=full.size)),
                        dtype=bool).reshape(full.shape)
        out.append((nbr, full & keep, codes))
    return out


@settings(max_examples=60, deadline=None)
@given(grid_episodes())
def test_episode_layout_reward_is_bounded_by_distinct_object_pairs(observations):
    alpha = 0.5
    ledger = LayoutMatchReward(alpha=alpha).new_ledger()
    total = 0.0
    for i, (nbr, mask, codes) in enumerate(observations):
        paid = alpha * ledger.observe(nbr, mask, codes)
        total += paid if i else 0.0  # the first observation is the reset
        assert ledger.observe(nbr, mask, codes) == 0  # the same observation again pays nothing
    bound = created_object_bound(observations)
    assert total <= alpha * bound
    assert ledger.paid_count <= bound


# ------------------------------------------------------------------ the standard chain
@pytest.fixture(scope="module")
def val_env():
    import rasls

    env = rasls.make_env("val", episode={"max_decision_steps": 64})
    yield env
    env.close()


def graph_of(td: TensorDictBase) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(neighbors, neighbor_mask, codes)`` of an observation, codes of active nodes only."""
    codes = np.where(td[NODE_MASK].numpy(), td[NODE_CODES].numpy(), 0)
    return td[NEIGHBORS].numpy(), td[NEIGHBOR_MASK].numpy(), codes


def test_a_robot_that_stays_in_place_earns_no_layout_reward(val_env, monkeypatch):
    """A few random moves to see objects, then the current pose as waypoint at every step: the
    codes stay as they are and nothing is paid after the first standing step."""
    env = val_env
    env.set_seed(1)
    torch.manual_seed(1)
    td = env.reset()
    for _ in range(3):
        td = env.step_mdp(env.step(td.set("action", env.action_spec.rand())))
    assert (td[NODE_CODES] != 0).any()  # objects in view
    graph = env.transform[0]
    assert isinstance(graph, GraphAugmentation)
    monkeypatch.setattr(graph, "waypoint_for",
                        lambda slot, tensordict=None: tensordict["pose"][:2].float().clone())
    layout = []
    for _ in range(8):
        out = env.step(td.set("action", torch.tensor(0)))
        layout.append(out["next", LAYOUT_TERM].item())
        td = env.step_mdp(out)
    assert layout[1:] == [0.0] * 7
    assert (td[NODE_CODES] != 0).any()


def test_a_robot_that_stays_near_its_start_is_paid_once_per_object_pair(val_env):
    """The measured defect: hopping between the nodes next to the start, the robot sees more of
    the same desks as it turns (node codes keep changing); the paper's per-step count paid 6 twice
    for objects already paid. Each match is paid once: the episode's layout reward is bounded by
    the compatible pairs of the objects it discovered."""
    env = val_env
    env.set_seed(0)
    td = env.reset()
    start = td["pose"][:2].clone()
    observations, layout, changed = [graph_of(td)], [], 0
    for t in range(22):
        cur = int(td["current_node"])
        valid = td["action_mask"].nonzero().flatten()
        xy = td[NODE_XY][td[NEIGHBORS][cur, valid]]
        goal = start if t % 2 else td["pose"][:2]
        action = valid[((xy - goal) ** 2).sum(-1).argmin()]
        out = env.step(td.set("action", action))
        layout.append(out["next", LAYOUT_TERM].item())
        changed += int((out["next", NODE_CODES] != td[NODE_CODES]).sum())
        td = env.step_mdp(out)
        observations.append(graph_of(td))
    assert changed > 0 and sum(layout) > 0
    assert sum(layout) <= created_object_bound(observations)
