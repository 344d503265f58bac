"""Gymnasium access to the waypoint environment, registered as ``rasls/Office-v0``."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from tensordict import TensorDict

from rasls.config import WorldConfig, from_mapping
from rasls.env.waypoint_env import RASLSEnv
from rasls.scene.resolve import resolve_scenes

__all__ = ["OfficeGymEnv", "resolve_scenes"]  # resolve_scenes lives in rasls.scene.resolve


def _box(spec) -> spaces.Box:
    dtype = {torch.uint8: np.uint8, torch.float32: np.float32}[spec.dtype]
    low = spec.space.low.numpy() if hasattr(spec.space, "low") else -np.inf
    high = spec.space.high.numpy() if hasattr(spec.space, "high") else np.inf
    return spaces.Box(np.broadcast_to(low, spec.shape).astype(dtype),
                      np.broadcast_to(high, spec.shape).astype(dtype), dtype=dtype)


class OfficeGymEnv(gym.Env):
    """The waypoint environment of :class:`RASLSEnv` through the Gymnasium API.

    ## Action space
    ``Box(2,)`` float32: the waypoint ``(x, y)`` in metres within the map.

    ## Observation space
    ``Dict`` with the keys of :class:`RASLSEnv`: ``belief`` and ``semantic`` (``uint8`` H x W),
    ``pose`` (3,), ``path_xy`` (P, 2), ``travel_m``, ``elapsed_s``, ``episode_travel_m``,
    ``episode_time_s``, ``coverage`` (1,) float32; ``collision``, ``nav_failed`` (0/1),
    ``nav_status`` and ``decision_step`` as ``Discrete``.

    ## Rewards
    The newly known free area of the step in square metres.

    ## Episode end
    ``terminated`` at the success coverage or after consecutive failed navigations; ``truncated``
    at the decision-step budget.

    Args:
        scenes: see :func:`resolve_scenes`; the embedded training set by default.
        config: a nested mapping of :class:`rasls.config.WorldConfig` overrides.
    """

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, scenes: Any = "train", config: dict | WorldConfig | None = None) -> None:
        world = config if isinstance(config, WorldConfig) else from_mapping(WorldConfig, config)
        self.env = RASLSEnv(resolve_scenes(scenes), world)
        obs_spec = self.env.observation_spec
        self._flags = ("collision", "nav_failed", "nav_status", "decision_step")
        keys = [k for k in obs_spec.keys() if k not in self._flags]  # noqa: SIM118 (a spec)
        boxes = {k: _box(obs_spec[k]) for k in keys}
        self.observation_space = spaces.Dict(
            {**boxes, "collision": spaces.Discrete(2), "nav_failed": spaces.Discrete(2),
             "nav_status": spaces.Discrete(int(obs_spec["nav_status"].space.n)),
             "decision_step": spaces.Discrete(self.env.world_config.episode.max_decision_steps + 1)}
        )
        self.action_space = _box(self.env.action_spec)

    def _to_numpy(self, td) -> dict[str, Any]:
        obs: dict[str, Any] = {}
        for key, space in self.observation_space.spaces.items():
            value = td[key].numpy()
            obs[key] = int(value.item()) if key in self._flags else value.astype(space.dtype)
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.env.set_seed(seed)
        td = self.env.reset()
        return self._to_numpy(td), {"scene": self.env.scene.name}

    def step(self, action):
        action = torch.as_tensor(np.asarray(action, dtype=np.float32))
        td = self.env.step(TensorDict({"action": action}, batch_size=[]))
        nxt = td["next"]
        info = {"scene": self.env.scene.name,
                "nav_status": int(nxt["nav_status"].item())}
        return (self._to_numpy(nxt), float(nxt["reward"].item()),
                bool(nxt["terminated"].item()), bool(nxt["truncated"].item()), info)

    def close(self) -> None:
        self.env.close(raise_if_closed=False)
