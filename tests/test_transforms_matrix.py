"""The transform test matrix, after TorchRL's own transform tests: every RASLS transform alone,
inside each sub-environment of a SerialEnv / ParallelEnv, outside a batched environment, appended
to a replay buffer, and through its public inverse ``inv()``.

All of it runs on one scripted office (:class:`ScriptedOfficeEnv`) whose episode does not depend
on the actions, so that every batched rollout must equal, element by element, the rollout of one
environment (actions aside). :class:`GraphAugmentation` holds one episode's graph: it runs inside
each sub-environment and refuses a batched parent and batched (replay-buffer) data.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import pytest
import torch
from conftest import GrowingMapEnv
from tensordict import TensorDictBase, assert_close
from torchrl.data import Bounded, Composite, LazyTensorStorage, TensorDictReplayBuffer, Unbounded
from torchrl.envs import Compose, EnvBase, ParallelEnv, SerialEnv, Transform, TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.mapping.grid import GridGeometry
from rasls.scene.model import SEMANTIC_CLASSES
from rasls.transforms import (
    CollisionPenalty,
    DifferentialMapReward,
    FrontierCountReward,
    GraphAugmentation,
    LayoutMatchReward,
    SemanticPrimeEncoding,
    TravelPenalty,
)
from rasls.transforms import keys as K
from rasls.transforms.reward_term import ClearReward

# ---------------------------------------------------------------------------- the scripted office
MAP_SHAPE = (16, 12)
"""Rows x columns of the office's belief map; GrowingMapEnv reveals four rows a step."""
RES_M = 0.25
GRID = GridGeometry(0.0, 0.0, RES_M, *MAP_SHAPE)
LATTICE = (4, 3)
"""Lattice rows x columns: one node per square metre of the 3 m x 4 m map."""
NODE_CELL_M = 1.0
NEIGHBOURS = 3
CHAIR_CELL, DESK_CELL = (1, 1), (5, 1)
"""A chair seen with the first rows, a desk one node further on, seen a step later."""
CHAIR_BITS = 1 << SEMANTIC_CLASSES.index("office_chair")
DESK_BITS = 1 << SEMANTIC_CLASSES.index("office_desk")
NUM_ENVS = 2
MAX_STEPS = 5
"""More than the episode's three steps: every rollout ends on the episode's own end."""


class ScriptedOfficeEnv(GrowingMapEnv):
    """:class:`GrowingMapEnv` with what the graph and semantic transforms read: a pose at the
    edge of the known rows, a semantic layer whose objects appear as their rows become known, and
    a waypoint action (``float32 [2]``, metres; the script ignores it)."""

    def __init__(self) -> None:
        super().__init__(MAP_SHAPE)
        width_m, height_m = GRID.size_m
        self.observation_spec = Composite(
            **self.observation_spec,
            pose=Unbounded(shape=(3,), dtype=torch.float32),
            semantic=Bounded(0, 2 ** len(SEMANTIC_CLASSES) - 1, shape=MAP_SHAPE,
                             dtype=torch.uint8),
        )
        self.action_spec = Bounded(torch.zeros(2), torch.tensor([width_m, height_m]), shape=(2,),
                                   dtype=torch.float32)

    def _obs(self) -> dict[str, torch.Tensor]:
        known_rows = self._t * self.ROWS_PER_STEP
        semantic = torch.zeros(MAP_SHAPE, dtype=torch.uint8)
        semantic[CHAIR_CELL] = CHAIR_BITS
        semantic[DESK_CELL] = DESK_BITS
        semantic[known_rows:] = 0
        pose_y_m = max(known_rows - 1, 1) * RES_M
        return {**super()._obs(), K.SEMANTIC: semantic,
                K.POSE: torch.tensor([GRID.size_m[0] / 2, pose_y_m, 0.0])}


def graph() -> GraphAugmentation:
    return GraphAugmentation(GRID, LATTICE, NEIGHBOURS)


def semantic() -> SemanticPrimeEncoding:
    return SemanticPrimeEncoding((GRID.origin_x_m, GRID.origin_y_m), RES_M, NODE_CELL_M)


def office_with_graph() -> EnvBase:
    return TransformedEnv(ScriptedOfficeEnv(), graph())


def office_with_codes() -> EnvBase:
    return TransformedEnv(ScriptedOfficeEnv(), Compose(graph(), semantic()))


CASES: dict[str, tuple[Callable[[], EnvBase], Callable[[], Transform]]] = {
    "GraphAugmentation": (ScriptedOfficeEnv, graph),
    "SemanticPrimeEncoding": (office_with_graph, semantic),
    "LayoutMatchReward": (office_with_codes, LayoutMatchReward),
    "DifferentialMapReward": (ScriptedOfficeEnv, partial(DifferentialMapReward, RES_M)),
    "TravelPenalty": (ScriptedOfficeEnv, TravelPenalty),
    "CollisionPenalty": (ScriptedOfficeEnv, CollisionPenalty),
    "FrontierCountReward": (ScriptedOfficeEnv, FrontierCountReward),
    "ClearReward": (ScriptedOfficeEnv, ClearReward),
}
"""Each transform with the environment it reads (the ones it needs before it included)."""
PER_ENVIRONMENT = ("GraphAugmentation",)
"""Transforms that hold one episode and refuse a batched parent (they run in each sub-env)."""
BATCHABLE = tuple(name for name in CASES if name not in PER_ENVIRONMENT)
BATCHED_PARENT_ERROR = r"cannot run on a batched environment.*SerialEnv\(n, lambda"
ENV_ONLY_ERROR = r"runs only inside an unbatched environment"


def transformed(name: str) -> EnvBase:
    """The case's environment with its transform appended."""
    make_base, make_transform = CASES[name]
    return make_base().append_transform(make_transform())


def reference_rollout(make_env: Callable[[], EnvBase]) -> TensorDictBase:
    env = make_env()
    try:
        return env.rollout(MAX_STEPS)
    finally:
        env.close(raise_if_closed=False)


def assert_same_rollout(batched: TensorDictBase, reference: TensorDictBase) -> None:
    """Each element of a batched rollout ``[NUM_ENVS, T]`` equals the single-env ``reference``
    (the random actions aside)."""
    assert batched.batch_size == (NUM_ENVS, *reference.batch_size)
    for element in batched.unbind(0):
        assert_close(element.exclude(K.ACTION), reference.exclude(K.ACTION))


def full_chain(graph_inside: bool = True) -> Compose:
    """Every transform, in the standard chain's order (the graph first when ``graph_inside``)."""
    parts = [graph()] if graph_inside else []
    return Compose(*parts, semantic(), ClearReward(), DifferentialMapReward(RES_M),
                   LayoutMatchReward(), TravelPenalty(), CollisionPenalty(),
                   FrontierCountReward())


def office_with_full_chain() -> EnvBase:
    return TransformedEnv(ScriptedOfficeEnv(), full_chain())


def office_with_graph_then_chain() -> EnvBase:
    """What :func:`test_trans_parallel_env_check` builds, for one environment."""
    return office_with_graph().append_transform(full_chain(graph_inside=False))


# ---------------------------------------------------------------------------- in an environment
@pytest.mark.parametrize("name", list(CASES))
def test_single_trans_env_check(name: str) -> None:
    env = transformed(name)
    check_env_specs(env)
    rollout = env.rollout(MAX_STEPS)
    for key in env.transform.out_keys:
        assert key in rollout["next"].keys(True), key


@pytest.mark.parametrize("name", list(CASES))
def test_serial_trans_env_check(name: str) -> None:
    """The transform inside each sub-environment of a SerialEnv."""
    env = SerialEnv(NUM_ENVS, partial(transformed, name))
    try:
        check_env_specs(env)
        assert_same_rollout(env.rollout(MAX_STEPS), reference_rollout(partial(transformed, name)))
    finally:
        env.close(raise_if_closed=False)


@pytest.mark.parametrize("name", BATCHABLE)
def test_trans_serial_env_check(name: str) -> None:
    """The transform outside a SerialEnv, on the batched data of its sub-environments."""
    make_base, make_transform = CASES[name]
    env = TransformedEnv(SerialEnv(NUM_ENVS, make_base), make_transform())
    try:
        check_env_specs(env)
        assert_same_rollout(env.rollout(MAX_STEPS), reference_rollout(partial(transformed, name)))
    finally:
        env.close(raise_if_closed=False)


@pytest.mark.parametrize("name", PER_ENVIRONMENT)
def test_trans_serial_env_check_refuses_a_per_environment_transform(name: str) -> None:
    make_base, make_transform = CASES[name]
    batched = SerialEnv(NUM_ENVS, make_base)
    try:
        with pytest.raises(ValueError, match=BATCHED_PARENT_ERROR):
            TransformedEnv(batched, make_transform())
    finally:
        batched.close(raise_if_closed=False)


def test_parallel_trans_env_check() -> None:
    """Every transform, chained, inside each sub-environment of a ParallelEnv."""
    env = ParallelEnv(NUM_ENVS, office_with_full_chain, mp_start_method="fork")
    try:
        check_env_specs(env)
        assert_same_rollout(env.rollout(MAX_STEPS), reference_rollout(office_with_full_chain))
    finally:
        env.close(raise_if_closed=False)


def test_trans_parallel_env_check() -> None:
    """Every batchable transform, chained, outside a ParallelEnv whose sub-environments hold the
    graph; the graph itself outside it is refused."""
    parallel = ParallelEnv(NUM_ENVS, office_with_graph, mp_start_method="fork")
    try:
        with pytest.raises(ValueError, match=BATCHED_PARENT_ERROR):
            TransformedEnv(parallel, graph())
        env = TransformedEnv(parallel, full_chain(graph_inside=False))
        check_env_specs(env)
        assert_same_rollout(env.rollout(MAX_STEPS),
                            reference_rollout(office_with_graph_then_chain))
    finally:
        parallel.close(raise_if_closed=False)


# ---------------------------------------------------------------------------- outside one
@pytest.mark.parametrize("name", BATCHABLE)
def test_transform_rb(name: str) -> None:
    """On a replay buffer the transform computes its keys on each sample, as the environment
    would have, and leaves the storage unchanged."""
    make_base, make_transform = CASES[name]
    stored = reference_rollout(make_base)
    expected = reference_rollout(partial(transformed, name))
    transform = make_transform()
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(MAX_STEPS), batch_size=MAX_STEPS,
                                transform=transform)
    rb.extend(stored)
    sample = rb.sample()
    index = sample["index"]
    assert transform.out_keys
    for key in transform.out_keys:
        torch.testing.assert_close(sample["next", key], expected["next", key][index])
    assert_close(rb.storage[:].exclude("index"), stored)


@pytest.mark.parametrize("name", PER_ENVIRONMENT)
def test_transform_rb_refuses_a_per_environment_transform(name: str) -> None:
    """The graph cannot be rebuilt from stored transitions: a replay buffer refuses the
    transform on ``extend`` (whose inverse meets batched data), and so does its ``forward``."""
    make_transform = CASES[name][1]
    stored = reference_rollout(partial(transformed, name))
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(MAX_STEPS), batch_size=MAX_STEPS,
                                transform=make_transform())
    with pytest.raises(RuntimeError, match=ENV_ONLY_ERROR):
        rb.extend(stored)
    with pytest.raises(RuntimeError, match=r"runs only inside an environment"):
        make_transform()(stored)


@pytest.mark.parametrize("name", BATCHABLE)
def test_transform_inverse(name: str) -> None:
    """A transform without inverse keys leaves the data to ``inv()`` unchanged."""
    transform = CASES[name][1]()
    assert not transform.in_keys_inv and not transform.out_keys_inv
    data = reference_rollout(partial(transformed, name))[0]
    inverted = transform.inv(data)
    assert_close(inverted, data)


def test_transform_inverse_maps_the_slot_to_its_neighbour_waypoint() -> None:
    env = office_with_graph()
    observation = env.reset()
    transform = env.transform
    current = int(observation[K.CURRENT_NODE])
    for slot in range(NEIGHBOURS):
        data = observation.clone().set(K.ACTION, torch.tensor(slot))
        waypoint = transform.inv(data)[K.ACTION]
        target = observation[K.NEIGHBORS][current, slot]
        torch.testing.assert_close(waypoint, observation[K.NODE_XY][target])
        assert data[K.ACTION].item() == slot  # inv() works on a copy
    with pytest.raises(RuntimeError, match=ENV_ONLY_ERROR):
        transform.inv(torch.stack([data, data]))
