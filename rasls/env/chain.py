"""The standard RASLS transform chain on the waypoint environment, configured by one dataclass.

    GraphAugmentation -> SemanticPrimeEncoding [-> DecisionBudgetFeature]
    -> CatTensors(node_features) -> ClearReward
    -> DifferentialMapReward -> LayoutMatchReward -> TravelPenalty [-> TimePenalty]
    -> CollisionPenalty
    [-> FrontierCountReward] [-> FinishBonus] -> ActionMask -> RewardSum

Each transform writes its own keys; ``CatTensors`` assembles the policy's ``node_features`` from
the graph's four columns (five with the path feature), with semantics the semantic column, and
with the budget feature the share of the decision budget left (``[N, 5]`` by default; ``[N, 4]``
without semantics).

An ablation switches a part off or zeroes its weight in :class:`~rasls.config.ChainConfig`
(defined with the world's configuration, importable from here too); no code changes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from importlib import resources
from typing import Any

import yaml
from torchrl.envs import ActionMask, CatTensors, Compose, RewardSum, TransformedEnv

from rasls.config import ChainConfig, WorldConfig
from rasls.configs import group_options
from rasls.env.waypoint_env import RASLSEnv
from rasls.mapping.grid import GridGeometry
from rasls.transforms import (
    CollisionPenalty,
    DecisionBudgetFeature,
    DifferentialMapReward,
    FinishBonus,
    FrontierCountReward,
    GraphAugmentation,
    LayoutMatchReward,
    SemanticPrimeEncoding,
    TimePenalty,
    TravelPenalty,
)
from rasls.transforms import keys as K
from rasls.transforms.penalties import EPISODE_TRAVEL_KEY, STEP_TRAVEL_KEY
from rasls.transforms.reward_term import ClearReward
from rasls.transforms.viewpoint_graph import ViewpointGraph, node_feature_names

TRAVEL_KEYS = {"episode": EPISODE_TRAVEL_KEY, "step": STEP_TRAVEL_KEY}
"""The entry the travel term reads for each ``ChainConfig.travel_reading``."""

SEMANTIC_FEATURES = 1
"""Columns the semantic code adds to ``node_features`` (:class:`SemanticPrimeEncoding`)."""
BUDGET_FEATURES = 1
"""Columns the budget feature adds to ``node_features`` (:class:`DecisionBudgetFeature`)."""


SLOT_DESIGN_KEYS = ("lattice_rows", "lattice_cols", "neighbours", "far_slots", "far_separation_m",
                    "far_order", "path_feature", "path_scale_m", "mask_visited_slots",
                    "budget_feature")
"""The :class:`~rasls.config.ChainConfig` fields that fix what a policy observes of the graph
and what its actions mean: a policy acts only on the design it was trained with."""


FAR_ORDER_WORDS = {"mixed": "most frontier per metre and most frontier in turn",
                   "utility_per_metre": "most frontier per metre first",
                   "utility": "most frontier first",
                   "frontier_first": "the nearest frontier's node first (explore_lite's cost), "
                                     "then most frontier per metre and most frontier in turn"}
""":data:`~rasls.transforms.viewpoint_graph.FAR_ORDERS` in words."""


def chain_designs() -> list[str]:
    """The named decision-slot designs (``configs/chain/``): ``reach_unvisited`` (the default),
    ``reach``, ``reach_path`` and ``paper``."""
    return group_options("chain")


def named_slot_design(name: str) -> dict[str, Any]:
    """The slot design (:func:`slot_design`) of the named chain ``configs/chain/<name>.yaml``.

    Raises:
        ValueError: an unknown name (the message lists the known ones).
    """
    if name not in chain_designs():
        raise ValueError(f"unknown decision-slot design {name!r}; known: "
                         f"{', '.join(chain_designs())}")
    text = resources.files("rasls.configs").joinpath("chain", f"{name}.yaml").read_text()
    return slot_design(yaml.safe_load(text))


def slot_design(chain: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`SLOT_DESIGN_KEYS` of a chain mapping, defaults filled in, the far targets'
    separation and order left out where there are none, the path feature's keys where it is
    off, and ``mask_visited_slots`` and ``budget_feature`` where they are off.

    Example:
        >>> design = slot_design({"far_slots": 0, "semantics": False})
        >>> design["far_slots"], design["mask_visited_slots"], "far_order" in design
        (0, True, False)
        >>> slot_design({"far_slots": 0, "mask_visited_slots": False})
        {'lattice_rows': 30, 'lattice_cols': 30, 'neighbours': 20, 'far_slots': 0}
    """
    defaults = dataclasses.asdict(ChainConfig())
    design = {key: chain.get(key, defaults[key]) for key in SLOT_DESIGN_KEYS}
    if not design["far_slots"]:
        del design["far_separation_m"], design["far_order"]
    if not design["path_feature"]:
        del design["path_feature"], design["path_scale_m"]
    for flag in ("mask_visited_slots", "budget_feature"):
        if not design[flag]:
            del design[flag]
    return design


def describe_slot_design(design: Mapping[str, Any]) -> str:
    """A slot design in words.

    Example:
        >>> print(describe_slot_design(named_slot_design("reach_unvisited")).replace(", ", ",\\n"))
        30 x 30 lattice,
        20 slots: 12 nearest neighbours and 8 far targets 1.5 m apart,
        most frontier per metre and most frontier in turn,
        visited nodes' slots masked
        >>> describe_slot_design(named_slot_design("paper"))
        '30 x 30 lattice, 20 slots: the 20 nearest neighbours'
    """
    lattice = f"{design['lattice_rows']} x {design['lattice_cols']} lattice"
    k, far = design["neighbours"], design["far_slots"]
    extras = (f", graph paths per {design['path_scale_m']} m as a node feature"
              if design.get("path_feature") else "")
    if design.get("mask_visited_slots"):
        extras += ", visited nodes' slots masked"
    if design.get("budget_feature"):
        extras += ", the decision budget left as a node feature"
    if not far:
        return f"{lattice}, {k} slots: the {k} nearest neighbours{extras}"
    order = FAR_ORDER_WORDS[design["far_order"]]
    return (f"{lattice}, {k} slots: {k - far} nearest neighbours and {far} far targets "
            f"{design['far_separation_m']} m apart, {order}{extras}")


def graph_parameters(world: WorldConfig, chain: ChainConfig) -> dict[str, object]:
    """The viewpoint graph's parameters (lattice, ``k``, inflation, sensor range, scales) for
    the robot, navigation and lidar of ``world`` and the graph settings of ``chain``."""
    return {"lattice_shape": (chain.lattice_rows, chain.lattice_cols), "k": chain.neighbours,
            "robot_radius_m": world.robot.radius_m,
            "inflation_margin_m": world.navigation.inflation_margin_m,
            "unknown_gap_cells": world.navigation.unknown_gap_cells,
            "sensor_range_m": world.lidar.max_range_m, "utility_scale": chain.utility_scale,
            "visited_radius_m": chain.visited_radius_m, "far_slots": chain.far_slots,
            "far_separation_m": chain.far_separation_m, "far_order": chain.far_order,
            "path_feature": chain.path_feature, "path_scale_m": chain.path_scale_m,
            "mask_visited_slots": chain.mask_visited_slots}


def viewpoint_graph(world: WorldConfig, chain: ChainConfig,
                    grid: GridGeometry | None = None) -> ViewpointGraph:
    """The chain's viewpoint graph on ``grid``, by default a belief map of ``world``'s size and
    resolution at the origin: what the replay buffer needs to rebuild neighbour lists, which
    depend on the lattice, ``k`` and the map's size only, not on where the map lies."""
    if grid is None:
        size_x_m, size_y_m = world.mapping.map_size_m
        grid = GridGeometry.from_bounds(((0.0, 0.0), (size_x_m, size_y_m)),
                                        world.mapping.resolution_m)
    return ViewpointGraph(grid, **graph_parameters(world, chain))


def node_feature_count(chain: ChainConfig) -> int:
    """The width of the ``node_features`` the chain gives the policy: the graph's columns
    (:func:`~rasls.transforms.viewpoint_graph.node_feature_names`: four, five with
    ``path_feature``), with semantics the semantic code's, and with ``budget_feature`` the
    budget's.

    Example:
        >>> node_feature_count(ChainConfig()), node_feature_count(ChainConfig(semantics=False))
        (5, 4)
        >>> node_feature_count(ChainConfig(path_feature=True, budget_feature=True))
        7
    """
    return (len(node_feature_names(chain.path_feature))
            + (SEMANTIC_FEATURES if chain.semantics else 0)
            + (BUDGET_FEATURES if chain.budget_feature else 0))


def standard_transforms(env: RASLSEnv, chain: ChainConfig) -> Compose:
    """The transform chain of :mod:`rasls.env.chain` for ``env`` (its grid and robot)."""
    grid = env.grid
    parts = [GraphAugmentation(grid, **graph_parameters(env.world_config, chain))]
    features = [K.NODE_GRAPH_FEATURES]
    if chain.semantics:
        cell_m = min(grid.size_m[0] / chain.lattice_cols, grid.size_m[1] / chain.lattice_rows)
        parts.append(SemanticPrimeEncoding((grid.origin_x_m, grid.origin_y_m), grid.resolution_m,
                                           cell_m, normalization=chain.semantic_normalization))
        features.append(K.NODE_SEMANTIC_FEATURE)
    if chain.budget_feature:
        parts.append(DecisionBudgetFeature(env.world_config.episode.max_decision_steps))
        features.append(K.NODE_BUDGET_FEATURE)
    parts.append(CatTensors(in_keys=features, out_key=K.NODE_FEATURES, del_keys=False,
                            sort=False))
    parts.append(ClearReward())
    if chain.map_reward_scale > 0:
        parts.append(DifferentialMapReward(grid.resolution_m, chain.map_reward_threshold,
                                           chain.map_reward_open_kernel, chain.map_reward_scale))
    if chain.semantics:
        parts.append(LayoutMatchReward(chain.layout_alpha, chain.layout_depth))
    parts.append(TravelPenalty(chain.travel_scale, TRAVEL_KEYS[chain.travel_reading]))
    if chain.time_scale > 0:
        parts.append(TimePenalty(chain.time_scale))
    parts.append(CollisionPenalty(chain.collision_penalty))
    if chain.frontier_reward_scale > 0:
        parts.append(FrontierCountReward(chain.frontier_reward_scale))
    if chain.finish_bonus > 0:
        parts.append(FinishBonus(chain.finish_bonus,
                                 env.world_config.episode.success_coverage))
    parts += [ActionMask(), RewardSum()]
    return Compose(*parts)


def transformed_env(env: RASLSEnv, chain: ChainConfig | None = None) -> TransformedEnv:
    """``env`` wrapped in the standard chain."""
    return TransformedEnv(env, standard_transforms(env, chain or ChainConfig()))
