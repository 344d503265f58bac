"""RASLS observation and reward transforms (TorchRL).

Each transform works on any TorchRL environment that emits a belief map (``"belief"``, ``uint8
[H, W]`` of ``rasls.mapping.UNKNOWN / FREE / OCCUPIED``) and, for the semantic ones, a semantic
layer (``"semantic"``, per-cell class bits). Reward terms write ``("reward_terms", <name>)`` and
add into ``"reward"``; put :class:`~torchrl.envs.RewardSum` last.
"""

from .budget import DecisionBudgetFeature
from .diffmap import DifferentialMapReward, filter_new_area
from .graph import GraphAugmentation
from .layout import DEFAULT_LAYOUT_PRIOR, LayoutMatchReward, layout_match_count
from .penalties import (
    CollisionPenalty,
    FinishBonus,
    FrontierCountReward,
    TimePenalty,
    TravelPenalty,
)
from .reward_term import RewardTermTransform
from .semantic import DEFAULT_PRIMES, SemanticPrimeEncoding, prime_decode, prime_encode
from .viewpoint_graph import GraphObservation, ViewpointGraph

__all__ = [
    "DEFAULT_LAYOUT_PRIOR",
    "DEFAULT_PRIMES",
    "CollisionPenalty",
    "DecisionBudgetFeature",
    "DifferentialMapReward",
    "FinishBonus",
    "FrontierCountReward",
    "GraphAugmentation",
    "GraphObservation",
    "LayoutMatchReward",
    "RewardTermTransform",
    "SemanticPrimeEncoding",
    "TimePenalty",
    "TravelPenalty",
    "ViewpointGraph",
    "filter_new_area",
    "layout_match_count",
    "prime_decode",
    "prime_encode",
]
