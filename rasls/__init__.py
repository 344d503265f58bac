"""RASLS: reinforcement-learning active SLAM with layout semantics."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:
    from rasls.env.waypoint_env import RASLSEnv


def make_env(scene: Any = "train", **config: Any) -> RASLSEnv:
    """The waypoint environment on ``scene`` with nested :class:`rasls.config.WorldConfig`
    overrides.

    ``scene`` is an embedded split (``"train"``, ``"val"``), a scene file, a folder of scene files,
    a :class:`rasls.scene.Scene` or a list of these (see :func:`rasls.env.gym.resolve_scenes`).

    Example:
        >>> env = make_env("val", lidar={"max_range_m": 5.0}, episode={"max_decision_steps": 32})
        >>> env.world_config.lidar.max_range_m
        5.0
    """
    from rasls.config import WorldConfig, from_mapping
    from rasls.env.gym import resolve_scenes
    from rasls.env.waypoint_env import RASLSEnv

    return RASLSEnv(resolve_scenes(scene), from_mapping(WorldConfig, config))
