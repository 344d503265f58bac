"""Masked discrete SAC for an actor and a twin critic that share one graph encoder.

:class:`~rasls.losses.MaskedDiscreteSACLoss` runs a separate encoder for the actor and for each
of the two Q networks, on the current state (three times: the Q loss, the actor's Q values, the
actor) and on the next state (three times: the policy and the two target Q networks). On the
graph observations of an office the encoder is nearly all of the cost, so one update costs
about fourteen encoder passes, backward included.

:class:`SharedTrunkSACLoss` trains a :class:`~rasls.models.SharedActorCritic`: one encoder
pass with gradients on the current state feeds the twin Q heads (the Q loss) and, detached, the
pointer (the actor loss); on the next state, one pass of the online encoder, without gradients,
gives the policy and the features of the target Q heads (moving averages of the Q heads), as
DrQ-v2 does. Four passes instead of fourteen (``target_encoder=True`` adds a moving-average
encoder for the target, as SAC-AE has: five). The critic's loss trains the encoder; the actor's
loss trains the pointer head only, on the encoder's detached features, as SAC from images does.

The masking is that of :class:`~rasls.losses.MaskedDiscreteSACLoss`: the policy renormalised
over the valid slots (exact zeros elsewhere), invalid Q values never entering a sum, and the
per-sample entropy target ``target_entropy_weight * log(n_valid)``.

The discount is per decision (``gamma``, the paper's) or, with ``gamma_per_second``, per
simulated second of the decision's drive: ``gamma_per_second ** elapsed_s``, the discount of a
semi-Markov decision process (Bradtke and Duff, 1995), under which a view reached sooner is
worth more than the same view reached after a longer drive.

Example:
    >>> import torch
    >>> from rasls.models import ModelConfig, SharedActorCritic, random_observation
    >>> net = SharedActorCritic(ModelConfig(embed_dim=16, num_layers=1, num_heads=2), 5)
    >>> loss = SharedTrunkSACLoss(net, gamma=0.99)
    >>> obs = random_observation(num_nodes=40, k=20, batch_shape=(4,))
    >>> batch = obs.clone()
    >>> batch["action"] = obs["action_mask"].float().argmax(-1)
    >>> batch["next"] = obs.clone().update({"reward": torch.ones(4, 1),
    ...     "done": torch.zeros(4, 1, dtype=torch.bool),
    ...     "terminated": torch.zeros(4, 1, dtype=torch.bool)})
    >>> out = loss(batch)
    >>> sorted(out.keys())
    ['alpha', 'entropy', 'loss_actor', 'loss_alpha', 'loss_qvalue']
    >>> bool(torch.stack([out[k] for k in out.keys()]).isfinite().all())
    True
"""

from __future__ import annotations

import copy
import math
from numbers import Number

import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor, nn

from rasls.losses.masked_sac import masked_policy, per_sample_target_entropy
from rasls.models.attention import SharedActorCritic
from rasls.transforms.penalties import STEP_TIME_KEY

__all__ = ["SharedTrunkSACLoss"]

LOSS_FUNCTIONS = {"smooth_l1": nn.functional.smooth_l1_loss, "l2": nn.functional.mse_loss}
"""Distances between a chosen action's Q value and its target."""


class SharedTrunkSACLoss(nn.Module):
    """Masked discrete SAC over a :class:`~rasls.models.SharedActorCritic`.

    Args:
        network: the shared encoder with its pointer actor and twin Q heads (trained in place).
        gamma: discount per decision step.
        gamma_per_second: when given, the discount per simulated second instead: a transition
            is discounted by ``gamma_per_second ** elapsed_s``, its drive's duration read at
            ``("next", "elapsed_s")`` (seconds), and ``gamma`` is not used.
        target_entropy: ``"auto"`` (per sample, ``target_entropy_weight * log(n_valid)``) or a
            fixed number.
        target_entropy_weight: the weight of the automatic target.
        alpha_init: the initial temperature.
        min_alpha, max_alpha: bounds of the temperature (``log_alpha`` itself is unbounded;
            the loss uses the clamped value).
        loss_function: ``"smooth_l1"`` or ``"l2"``, the Q loss's distance.
        target_encoder: give the target Q values an encoder of their own (a moving average
            of the online one, as SAC-AE does; one more encoder pass per update). By default
            the target Q heads read the online encoder's features of the next state, which
            also give the next-state policy (as DrQ-v2 does): one pass of the next state.

    Batch keys: the observation keys of the network (``node_features``, ``node_mask``,
    ``neighbors``, ``neighbor_mask``, ``current_node``, ``action_nodes``) and ``action_mask``
    at the root and under ``"next"``, ``action`` (``int64 [B]``, a slot), ``("next", "reward")``,
    ``("next", "terminated")`` (``[B, 1]``), and ``("next", "elapsed_s")`` (``[B, 1]``) with
``gamma_per_second``. One batch dimension. The loss writes
    ``"td_error"`` (``[B]``, the largest absolute error of the Q heads) into the batch.

    Returns a TensorDict of ``loss_qvalue`` (summed over the Q heads, mean over the batch),
    ``loss_actor``, ``loss_alpha``, and the detached ``alpha`` and ``entropy``.
    Call :meth:`update_targets` after each optimiser step.
    """

    def __init__(self, network: SharedActorCritic, *, gamma: float,
                 gamma_per_second: float | None = None,
                 target_entropy: str | Number = "auto", target_entropy_weight: float = 0.98,
                 alpha_init: float = 1.0, min_alpha: float = 1e-4, max_alpha: float = 10.0,
                 loss_function: str = "smooth_l1", target_encoder: bool = False) -> None:
        super().__init__()
        if not 0 < gamma < 1:
            raise ValueError(f"gamma must lie in (0, 1), got {gamma!r}")
        if gamma_per_second is not None and not 0 < gamma_per_second < 1:
            raise ValueError(f"gamma_per_second must lie in (0, 1) or be None, got "
                             f"{gamma_per_second!r}")
        if isinstance(target_entropy, str) and target_entropy != "auto":
            raise ValueError(f"target_entropy must be 'auto' or a number, got {target_entropy!r}")
        if loss_function not in LOSS_FUNCTIONS:
            raise ValueError(f"loss_function must be one of {sorted(LOSS_FUNCTIONS)}, got "
                             f"{loss_function!r}")
        if not 0 < min_alpha <= alpha_init <= max_alpha:
            raise ValueError(f"need 0 < min_alpha <= alpha_init <= max_alpha, got {min_alpha}, "
                             f"{alpha_init}, {max_alpha}")
        self.network = network
        self.target_backbone = (copy.deepcopy(network.backbone).requires_grad_(False)
                                if target_encoder else None)
        self.target_critic = copy.deepcopy(network.critic).requires_grad_(False)
        self.gamma = float(gamma)
        self.gamma_per_second = None if gamma_per_second is None else float(gamma_per_second)
        self.target_entropy = target_entropy
        self.target_entropy_weight = float(target_entropy_weight)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(alpha_init)))
        self.log_alpha_bounds = (math.log(min_alpha), math.log(max_alpha))
        self.distance = LOSS_FUNCTIONS[loss_function]

    # ------------------------------------------------------------ parameters

    def actor_parameters(self) -> list[nn.Parameter]:
        """What the actor loss trains (the pointer head)."""
        return self.network.actor_parameters()

    def critic_parameters(self) -> list[nn.Parameter]:
        """What the Q loss trains (the encoder and the Q heads)."""
        return self.network.critic_parameters()

    def _online_and_target(self) -> tuple[list[Tensor], list[Tensor]]:
        online, target = list(self.network.critic.parameters()), \
            list(self.target_critic.parameters())
        if self.target_backbone is not None:
            online += self.network.backbone.parameters()
            target += self.target_backbone.parameters()
        return online, target

    @torch.no_grad()
    def update_targets(self, tau: float) -> None:
        """Move the target Q heads (and encoder) ``tau`` of the way to the online ones."""
        online, target = self._online_and_target()
        torch._foreach_lerp_(target, online, tau)

    @property
    def alpha(self) -> Tensor:
        """The temperature, clamped to ``[min_alpha, max_alpha]``, detached."""
        return self.log_alpha.detach().clamp(*self.log_alpha_bounds).exp()

    # ---------------------------------------------------------------- losses

    def _observation(self, tensordict: TensorDictBase) -> list[Tensor]:
        return [tensordict.get(key) for key in self.network.in_keys]

    def _target_entropy(self, mask: Tensor) -> Tensor:
        if self.target_entropy == "auto":
            return per_sample_target_entropy(mask, self.target_entropy_weight)
        return mask.new_full(mask.shape[:-1], float(self.target_entropy), dtype=torch.float32)

    def discount(self, next_tensordict: TensorDictBase, shape: torch.Size) -> Tensor | float:
        """The discount of each transition: ``gamma``, or ``gamma_per_second ** elapsed_s``."""
        if self.gamma_per_second is None:
            return self.gamma
        if STEP_TIME_KEY not in next_tensordict:
            raise KeyError(f"SharedTrunkSACLoss: gamma_per_second needs each transition's drive "
                           f"duration at ('next', {STEP_TIME_KEY!r}), which the batch lacks")
        elapsed_s = next_tensordict.get(STEP_TIME_KEY).reshape(shape).clamp_min(0.0)
        return self.gamma_per_second ** elapsed_s

    @torch.no_grad()
    def bootstrap_target(self, tensordict: TensorDictBase) -> Tensor:
        """``r + discount (1 - terminated) V(s')`` ``[B]``, with the soft value over the valid
        slots of the next state: ``V(s') = sum_a p(a|s') (min_j Q'_j(s', a) - alpha log
        p(a|s'))``, the policy from the online network and the Q values from the target one."""
        next_td = tensordict.get("next")
        observation = self._observation(next_td)
        mask = next_td.get("action_mask")
        state, slot_keys = self.network.encode(*observation)
        probs, log_probs = masked_policy(self.network.actor.logits_from(state, slot_keys), mask)
        if self.target_backbone is not None:
            state, slot_keys = self.target_backbone.encode(*observation)
        target_q = self.target_critic(state, slot_keys).min(0).values
        target_q = torch.where(mask, target_q, 0.0)
        value = (probs * (target_q - self.alpha * log_probs)).sum(-1)
        reward = next_td.get("reward").reshape(value.shape)
        terminated = next_td.get("terminated").reshape(value.shape)
        discount = self.discount(next_td, value.shape)
        return reward + discount * (~terminated).to(value.dtype) * value

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        target = self.bootstrap_target(tensordict)
        state, slot_keys = self.network.encode(*self._observation(tensordict))
        q = self.network.critic(state, slot_keys)  # [num_q, B, k]
        action = tensordict.get("action").reshape(1, -1, 1).expand(q.shape[0], -1, 1)
        chosen = q.gather(-1, action).squeeze(-1)  # [num_q, B]
        loss_qvalue = self.distance(chosen, target.expand_as(chosen), reduction="none")
        loss_qvalue = loss_qvalue.sum(0).mean()
        tensordict.set("td_error", (chosen - target).detach().abs().max(0).values)

        mask = tensordict.get("action_mask")
        probs, log_probs = masked_policy(
            self.network.actor.logits_from(state.detach(), slot_keys.detach()), mask)
        min_q = torch.where(mask, q.detach().min(0).values, 0.0)
        alpha = self.alpha
        loss_actor = (probs * (alpha * log_probs - min_q)).sum(-1).mean()
        neg_entropy = (probs * log_probs).sum(-1).detach()
        loss_alpha = (-self.log_alpha * (neg_entropy + self._target_entropy(mask))).mean()
        return TensorDict({"loss_actor": loss_actor, "loss_qvalue": loss_qvalue,
                           "loss_alpha": loss_alpha, "alpha": alpha,
                           "entropy": -neg_entropy.mean()}, batch_size=[])

