"""Travel and collision penalties of the paper, and an ARiADNE-style frontier reward.

- :class:`TravelPenalty` — ``r_a = -B(p_1, ..., p_i)``: minus the distance travelled *since the
  episode began* (not during the step), so the penalty grows with every step, as the paper says
  ("with the growth of iteration steps, the penalty term will become larger"); given the
  per-step distance (:data:`STEP_TRAVEL_KEY`), as the standard chain reads it by default
  (``ChainConfig.travel_reading``), it charges each step's own drive instead.
- :class:`TimePenalty` — ``-scale`` per simulated second of the step's drive: a price on the
  exploration time that the evaluation reports, which the paper's reward leaves out (off in the
  standard chain unless ``ChainConfig.time_scale > 0``).
- :class:`CollisionPenalty` — ``r_c``: a fixed penalty (``-20`` in the paper) on a step whose
  navigation failed (collision or unreachable goal).
- :class:`FrontierCountReward` — the frontier-count reward of ARiADNE-like explorers, for
  baselines and ablations: the number of frontier cells of the belief at ``t`` that are no longer
  frontier cells at ``t+1``, scaled.
- :class:`FinishBonus` — a fixed reward on the step that completes the exploration (coverage
  reaches the success criterion), as ARiADNE pays one when its exploration is done: what makes
  the last, expensive views worth their travel (off in the standard chain unless
  ``ChainConfig.finish_bonus > 0``).

Each writes its term under ``("reward_terms", <name>)`` and adds it into ``"reward"``
(see :class:`~.reward_term.RewardTermTransform`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey

from rasls.mapping.frontiers import frontier_mask

from .keys import BELIEF, REWARD
from .reward_term import RewardTermTransform

FINISH_TERM = "finish"
TRAVEL_TERM = "travel"
TIME_TERM = "time"
COLLISION_TERM = "collision"
FRONTIER_TERM = "frontier"
EPISODE_TRAVEL_KEY = "episode_travel_m"
"""The environment's ``float32 [1]`` distance driven since the episode began, metres."""
STEP_TRAVEL_KEY = "travel_m"
"""The environment's ``float32 [1]`` distance driven during this step, metres."""
STEP_TIME_KEY = "elapsed_s"
"""The environment's ``float32 [1]`` simulated time of this step, seconds."""
COVERAGE_KEY = "coverage"
"""The environment's ``float32 [1]`` share of the explorable area known free."""
NAV_FAILED_KEY = "nav_failed"
"""The environment's ``bool [1]``: this step's navigation did not reach its waypoint."""
PAPER_COLLISION_PENALTY = -20.0
"""``r_c`` of the paper."""


def _finite(name: str, owner: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{owner}: {name!r} must be finite, got {value}")
    return value


class ScaledReadingPenalty(RewardTermTransform):
    """``-scale * (one reading at t+1)``, the body the travel and time penalties share.

    A subclass names its term (:attr:`term`) and the entry it reads by default
    (:attr:`default_key`); ``in_key`` overrides the latter.
    """

    term: ClassVar[str]
    default_key: ClassVar[NestedKey]

    def __init__(self, scale: float = 1.0, in_key: NestedKey | None = None, *,
                 reward_key: NestedKey = REWARD) -> None:
        self.scale = _finite("scale", type(self).__name__, scale)
        super().__init__(self.term, in_keys=[self.default_key if in_key is None else in_key],
                         reward_key=reward_key)

    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        reading = self._read(next_tensordict, self.in_keys[0], "t+1")
        return -self.scale * reading.to(torch.float32)


class TravelPenalty(ScaledReadingPenalty):
    """``r_a = -scale * (distance travelled since the episode began)``.

    Reads the cumulative travel at ``t+1`` (``"episode_travel_m"`` by default, metres), writes
    ``("reward_terms", "travel")`` and adds it into ``"reward"``. The paper's
    ``r_a = -B(p_1, ..., p_i)`` is the length of the whole path so far, so the penalty of a step
    grows as the episode goes on; pass a per-step distance key (``"travel_m"``) for the
    step-length reading instead (:data:`STEP_TRAVEL_KEY`; ``ChainConfig.travel_reading``).

    Args:
        scale: penalty per metre (default 1.0; must be finite).
        in_key: the travelled-distance entry read at ``t+1`` (default ``"episode_travel_m"``).
        reward_key: the reward entry the term is added into.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> t1 = TensorDict({"episode_travel_m": torch.tensor([2.5]),
        ...                  "reward": torch.tensor([1.0])}, [])
        >>> out = TravelPenalty(scale=0.1)._step(TensorDict({}, []), t1)
        >>> round(out["reward_terms", "travel"].item(), 6), round(out["reward"].item(), 6)
        (-0.25, 0.75)
    """

    term = TRAVEL_TERM
    default_key = EPISODE_TRAVEL_KEY


class TimePenalty(ScaledReadingPenalty):
    """``r_t = -scale * (simulated seconds of this step)``.

    Reads the step's duration at ``t+1`` (``"elapsed_s"`` by default: the drive to the waypoint,
    turns included), writes ``("reward_terms", "time")`` and adds it into ``"reward"``. With the
    map reward in square metres, ``scale`` is the area one second of driving must reveal to pay
    for itself.

    Args:
        scale: penalty per second (default 1.0; must be finite).
        in_key: the step-duration entry read at ``t+1`` (default ``"elapsed_s"``).
        reward_key: the reward entry the term is added into.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> t1 = TensorDict({"elapsed_s": torch.tensor([12.0]), "reward": torch.tensor([5.0])}, [])
        >>> out = TimePenalty(scale=0.25)._step(TensorDict({}, []), t1)
        >>> out["reward_terms", "time"].item(), out["reward"].item()
        (-3.0, 2.0)
    """

    term = TIME_TERM
    default_key = STEP_TIME_KEY


class CollisionPenalty(RewardTermTransform):
    """``r_c = penalty`` on a step whose navigation failed, else 0.

    Reads a ``bool [1]`` flag at ``t+1`` (``"nav_failed"`` by default: collision or unreachable
    goal; ``"collision"`` for collisions only), writes ``("reward_terms", "collision")`` and adds
    it into ``"reward"``.

    Args:
        penalty: the value on a failed step (default ``-20.0``, the paper's; must be finite).
        in_key: the failure flag read at ``t+1``.
        reward_key: the reward entry the term is added into.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> t1 = TensorDict({"nav_failed": torch.tensor([True]), "reward": torch.tensor([1.0])}, [])
        >>> out = CollisionPenalty()._step(TensorDict({}, []), t1)
        >>> out["reward_terms", "collision"].item(), out["reward"].item()
        (-20.0, -19.0)
    """

    def __init__(self, penalty: float = PAPER_COLLISION_PENALTY,
                 in_key: NestedKey = NAV_FAILED_KEY, *, reward_key: NestedKey = REWARD) -> None:
        self.penalty = _finite("penalty", type(self).__name__, penalty)
        super().__init__(COLLISION_TERM, in_keys=[in_key], reward_key=reward_key)

    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        failed = self._read(next_tensordict, self.in_keys[0], "t+1").to(torch.bool)
        return failed.to(torch.float32) * self.penalty


def removed_frontier_count(before: np.ndarray, after: np.ndarray) -> int:
    """Number of frontier cells of ``before`` that are not frontier cells of ``after``.

    A frontier cell is a FREE cell with an UNKNOWN 4-neighbour
    (:func:`rasls.mapping.frontiers.frontier_mask`).

    Example:
        >>> import numpy as np
        >>> before = np.array([[1, 1, 0, 0]], dtype=np.uint8)   # one frontier cell, (0, 1)
        >>> after = np.array([[1, 1, 1, 0]], dtype=np.uint8)    # it moved to (0, 2)
        >>> removed_frontier_count(before, after)
        1
    """
    before, after = np.asarray(before), np.asarray(after)
    if before.shape != after.shape or before.ndim != 2:
        raise ValueError("removed_frontier_count: 'before' and 'after' must be 2-D maps of the "
                         f"same shape, got {before.shape} and {after.shape}")
    return int(np.count_nonzero(frontier_mask(before) & ~frontier_mask(after)))


class FrontierCountReward(RewardTermTransform):
    """``scale * (frontier cells of the belief at t that are gone at t+1)``, ARiADNE-style.

    Reads the belief (``uint8 [*batch, H, W]``) at ``t`` and ``t+1``, writes
    ``("reward_terms", "frontier")`` and adds it into ``"reward"``. A frontier cell is a FREE cell
    with an UNKNOWN 4-neighbour. A reward for the paper's comparison baselines and ablations; the
    paper itself replaces it by the filtered new area (:class:`~.diffmap.DifferentialMapReward`).

    Args:
        scale: reward per removed frontier cell (default 1.0; must be finite).
        in_key: the belief entry.
        reward_key: the reward entry the term is added into.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> t = TensorDict({"belief": torch.tensor([[1, 1, 0, 0]], dtype=torch.uint8)}, [])
        >>> t1 = TensorDict({"belief": torch.tensor([[1, 1, 1, 1]], dtype=torch.uint8),
        ...                  "reward": torch.tensor([0.0])}, [])
        >>> FrontierCountReward(scale=0.5)._step(t, t1)["reward_terms", "frontier"].item()
        0.5
    """

    def __init__(self, scale: float = 1.0, in_key: NestedKey = BELIEF, *,
                 reward_key: NestedKey = REWARD) -> None:
        self.scale = _finite("scale", type(self).__name__, scale)
        super().__init__(FRONTIER_TERM, in_keys=[in_key], reward_key=reward_key)

    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        b0, b1, batch = self._map_pair(tensordict, next_tensordict)
        counts = [removed_frontier_count(x, y) for x, y in zip(b0, b1, strict=True)]
        return torch.tensor(counts, dtype=torch.float32).reshape(*batch, 1) * self.scale


class FinishBonus(RewardTermTransform):
    """``bonus`` on the step whose coverage at ``t+1`` reaches ``success_coverage``, else 0.

    Reads the coverage at ``t+1`` (``"coverage"`` by default: the share of the explorable area
    known free), writes ``("reward_terms", "finish")`` and adds it into ``"reward"``. The
    waypoint environment ends the episode on that step, so the bonus is paid once, and only to
    an exploration that succeeds. ARiADNE adds ``+20`` when its exploration is done, against
    ``1/50`` per frontier cell: without such a term, a reward made of new area and a price per
    metre stops paying once what is left to see is worth less than the drive to it.

    Args:
        bonus: the reward on the finishing step (must be finite).
        success_coverage: the coverage that completes the exploration, in ``(0, 1]`` (the
            episode's ``success_coverage``).
        in_key: the coverage entry read at ``t+1``.
        reward_key: the reward entry the term is added into.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> finish = FinishBonus(bonus=10.0, success_coverage=0.95)
        >>> t1 = TensorDict({"coverage": torch.tensor([0.96]), "reward": torch.tensor([1.0])}, [])
        >>> out = finish._step(TensorDict({}, []), t1)
        >>> out["reward_terms", "finish"].item(), out["reward"].item()
        (10.0, 11.0)
        >>> t1 = TensorDict({"coverage": torch.tensor([0.94]), "reward": torch.tensor([1.0])}, [])
        >>> finish._step(TensorDict({}, []), t1)["reward"].item()
        1.0
    """

    def __init__(self, bonus: float, success_coverage: float, in_key: NestedKey = COVERAGE_KEY,
                 *, reward_key: NestedKey = REWARD) -> None:
        owner = type(self).__name__
        self.bonus = _finite("bonus", owner, bonus)
        self.success_coverage = _finite("success_coverage", owner, success_coverage)
        if not 0.0 < self.success_coverage <= 1.0:
            raise ValueError(f"{owner}: 'success_coverage' must be in (0, 1], got "
                             f"{self.success_coverage}")
        super().__init__(FINISH_TERM, in_keys=[in_key], reward_key=reward_key)

    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        coverage = self._read(next_tensordict, self.in_keys[0], "t+1").to(torch.float32)
        return (coverage >= self.success_coverage).to(torch.float32) * self.bonus
