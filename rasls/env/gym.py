"""Gymnasium access to the waypoint environment, registered as ``rasls/Office-v0``.

Importing this module registers the id (``rasls.env`` itself does not import Gymnasium)::

    import gymnasium as gym
    import rasls.env.gym  # registers rasls/Office-v0

    env = gym.make("rasls/Office-v0", scenes="val")

or, without the import, ``gym.make("rasls.env.gym:rasls/Office-v0", scenes="val")``.

Why a wrapper of its own rather than TorchRL's ``EnvBase.register_gym`` (TorchRL 0.15 with
Gymnasium 1.4): the environment that ``register_gym`` builds fails
``gymnasium.utils.env_checker.check_env`` at its first check, *"The first element returned by
`env.reset()` is not within the observation space"*, because

- its spec conversion builds a ``Bounded`` spec's ``Box`` without a dtype, so the ``uint8``
  ``belief`` and ``semantic`` maps and the ``int64`` ``decision_step`` get ``float32`` spaces
  while their values stay ``uint8`` / ``int64``;
- a ``Categorical`` spec of shape ``(1,)`` becomes ``Discrete(n)`` while its value stays a
  shape-``(1,)`` array (``collision``, ``nav_failed``, ``nav_status``);
- ``reward``, ``terminated`` and ``truncated`` come back as shape-``(1,)`` arrays (tensors unless
  ``to_numpy=True``), not a float and bools;
- its ``close()`` is Gymnasium's no-op, so the TorchRL environment (a pybullet world) is never
  closed.

``tests/test_env.py::test_torchrl_register_gym_does_not_fit`` checks these, so it fails, and
tells, when a TorchRL release fixes them.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, TensorSpec, Unbounded

from rasls.config import WorldConfig, from_mapping
from rasls.env.waypoint_env import RASLSEnv
from rasls.scene.resolve import resolve_scenes

__all__ = ["GYM_ID", "OfficeGymEnv", "resolve_scenes"]  # resolve_scenes: rasls.scene.resolve

GYM_ID = "rasls/Office-v0"
"""The Gymnasium id of :class:`OfficeGymEnv`, registered when this module is imported."""

Observation = dict[str, "np.ndarray | int"]


def _is_discrete(spec: TensorSpec) -> bool:
    """A one-element integer or boolean spec: a Gymnasium ``Discrete`` (its value an ``int``)."""
    return spec.shape.numel() == 1 and not spec.dtype.is_floating_point


def spec_to_space(key: str, spec: TensorSpec) -> spaces.Space:
    """The Gymnasium space of one entry of :class:`RASLSEnv`'s specs, with the spec's dtype."""
    if _is_discrete(spec):
        if isinstance(spec, Categorical):
            return spaces.Discrete(int(spec.space.n))
        if isinstance(spec, Bounded):
            low, high = int(spec.space.low.item()), int(spec.space.high.item())
            return spaces.Discrete(high - low + 1, start=low)
    elif isinstance(spec, Bounded) or (isinstance(spec, Unbounded)  # integers have no infinity
                                       and spec.dtype.is_floating_point):
        dtype = torch.empty((), dtype=spec.dtype).numpy().dtype
        if isinstance(spec, Bounded):
            low, high = spec.space.low.numpy(), spec.space.high.numpy()
        else:
            low, high = np.full(spec.shape, -np.inf), np.full(spec.shape, np.inf)
        return spaces.Box(np.broadcast_to(low, spec.shape).astype(dtype),
                          np.broadcast_to(high, spec.shape).astype(dtype), dtype=dtype)
    raise TypeError(f"OfficeGymEnv: no Gymnasium space for {key!r}, a {type(spec).__name__} "
                    f"of shape {tuple(spec.shape)} and dtype {spec.dtype}")


class OfficeGymEnv(gym.Env[Observation, np.ndarray]):
    """The waypoint environment :class:`RASLSEnv` through the Gymnasium API.

    Action, observation, rewards, starting state and episode end are :class:`RASLSEnv`'s; here
    a one-element integer or boolean entry (``collision``, ``nav_failed``, ``nav_status``,
    ``decision_step``) is a ``Discrete`` space with an ``int`` value, every other entry a ``Box``
    of the entry's dtype and bounds. ``reset(seed=...)`` seeds as ``RASLSEnv.set_seed`` does;
    ``info`` holds the episode's ``scene`` name (and, after a step, the ``nav_status``).

    Args:
        scenes: see :func:`rasls.scene.resolve.resolve_scenes`; the embedded training set by
            default.
        config: a :class:`rasls.config.WorldConfig` or a nested mapping of its overrides.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, scenes: Any = "train",
                 config: dict[str, Any] | WorldConfig | None = None) -> None:
        world = config if isinstance(config, WorldConfig) else from_mapping(WorldConfig, config)
        self.env = RASLSEnv(resolve_scenes(scenes), world)
        self.observation_space = spaces.Dict(
            {key: spec_to_space(key, spec)
             for key, spec in self.env.observation_spec.items()})
        self.action_space = spec_to_space("action", self.env.action_spec)

    def _observation(self, td: TensorDictBase) -> Observation:
        return {key: int(td[key].item()) if isinstance(space, spaces.Discrete)
                else td[key].numpy()
                for key, space in self.observation_space.spaces.items()}

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self.env.set_seed(seed)
        td = self.env.reset()
        return self._observation(td), {"scene": self.env.scene.name}

    def step(self, action: np.ndarray) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        waypoint = torch.as_tensor(np.asarray(action, dtype=np.float32))
        nxt = self.env.step(TensorDict({"action": waypoint}, batch_size=[]))["next"]
        info = {"scene": self.env.scene.name, "nav_status": int(nxt["nav_status"].item())}
        return (self._observation(nxt), float(nxt["reward"].item()),
                bool(nxt["terminated"].item()), bool(nxt["truncated"].item()), info)

    def close(self) -> None:
        self.env.close(raise_if_closed=False)


if GYM_ID not in gym.registry:
    gym.register(id=GYM_ID, entry_point=OfficeGymEnv)
