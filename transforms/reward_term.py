"""The machinery every RASLS reward term shares: write the term, add it into the reward.

Each reward term of the paper (``r_p``, ``r_a``, ``r_o``, ``r_c``) is one TorchRL transform that
writes its value under ``("reward_terms", <name>)`` (for logs and ablations) and adds it into
``"reward"``. :class:`RewardTermTransform` does the writing, the adding, the observation spec
entries and the zeros on reset; a subclass computes its value in :meth:`RewardTermTransform._term`.

The term entries live in the *observation* spec, not the reward spec, so that the environment's
``reward_keys`` stay ``["reward"]`` (losses and :class:`~torchrl.envs.RewardSum` see one reward).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase, unravel_key
from tensordict.utils import NestedKey
from torchrl.data import Composite, TensorSpec, Unbounded
from torchrl.envs import Transform

from .keys import REWARD, REWARD_TERMS

TERM_DTYPE = torch.float32
"""dtype of every reward-term entry."""
TERM_SHAPE = (1,)
"""Trailing shape of every reward-term entry (after the batch dimensions)."""


def reward_term_key(name: str) -> tuple[str, str]:
    """The nested key ``("reward_terms", name)`` of a reward term.

    Example:
        >>> reward_term_key("map")
        ('reward_terms', 'map')
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"reward_term_key: 'name' must be a non-empty string, got {name!r}")
    return (REWARD_TERMS, name)


def add_scalar_spec(observation_spec: Composite, key: NestedKey) -> Composite:
    """Register a ``float32 [*batch, 1]`` unbounded entry under ``key`` in ``observation_spec``,
    creating the nested :class:`~torchrl.data.Composite` levels it needs; returns the spec.

    Example:
        >>> from torchrl.data import Composite
        >>> spec = add_scalar_spec(Composite(shape=()), ("reward_terms", "map"))
        >>> spec["reward_terms", "map"].shape
        torch.Size([1])
    """
    key = unravel_key(key)
    path = (key,) if isinstance(key, str) else key
    node = observation_spec
    for part in path[:-1]:
        if part not in node:
            node[part] = Composite(shape=node.shape, device=node.device)
        node = node[part]
    node[path[-1]] = Unbounded(shape=(*observation_spec.shape, *TERM_SHAPE), dtype=TERM_DTYPE,
                               device=observation_spec.device)
    return observation_spec


class RewardTermTransform(Transform):
    """Base class of a transform that computes one reward term, writes it under
    ``("reward_terms", term)`` and adds it into ``reward_key``.

    A subclass implements :meth:`_term`, which reads the tensordict at ``t`` and ``t+1`` and
    returns the term's value, ``float32 [*batch, 1]``. The base class handles the rest:

    - :meth:`_step` writes the term (and adds it into the reward; when no reward is present yet,
      the reward becomes the term);
    - :meth:`_reset` writes zeros for the term and for every ``extra_keys`` entry;
    - :meth:`transform_observation_spec` declares them as ``float32 [*batch, 1]`` entries;
    - :meth:`forward` computes the term on a stored transition (root = ``t``, ``"next"`` =
      ``t+1``), e.g. for a replay buffer whose rewards do not include this term yet.

    Args:
        term: the term's name; its entry is ``("reward_terms", term)``.
        in_keys: the entries the term reads (declared for TorchRL's bookkeeping).
        reward_key: the reward entry the term is added into (default ``"reward"``).
        extra_keys: further ``float32 [*batch, 1]`` logging entries the subclass writes in
            :meth:`_term`; declared in the spec and zeroed on reset like the term.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> class Constant(RewardTermTransform):
        ...     def __init__(self):
        ...         super().__init__("constant", in_keys=[])
        ...     def _term(self, tensordict, next_tensordict):
        ...         return torch.ones(*next_tensordict.batch_size, 1)
        >>> t, t1 = TensorDict({}, []), TensorDict({"reward": torch.tensor([2.0])}, [])
        >>> out = Constant()._step(t, t1)
        >>> out["reward_terms", "constant"].item(), out["reward"].item()
        (1.0, 3.0)
    """

    def __init__(self, term: str, in_keys: Sequence[NestedKey], *,
                 reward_key: NestedKey = REWARD,
                 extra_keys: Sequence[NestedKey] = ()) -> None:
        self.term_key: tuple[str, str] = reward_term_key(term)
        self.reward_key: NestedKey = unravel_key(reward_key)
        self.extra_keys: tuple[NestedKey, ...] = tuple(unravel_key(k) for k in extra_keys)
        super().__init__(in_keys=list(in_keys),
                         out_keys=[self.term_key, self.reward_key, *self.extra_keys])

    # ------------------------------------------------------------------ to implement
    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        """The term's value, ``float32 [*batch, 1]``, from the data at ``t`` and ``t+1``."""
        raise NotImplementedError(f"{type(self).__name__} must implement _term")

    # ------------------------------------------------------------------ TorchRL hooks
    def _write_term(self, next_tensordict: TensorDictBase, value: torch.Tensor) -> TensorDictBase:
        shape = (*next_tensordict.batch_size, *TERM_SHAPE)
        value = value.to(dtype=TERM_DTYPE).reshape(shape)
        if next_tensordict.device is not None:
            value = value.to(next_tensordict.device)
        next_tensordict.set(self.term_key, value)
        reward = next_tensordict.get(self.reward_key, default=None)
        next_tensordict.set(self.reward_key,
                            value.clone() if reward is None else reward + value.to(reward.dtype))
        return next_tensordict

    def _step(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._write_term(next_tensordict, self._term(tensordict, next_tensordict))

    def _reset(self, tensordict: TensorDictBase,
               tensordict_reset: TensorDictBase) -> TensorDictBase:
        zeros = torch.zeros(*tensordict_reset.batch_size, *TERM_SHAPE, dtype=TERM_DTYPE,
                            device=tensordict_reset.device)
        for key in (self.term_key, *self.extra_keys):
            tensordict_reset.set(key, zeros.clone())
        return tensordict_reset

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict = tensordict.get("next")
        if self.term_key in next_tensordict.keys(include_nested=True):
            raise RuntimeError(
                f"{type(self).__name__}: the transition already holds {self.term_key!r}; its "
                "reward includes the term (collected through the chain), adding it again would "
                "count it twice")
        tensordict.set("next", self._step(tensordict, next_tensordict))
        return tensordict

    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        for key in (self.term_key, *self.extra_keys):
            add_scalar_spec(observation_spec, key)
        return observation_spec

    def _map_pair(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase
                  ) -> tuple[np.ndarray, np.ndarray, torch.Size]:
        """The map ``in_keys[0]`` at t and t+1 as numpy ``[B, H, W]`` stacks, and the batch."""
        before = self._read(tensordict, self.in_keys[0], "t")
        after = self._read(next_tensordict, self.in_keys[0], "t+1")
        if before.shape != after.shape or before.ndim < 2:
            raise ValueError(f"{type(self).__name__}: {self.in_keys[0]!r} must be [*batch, H, W] "
                             f"maps of one shape, got {tuple(before.shape)} at t and "
                             f"{tuple(after.shape)} at t+1")
        b0 = before.detach().cpu().numpy().reshape(-1, *before.shape[-2:])
        b1 = after.detach().cpu().numpy().reshape(-1, *after.shape[-2:])
        return b0, b1, before.shape[:-2]

    def _read(self, tensordict: TensorDictBase, key: NestedKey, when: str) -> torch.Tensor:
        """``tensordict[key]``, or a ``KeyError`` naming the transform, the key and the time."""
        value = tensordict.get(key, default=None)
        if value is None:
            raise KeyError(f"{type(self).__name__}: {key!r} not found in the tensordict at "
                           f"{when} (keys: {sorted(map(str, tensordict.keys(True, True)))})")
        return value


class ClearReward(Transform):
    """Sets the environment's own reward to zero, so that the reward becomes the sum of the
    reward-term transforms that follow (the waypoint environment's raw map gain would otherwise be
    counted twice).

    On a stored transition (:meth:`forward`, e.g. a replay buffer's sample) it zeroes the reward
    at ``t+1``, ``("next", reward_key)``, so that the reward-term transforms after it recompute
    the reward from their terms alone, as in the environment.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> out = ClearReward()._step(TensorDict({}, []), TensorDict({"reward": torch.ones(1)}, []))
        >>> out["reward"].tolist()
        [0.0]
        >>> stored = TensorDict({"next": {"reward": torch.ones(1)}}, [])
        >>> ClearReward()(stored)["next", "reward"].tolist()
        [0.0]
    """

    def __init__(self, reward_key: NestedKey = REWARD) -> None:
        self.reward_key = unravel_key(reward_key)
        super().__init__(in_keys=[self.reward_key], out_keys=[self.reward_key])

    def _step(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> TensorDictBase:
        reward = next_tensordict.get(self.reward_key, default=None)
        if reward is not None:
            next_tensordict.set(self.reward_key, torch.zeros_like(reward))
        return next_tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict = tensordict.get("next", None)
        if next_tensordict is None:
            raise KeyError(f"{type(self).__name__}: a stored transition needs its 'next' entry "
                           f"(keys: {sorted(map(str, tensordict.keys()))})")
        tensordict.set("next", self._step(tensordict, next_tensordict))
        return tensordict
