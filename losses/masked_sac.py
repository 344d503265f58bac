"""Discrete SAC whose number of valid actions varies from sample to sample.

The active-SLAM policy chooses among ``K`` action slots (frontier or graph candidates), of which
only some are valid in a given state; a boolean ``"action_mask"`` ``[..., K]`` says which.
TorchRL's :class:`~torchrl.objectives.DiscreteSACLoss` assumes that all ``K`` actions are always
available, and three things go wrong when they are not:

1. **Non-finite products.** Its expectations over actions are ``(probs * (alpha * logits - q))
   .sum(-1)``. With ``MaskedCategorical(neg_inf=-inf)`` the masked logits are ``-inf`` and
   ``0 * -inf`` is NaN; with a finite ``neg_inf`` the products are finite but an invalid slot's Q
   value still enters the sum (``0 * inf``, ``0 * nan``), and gradients flow through it.
2. **Invalid Q-values.** Nothing stops a Q network's output for an invalid slot (which no
   transition ever trains) from reaching the actor loss or the bootstrapped target.
3. **An unreachable entropy target.** Its automatic target ``w * log(K)`` exceeds the largest
   entropy a policy over ``n < K`` valid actions can have (``log(n)``), so the temperature
   ``alpha`` rises for ever. With a single valid action the entropy is 0 whatever the policy.

:class:`MaskedDiscreteSACLoss` fixes all three: it reads the mask of the current state
(``"action_mask"``) and of the next state (``("next", "action_mask")``), renormalises the policy
over the valid slots, selects (``torch.where``) rather than multiplies so that invalid slots
contribute an exact 0 to every sum and receive no gradient, and, with ``target_entropy="auto"``,
targets ``w * log(n_valid)`` per sample. With every action valid it computes the parent's losses.

Example:
    >>> import torch
    >>> from tensordict import TensorDict
    >>> from tensordict.nn import TensorDictModule
    >>> from torchrl.modules import MaskedCategorical, ProbabilisticActor
    >>> K, obs_dim, B = 3, 4, 2
    >>> actor = ProbabilisticActor(
    ...     TensorDictModule(torch.nn.Linear(obs_dim, K), ["observation"], ["logits"]),
    ...     in_keys={"logits": "logits", "mask": "action_mask"},
    ...     distribution_class=MaskedCategorical, distribution_kwargs={"neg_inf": -1e9})
    >>> qvalue = TensorDictModule(torch.nn.Linear(obs_dim, K), ["observation"], ["action_value"])
    >>> loss = make_masked_sac_loss(actor, qvalue, K, gamma=0.99)
    >>> mask = torch.tensor([[True, True, False], [True, False, False]])
    >>> batch = TensorDict({
    ...     "observation": torch.randn(B, obs_dim), "action_mask": mask,
    ...     "action": torch.tensor([1, 0]),
    ...     "next": {"observation": torch.randn(B, obs_dim), "action_mask": mask,
    ...              "reward": torch.ones(B, 1), "done": torch.zeros(B, 1, dtype=torch.bool),
    ...              "terminated": torch.zeros(B, 1, dtype=torch.bool)},
    ... }, batch_size=[B])
    >>> out = loss(batch)
    >>> sorted(out.keys())
    ['alpha', 'entropy', 'loss_actor', 'loss_alpha', 'loss_qvalue']
    >>> bool(torch.stack([out[k] for k in out.keys()]).isfinite().all())
    True
    >>> batch["td_error"].shape
    torch.Size([2])
    >>> loss.target_entropy_per_sample(mask)  # 0.98 * log(2), 0.98 * log(1)
    tensor([0.6793, 0.0000])
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Number
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModule, dispatch
from tensordict.utils import NestedKey
from torch import Tensor
from torchrl.objectives import DiscreteSACLoss
from torchrl.objectives.utils import ValueEstimators

__all__ = [
    "MaskedDiscreteSACLoss",
    "make_masked_sac_loss",
    "masked_policy",
    "per_sample_target_entropy",
]


def masked_policy(logits: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
    """``(probs, log_probs)`` of ``logits [..., K]`` renormalised over the valid slots of
    ``mask`` (bool ``[..., K]``): both exactly 0 on invalid slots, finite everywhere, no gradient
    through invalid slots (an all-False mask, as on a terminal next state, gives finite zeros).

    Example:
        >>> probs, log_probs = masked_policy(torch.zeros(3), torch.tensor([True, True, False]))
        >>> probs, log_probs
        (tensor([0.5000, 0.5000, 0.0000]), tensor([-0.6931, -0.6931,  0.0000]))
    """
    # A finite fill: exp() underflows to exactly 0, log_softmax stays finite.
    logits = logits.masked_fill(~mask, torch.finfo(logits.dtype).min)
    log_probs = torch.where(mask, logits.log_softmax(-1), 0.0)
    return torch.where(mask, log_probs.exp(), 0.0), log_probs


def per_sample_target_entropy(mask: Tensor, weight: float,
                              dtype: torch.dtype = torch.float32) -> Tensor:
    """``weight * log(n_valid)`` ``[...]`` for the action ``mask`` ``[..., K]``: the entropy
    target of each sample (0 when one action or none is valid).

    Example:
        >>> per_sample_target_entropy(torch.tensor([[True, True], [True, False]]), 0.5)
        tensor([0.3466, 0.0000])
    """
    return weight * mask.sum(-1).clamp_min(1).to(dtype).log()


class MaskedDiscreteSACLoss(DiscreteSACLoss):
    """:class:`~torchrl.objectives.DiscreteSACLoss` for a per-sample mask of valid actions.

    Takes the parent's arguments; ``action_space`` defaults to ``"categorical"`` (the only space
    it supports) and ``num_actions`` is required. What differs from the parent:

    * the policy is read from the actor's distribution's (normalised) logits and renormalised
      over the valid slots of the tensordict's mask: ``probs`` are exactly 0 and ``log_probs``
      are set to 0 on invalid slots, so no ``0 * -inf`` is ever formed (any ``neg_inf`` works);
    * Q-values of invalid slots are replaced by 0 before they meet a probability, in the actor
      loss (current state's mask) and in the soft state value of the target (next state's mask);
      every expectation over actions runs over valid slots only;
    * ``target_entropy="auto"`` targets ``target_entropy_weight * log(n_valid)`` per sample
      (0 when a single action is valid) instead of ``target_entropy_weight * log(K)``; a number
      is a fixed target for every sample, as in the parent. The buffer ``target_entropy`` keeps
      the parent's ``w * log(K)`` in "auto" mode (the target of a sample with all ``K`` valid).

    Outputs (``loss_actor``, ``loss_qvalue``, ``loss_alpha``, ``alpha``, ``entropy``), the
    ``td_error`` written into the input tensordict, twin Q networks, target networks (for
    :class:`~torchrl.objectives.SoftUpdate`), the learned temperature, ``make_value_estimator``,
    priority weights and ``reduction`` behave as in the parent. The Q loss itself is the
    parent's: the stored action was drawn from the masked policy, so it is a valid slot.

    Keys (``set_keys``): ``action_mask`` (default ``"action_mask"``), read from the root of the
    batch and from its ``"next"`` entry; the parent's keys otherwise.
    """

    @dataclass
    class _AcceptedKeys(DiscreteSACLoss._AcceptedKeys):
        """The parent's keys plus ``action_mask``: a bool ``[..., K]`` mask of the valid action
        slots, read at the root of the batch (current state) and under ``"next"``."""

        action_mask: NestedKey = "action_mask"

    tensor_keys: _AcceptedKeys
    default_keys = _AcceptedKeys

    def __init__(
        self,
        actor_network: ProbabilisticTensorDictSequential,
        qvalue_network: TensorDictModule,
        *,
        num_actions: int,
        action_space: str = "categorical",
        target_entropy: str | Number = "auto",
        target_entropy_weight: float = 0.98,
        **kwargs: Any,
    ) -> None:
        if action_space != "categorical":
            raise ValueError(
                f"MaskedDiscreteSACLoss supports action_space='categorical' only, "
                f"got {action_space!r}")
        if isinstance(target_entropy, str) and target_entropy != "auto":
            raise ValueError(f"target_entropy must be 'auto' or a number, got {target_entropy!r}")
        if num_actions < 1:
            raise ValueError(f"num_actions must be positive, got {num_actions}")
        super().__init__(
            actor_network,
            qvalue_network,
            action_space=action_space,
            num_actions=num_actions,
            target_entropy=target_entropy,
            target_entropy_weight=target_entropy_weight,
            **kwargs,
        )
        self.num_actions = num_actions
        self.target_entropy_weight = float(target_entropy_weight)
        self.per_sample_target_entropy = target_entropy == "auto"

    @property
    def alpha(self) -> Tensor:
        """The current temperature ``exp(log_alpha)`` (detached, clamped like the parent's)."""
        return self._alpha

    # ------------------------------------------------------------------ keys

    def _set_in_keys(self) -> None:
        super()._set_in_keys()
        mask_key = self.tensor_keys.action_mask
        self._in_keys = list({*self._in_keys, mask_key, ("next", mask_key)})

    def _get_mask(self, tensordict: TensorDictBase) -> Tensor:
        mask = tensordict.get(self.tensor_keys.action_mask)
        if mask.dtype != torch.bool or mask.shape[-1] != self.num_actions:
            raise ValueError(
                f"{self.tensor_keys.action_mask!r} must be a bool tensor [..., {self.num_actions}],"
                f" got {mask.dtype} {tuple(mask.shape)}")
        return mask

    # --------------------------------------------------------- masked pieces

    def _masked_policy(
        self, tensordict: TensorDictBase, mask: Tensor
    ) -> tuple[Tensor, Tensor]:
        """``(probs, log_probs)`` of the actor over the slots, renormalised over ``mask``:
        both exactly 0 on invalid slots, finite everywhere, no gradient through invalid slots
        (even an all-False mask, as on a terminal next state, gives finite zeros)."""
        with self.actor_network_params.to_module(
            self.actor_network, preserve_module_state=False
        ):
            dist = self.actor_network.get_dist(tensordict.clone(False))
        return masked_policy(dist.logits, mask)

    def _masked_min_q(
        self, tensordict: TensorDictBase, params: TensorDictBase, mask: Tensor
    ) -> Tensor:
        """The minimum over the Q ensemble ``[..., K]``, 0 on the invalid slots of ``mask``."""
        td_q = self._vmap_qnetworkN0(
            tensordict.select(*self.qvalue_network.in_keys, strict=False), params)
        min_q = td_q.get(self.tensor_keys.action_value).min(0)[0]
        if min_q.shape != mask.shape:
            raise RuntimeError(f"Shape mismatch: action values {min_q.shape}, mask {mask.shape}")
        return torch.where(mask, min_q, 0.0)

    def _soft_state_value(self, next_tensordict: TensorDictBase) -> Tensor:
        """The soft value ``[..., 1]`` of the next states, over their valid slots only:
        ``V(s') = sum_{a valid} p(a|s') (min_j Q'_j(s', a) - alpha log p(a|s'))``."""
        mask = self._get_mask(next_tensordict)
        probs, log_probs = self._masked_policy(next_tensordict, mask)
        min_q = self._masked_min_q(next_tensordict, self.target_qvalue_network_params, mask)
        return (probs * (min_q - self._alpha * log_probs)).sum(-1, keepdim=True)

    def target_entropy_per_sample(self, mask: Tensor) -> Tensor:
        """The entropy target of each sample ``[...]`` for the current-state ``mask`` ``[..., K]``:
        ``target_entropy_weight * log(n_valid)`` in "auto" mode, else the fixed target."""
        if self.per_sample_target_entropy:
            return per_sample_target_entropy(mask, self.target_entropy_weight,
                                             self.target_entropy.dtype)
        return self.target_entropy.expand(mask.shape[:-1])

    # ---------------------------------------------------------------- losses

    def _compute_target(self, tensordict: TensorDictBase) -> Tensor:
        """The parent's bootstrapped target with the masked soft value of the next state."""
        tensordict = tensordict.clone(False)
        with torch.no_grad():
            next_tensordict = tensordict.get("next").clone(False)
            done = next_tensordict.get(self.tensor_keys.done, None)
            if self.skip_done_states and done is not None and done.any():
                # run the networks on the non-done next states only; done ones get V = 0
                keep = ~done.squeeze(-1)
                next_state_value = done.new_zeros(done.shape, dtype=self.log_alpha.dtype)
                if keep.any():
                    next_state_value[keep] = self._soft_state_value(next_tensordict[keep])
            else:
                next_state_value = self._soft_state_value(next_tensordict)
            tensordict.set(("next", self.value_estimator.tensor_keys.value), next_state_value)
            return self.value_estimator.value_estimate(tensordict).squeeze(-1)

    def actor_loss(self, tensordict: TensorDictBase) -> tuple[Tensor, dict[str, Tensor]]:
        """``sum_{a valid} p(a|s) (alpha log p(a|s) - min_j Q_j(s, a))``, Q detached.

        Metadata: ``log_prob`` = ``sum_a p log p`` (minus the entropy, detached, per sample) and
        ``target_entropy`` (per sample), which :meth:`forward` passes to the alpha loss."""
        weights = self._maybe_get_priority_weight(tensordict)
        mask = self._get_mask(tensordict)
        probs, log_probs = self._masked_policy(tensordict, mask)
        min_q = self._masked_min_q(tensordict, self._cached_detached_qvalue_params, mask)
        loss = (probs * (self._alpha * log_probs - min_q)).sum(-1)
        loss = self._reduce_loss(loss, tensordict=tensordict, weights=weights)
        metadata = {
            "log_prob": (probs * log_probs).sum(-1).detach(),
            "target_entropy": self.target_entropy_per_sample(mask),
        }
        return loss, metadata

    def _alpha_loss(self, log_prob: Tensor, target_entropy: Tensor | None = None) -> Tensor:
        """``-log_alpha * (log_prob + target)`` per sample; ``target_entropy`` defaults to the
        fixed buffer (the parent's behaviour, kept for callers of :meth:`alpha_loss`)."""
        if target_entropy is None:
            target_entropy = self.target_entropy
        return -self.log_alpha * (log_prob + target_entropy)

    def alpha_loss(self, log_prob: Tensor, target_entropy: Tensor | None = None) -> Tensor:
        """The temperature loss; pass the per-sample ``target_entropy`` of :meth:`actor_loss`."""
        return self._alpha_loss(log_prob, target_entropy)

    @dispatch
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """The parent's forward, with the per-sample entropy target in the alpha loss."""
        loss_qvalue, metadata_value = self.qvalue_loss(tensordict)
        loss_actor, metadata_actor = self.actor_loss(tensordict)
        weights = self._maybe_get_priority_weight(tensordict)
        loss_alpha = self._alpha_loss(
            log_prob=metadata_actor["log_prob"],
            target_entropy=metadata_actor["target_entropy"],
        )
        loss_alpha = self._reduce_loss(loss_alpha, tensordict=tensordict, weights=weights)

        tensordict.set(self.tensor_keys.priority, metadata_value["td_error"])
        if loss_actor.shape != loss_qvalue.shape:
            raise RuntimeError(
                f"Losses shape mismatch: {loss_actor.shape}, and {loss_qvalue.shape}")
        entropy = -metadata_actor["log_prob"]
        out = {"loss_actor": loss_actor, "loss_qvalue": loss_qvalue, "loss_alpha": loss_alpha}
        if self.reduction == "none":
            td_out = TensorDict(out, batch_size=tensordict.batch_size)
            if self.scalar_output_mode == "non_tensor":
                td_out.set_non_tensor("alpha", self._alpha)
                td_out.set_non_tensor("entropy", entropy.detach().mean())
        else:
            out["alpha"] = self._alpha
            out["entropy"] = entropy.detach().mean()
            td_out = TensorDict(out, batch_size=[])
        self._clear_weakrefs(
            tensordict,
            td_out,
            "actor_network_params",
            "qvalue_network_params",
            "target_actor_network_params",
            "target_qvalue_network_params",
            "target_value_network_params",
            "value_network_params",
        )
        return td_out


def make_masked_sac_loss(
    actor: ProbabilisticTensorDictSequential,
    qvalue: TensorDictModule,
    num_actions: int,
    *,
    gamma: float,
    target_entropy: str | float = "auto",
    target_entropy_weight: float = 0.98,
    alpha_init: float = 1.0,
    num_qvalue_nets: int = 2,
    delay_qvalue: bool = True,
    loss_function: str = "smooth_l1",
    value_type: ValueEstimators = ValueEstimators.TD0,
    **kwargs: Any,
) -> MaskedDiscreteSACLoss:
    """A :class:`MaskedDiscreteSACLoss` with its value estimator (``value_type``, discount
    ``gamma``) made; ``kwargs`` go to the loss (``min_alpha``, ``fixed_alpha``, ...)."""
    loss = MaskedDiscreteSACLoss(
        actor,
        qvalue,
        num_actions=num_actions,
        target_entropy=target_entropy,
        target_entropy_weight=target_entropy_weight,
        alpha_init=alpha_init,
        num_qvalue_nets=num_qvalue_nets,
        delay_qvalue=delay_qvalue,
        loss_function=loss_function,
        **kwargs,
    )
    loss.make_value_estimator(value_type, gamma=gamma)
    return loss
