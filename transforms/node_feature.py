"""The base of the transforms that add node features computed from one step's observation."""

from __future__ import annotations

from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.envs.transforms import Transform


class NodeFeatureTransform(Transform):
    """A transform whose ``_call`` writes node features from the entries of one observation.

    It runs on every observation (``_call``, after a step) and on the one a reset returns, and
    :meth:`forward` runs it on both ends of a stored transition (a replay-buffer sample): the
    root and its ``"next"``, each where it holds ``trigger_key``. Subclasses implement
    ``_call`` and ``transform_observation_spec``.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> class Doubled(NodeFeatureTransform):
        ...     def __init__(self):
        ...         super().__init__(in_keys=["x"], out_keys=["x2"])
        ...     def _call(self, td):
        ...         td.set("x2", 2 * td.get("x"))
        ...         return td
        >>> stored = TensorDict({"x": torch.tensor([1.0]), "next": {"x": torch.tensor([3.0])}}, [])
        >>> out = Doubled()(stored)
        >>> out["x2"].item(), out["next", "x2"].item()
        (2.0, 6.0)
    """

    @property
    def trigger_key(self) -> NestedKey:
        """The entry whose presence marks an observation this transform reads (its first
        ``in_key``)."""
        return self.in_keys[0]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """The features of a stored transition: the root and its ``"next"``."""
        if self.trigger_key in tensordict.keys(True):
            self._call(tensordict)
        next_td = tensordict.get("next", None)
        if next_td is not None and self.trigger_key in next_td.keys(True):
            self._call(next_td)
        return tensordict

    def _reset(self, tensordict: TensorDictBase,
               tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)
