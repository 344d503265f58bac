"""Shared fixtures: small hand-built scenes whose geometry the tests can compute by hand, and the
scripted environments the transform tests run in."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
import torch
from hypothesis import settings
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from rasls.config import DetectorConfig, LidarConfig, world_profile
from rasls.mapping.cells import FREE, OCCUPIED
from rasls.scene.model import RobotStart, Scene, SceneObject, Wall

# The property tests draw the same examples on every run (``derandomize``), so that the suite's
# verdict on a commit does not depend on the luck of the draw; set HYPOTHESIS_PROFILE=explore to
# search new examples (a failure found that way goes into the test as an ``@example``).
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))


def composed(overrides: list[str]) -> dict:
    """The training config Hydra composes from ``configs/`` with ``overrides``, as a plain dict
    (Hydra's own section dropped)."""
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from rasls.training.config import register_schema

    register_schema()
    with initialize_config_module("rasls.configs", version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    config = OmegaConf.to_container(cfg, resolve=True)
    config.pop("hydra", None)
    return config


def box_room(width_m: float, depth_m: float, objects=(), start=(1.0, 1.0, 0.0),
             name: str = "box_room") -> Scene:
    """A closed rectangular room ``[0, width] x [0, depth]`` with walls centred on its edges."""
    corners = [(0.0, 0.0), (width_m, 0.0), (width_m, depth_m), (0.0, depth_m)]
    walls = tuple(Wall(corners[i], corners[(i + 1) % 4]) for i in range(4))
    return Scene(name, ((0.0, 0.0), (width_m, depth_m)), walls, tuple(objects), RobotStart(*start))


def clean_lidar(**overrides) -> LidarConfig:
    """A lidar of the ``clean`` sensing profile (exact ranges, no dropouts), with ``overrides``."""
    return LidarConfig(**{**world_profile("clean")["lidar"], **overrides})


def clean_detector(**overrides) -> DetectorConfig:
    """A detector of the ``clean`` sensing profile (no misses, no jitter), with ``overrides``."""
    return DetectorConfig(**{**world_profile("clean")["detector"], **overrides})


RAY_CPUS = 2
"""CPUs of the one local Ray instance that every test starting Ray shares: room for two
collectors or evaluation workers."""


RAY_FIXTURES = ("ray_instance", "ray_head")
"""Fixtures that start Ray (in this process or as a head beside it)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the tests that start Ray after every other test: once this process has started Ray,
    its gRPC threads make children forked afterwards abort (``ParallelEnv`` and the collectors
    fork), so no fork may follow the first Ray test."""
    items.sort(key=lambda item: any(name in item.fixturenames for name in RAY_FIXTURES))


@pytest.fixture(scope="session")
def ray_instance():
    """One local Ray instance of :data:`RAY_CPUS` CPUs for every test that needs Ray (skipped
    without the ``ray`` extra), shut down at the end of the session."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=RAY_CPUS, include_dashboard=False, logging_level="error")
    yield
    ray.shutdown()


@pytest.fixture
def empty_room() -> Scene:
    return box_room(4.0, 3.0, start=(1.5, 1.2, 0.3))


@pytest.fixture
def sofa_room() -> Scene:
    """A sofa 2 m in front of the robot, its front (local +y) facing the robot (yaw = pi/2)."""
    sofa = SceneObject("sofa", (3.5, 2.0), (2.0, 0.9, 0.85), yaw=math.pi / 2)
    return box_room(5.0, 4.0, objects=(sofa,), start=(1.0, 2.0, 0.0))


class StubEnv(EnvBase):
    """Base of the scripted environments the transform tests run in: the subclass declares its
    observation spec and produces its tensordicts; the action is a dummy ``float32 [1]`` the
    scripts ignore, the reward ``float32 [1]``; ``full_done`` declares ``truncated`` too."""

    def __init__(self, observation_spec: Composite, full_done: bool = False) -> None:
        super().__init__(batch_size=torch.Size([]))
        self.observation_spec = observation_spec
        self.action_spec = Bounded(0.0, 1.0, shape=(1,), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32)
        if full_done:
            self.done_spec = Composite(
                **{key: Categorical(2, shape=(1,), dtype=torch.bool)
                   for key in ("done", "terminated", "truncated")})

    def _set_seed(self, seed: int | None) -> None:
        return None


class GrowingMapEnv(StubEnv):
    """A tiny fake occupancy-grid environment: each step, four more rows of the map become
    known (free, with an occupied cell at the end of each row), and the robot drives 1 m."""

    ROWS_PER_STEP = 4

    def __init__(self, shape: tuple[int, int] = (16, 12), steps: int = 3) -> None:
        super().__init__(Composite(
            belief=Bounded(0, OCCUPIED, shape=shape, dtype=torch.uint8),
            episode_travel_m=Unbounded(shape=(1,), dtype=torch.float32),
            nav_failed=Categorical(2, shape=(1,), dtype=torch.bool),
        ), full_done=True)
        self.map_shape, self.steps = shape, steps

    def _belief(self) -> torch.Tensor:
        belief = torch.zeros(self.map_shape, dtype=torch.uint8)
        rows = self._t * self.ROWS_PER_STEP
        belief[:rows] = FREE
        belief[:rows, -1] = OCCUPIED
        return belief

    def _obs(self) -> dict[str, torch.Tensor]:
        return {"belief": self._belief(),
                "episode_travel_m": torch.tensor([float(self._t)]),
                "nav_failed": torch.tensor([self._t % 2 == 1])}

    def _reset(self, tensordict=None, **kwargs) -> TensorDict:
        self._t = 0
        flags = {k: torch.tensor([False]) for k in ("done", "terminated", "truncated")}
        return TensorDict({**self._obs(), **flags}, batch_size=[])

    def _step(self, tensordict: TensorDict) -> TensorDict:
        self._t += 1
        over = self._t >= self.steps
        return TensorDict({**self._obs(), "reward": torch.tensor([10.0]),
                           "done": torch.tensor([over]), "terminated": torch.tensor([over]),
                           "truncated": torch.tensor([False])}, batch_size=[])


def tiny_policy(folder: Path, name: str, semantics: bool, far_slots: int = 8,
                far_order: str | None = "mixed", world: dict | None = None,
                path_feature: bool | None = None, budget_feature: bool = False,
                mask_visited_slots: bool | None = True) -> Path:
    """An untrained ``<name>.pt`` policy file in ``folder`` on the standard chain (the default
    decision slots, ``reach_unvisited``; the paper's are ``far_slots=0,
    mask_visited_slots=False``); ``far_order=None`` leaves the order out, as files written
    before it was a setting do, and so do ``path_feature=None`` the path feature and
    ``mask_visited_slots=None`` the visited-slot mask; ``budget_feature`` adds the
    decisions-left column; ``world`` is the training world it records, by default pose-graph
    SLAM only)."""
    from rasls.models import make_actor, model_config, save_policy

    features = (5 if semantics else 4) + bool(path_feature) + budget_feature
    folder.mkdir(parents=True, exist_ok=True)
    chain = {"semantics": semantics, "far_slots": far_slots}
    if far_order is not None:
        chain["far_order"] = far_order
    if path_feature is not None:
        chain["path_feature"] = path_feature
    if budget_feature:
        chain["budget_feature"] = True
    if mask_visited_slots is not None:
        chain["mask_visited_slots"] = mask_visited_slots
    return save_policy(folder / f"{name}.pt", make_actor(model_config("cpu"), features, 20),
                       model_config("cpu"), features, 20,
                       chain,
                       world if world is not None else {"slam": {"backend": "pose_graph"}})
