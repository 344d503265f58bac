"""RASLS: reinforcement-learning active SLAM with layout semantics."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:
    from torchrl.envs import TransformedEnv


def make_env(scene: Any = "train", chain: Any = None, procedural: Any = None,
             seed: int | None = None, **config: Any) -> TransformedEnv:
    """The environment as training uses it: the waypoint environment on ``scene`` with nested
    :class:`rasls.config.WorldConfig` overrides, wrapped in the standard transform chain
    (:mod:`rasls.env.chain`; ``chain`` is a :class:`rasls.env.chain.ChainConfig` or a mapping of
    its fields).

    ``scene`` is an embedded split (``"train"``, ``"val"``), ``"test"`` (the generated test
    offices), ``"maps"`` (the shipped corridor maps), ``"procedural"`` (a new generated office
    every episode, drawn as ``procedural``, a :class:`rasls.scene.procedural.ProceduralConfig` or
    a mapping of its fields, says), a scene file, a folder of scene files, a
    :class:`rasls.scene.Scene` or a list of these (see :func:`rasls.scene.resolve.resolve_scenes`).

    ``seed`` seeds the environment as ``env.set_seed(seed)`` does (the transforms draw no random
    numbers): two environments made with the same seed run the same episodes under the same
    actions, and for ``"procedural"`` draw the same offices. ``None`` leaves it unseeded.

    Example:
        >>> env = make_env("val", chain={"semantics": False}, lidar={"max_range_m": 5.0})
        >>> env.base_env.world_config.lidar.max_range_m, "node_codes" in env.observation_spec
        (5.0, False)
    """
    from rasls.config import WorldConfig, from_mapping
    from rasls.env.chain import ChainConfig, transformed_env
    from rasls.env.waypoint_env import RASLSEnv
    from rasls.scene.procedural import ProceduralScenes
    from rasls.scene.resolve import resolve_scenes

    chain_config = chain if isinstance(chain, ChainConfig) else from_mapping(ChainConfig, chain)
    world = from_mapping(WorldConfig, config)
    scenes = resolve_scenes(scene, procedural=procedural)
    if isinstance(scenes, ProceduralScenes):  # offices sized for the map, passable for the robot
        scenes.config.check_map(world.mapping.map_size_m, "procedural")
        scenes = ProceduralScenes(scenes.config, robot_radius_m=world.robot.radius_m)
    env = RASLSEnv(scenes, world, seed=seed)
    return transformed_env(env, chain_config)
