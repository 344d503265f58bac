"""The decisions an episode has left, as a node feature: the time-limit part of the state.

An exploration that must finish within a budget of decisions (the paper's comparison allows 32)
is a task with a time limit, and a policy that does not observe how much of the budget is left
cannot tell a state early in the episode from the same map seen at its last decision, where
only a drive to the largest unexplored region can still pay. Appending the time left to the
state makes the task Markov again (Pardo et al., *Time Limits in Reinforcement Learning*, ICML
2018). :class:`DecisionBudgetFeature` writes it as one node-feature column, the same value on
every active node, so the attention layers see it wherever they look; inactive nodes keep 0, as
in every other column.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec

from . import keys as K
from .node_feature import NodeFeatureTransform


class DecisionBudgetFeature(NodeFeatureTransform):
    """``node_budget_feature`` ``float32 [N, 1]``: on each active node, the share of the
    episode's decision budget still left, ``max(budget - decision_step, 0) / budget`` (1 after
    a reset, ``1 / budget`` before the last decision); 0 on inactive nodes.

    Reads ``decision_step`` (``int64 [1]``) and the graph's ``node_mask`` (``bool [N]``, so it
    goes after :class:`~rasls.transforms.GraphAugmentation`); also applies to the root and
    ``"next"`` of a stored transition
    (:class:`~rasls.transforms.node_feature.NodeFeatureTransform`).

    Args:
        budget_steps: the episode's decision budget (the environment's
            ``episode.max_decision_steps``), at least 1.
        in_keys: ``[decision_step, node_mask]``.
        out_key: the feature entry.

    Example:
        >>> from tensordict import TensorDict
        >>> budget = DecisionBudgetFeature(budget_steps=4)
        >>> td = TensorDict({"decision_step": torch.tensor([1]),
        ...                  "node_mask": torch.tensor([True, False, True])}, [])
        >>> budget._call(td)["node_budget_feature"].squeeze(-1).tolist()
        [0.75, 0.0, 0.75]
        >>> td["decision_step"] = torch.tensor([4])   # the budget spent: nothing left
        >>> budget._call(td)["node_budget_feature"].squeeze(-1).tolist()
        [0.0, 0.0, 0.0]
    """

    def __init__(self, budget_steps: int, in_keys: list[NestedKey] | None = None,
                 out_key: NestedKey = K.NODE_BUDGET_FEATURE) -> None:
        owner = type(self).__name__
        if isinstance(budget_steps, bool) or not isinstance(budget_steps, int) \
                or budget_steps < 1:
            raise ValueError(f"{owner}: 'budget_steps' must be an integer >= 1 (decisions), "
                             f"got {budget_steps!r}")
        in_keys = list(in_keys or [K.DECISION_STEP, K.NODE_MASK])
        if len(in_keys) != 2:
            raise ValueError(f"{owner}: in_keys must be [decision_step, node_mask], got "
                             f"{in_keys}")
        super().__init__(in_keys=in_keys, out_keys=[out_key])
        self.budget_steps = budget_steps

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        step_key, mask_key = self.in_keys
        for key in (step_key, mask_key):
            if key not in next_tensordict.keys(True):
                raise KeyError(f"{type(self).__name__}: the tensordict has no {key!r} entry")
        step = next_tensordict.get(step_key).to(torch.float32)
        mask = next_tensordict.get(mask_key)
        left = (self.budget_steps - step).clamp(min=0.0) / self.budget_steps  # [..., 1]
        feature = torch.where(mask, left, torch.zeros((), dtype=torch.float32,
                                                       device=left.device))
        next_tensordict.set(self.out_keys[0], feature.unsqueeze(-1))
        return next_tensordict

    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        mask_key = self.in_keys[1]
        if mask_key not in observation_spec.keys(True):
            raise KeyError(f"{type(self).__name__} needs {mask_key!r} in the observation spec "
                           "(put GraphAugmentation before it)")
        mask_spec = observation_spec[mask_key]
        observation_spec[self.out_keys[0]] = Bounded(
            0.0, 1.0, shape=(*mask_spec.shape, 1), dtype=torch.float32,
            device=mask_spec.device)
        return observation_spec

    def __repr__(self) -> str:
        return f"{type(self).__name__}(budget_steps={self.budget_steps})"
