"""RASLS: reinforcement-learning active SLAM with layout semantics."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:
    from torchrl.envs import TransformedEnv


def make_env(scene: Any = "train", chain: Any = None, **config: Any) -> TransformedEnv:
    """The environment as training uses it: the waypoint environment on ``scene`` with nested
    :class:`rasls.config.WorldConfig` overrides, wrapped in the standard transform chain
    (:mod:`rasls.env.chain`; ``chain`` is a :class:`rasls.env.chain.ChainConfig` or a mapping of
    its fields).

    ``scene`` is an embedded split (``"train"``, ``"val"``), a scene file, a folder of scene files,
    a :class:`rasls.scene.Scene` or a list of these (see :func:`rasls.env.gym.resolve_scenes`).

    Example:
        >>> env = make_env("val", chain={"semantics": False}, lidar={"max_range_m": 5.0})
        >>> env.base_env.world_config.lidar.max_range_m, "node_codes" in env.observation_spec
        (5.0, False)
    """
    from rasls.config import WorldConfig, from_mapping
    from rasls.env.chain import ChainConfig, transformed_env
    from rasls.env.gym import resolve_scenes
    from rasls.env.waypoint_env import RASLSEnv

    chain_config = chain if isinstance(chain, ChainConfig) else from_mapping(ChainConfig, chain)
    env = RASLSEnv(resolve_scenes(scene), from_mapping(WorldConfig, config))
    return transformed_env(env, chain_config)
