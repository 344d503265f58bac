"""``rasls.losses.SharedTrunkSACLoss``: masked discrete SAC over one shared graph encoder.

The expected values are recomputed sample by sample from the network's own heads, with the
policy's softmax over each sample's valid slots only; the masking, the gradient routing (the
critic trains the encoder, the actor only its pointer), the bootstrap and the target update are
checked one at a time."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from rasls.losses import SharedTrunkSACLoss
from rasls.models import NETWORK_KEYS, ModelConfig, SharedActorCritic, random_observation

N, K, F, B = 30, 6, 5, 4
SMALL = ModelConfig(embed_dim=16, num_layers=1, num_heads=2, ff_multiplier=2)
GAMMA = 0.9


def batch(seed: int = 0, terminated: bool = False) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    now = random_observation(N, K, F, (B,), generator=g)
    later = random_observation(N, K, F, (B,), generator=g)
    td = now.clone()
    td["action"] = torch.stack([torch.multinomial(m.float(), 1, generator=g)[0]
                                for m in now["action_mask"]])
    td["next"] = later.update({
        "reward": torch.arange(B, dtype=torch.float32).unsqueeze(-1),
        "done": torch.full((B, 1), terminated), "terminated": torch.full((B, 1), terminated)})
    return td


@pytest.fixture
def loss() -> SharedTrunkSACLoss:
    torch.manual_seed(0)
    return SharedTrunkSACLoss(SharedActorCritic(SMALL, F), gamma=GAMMA, alpha_init=0.5,
                              target_entropy_weight=0.8)


def heads(net: SharedActorCritic, critic: torch.nn.Module, td: TensorDict, i: int
          ) -> tuple[torch.Tensor, torch.Tensor]:
    """Logits ``[K]`` and Q values ``[2, K]`` of sample ``i`` alone."""
    one = td[i:i + 1]
    state, keys = net.encode(*(one[key] for key in NETWORK_KEYS))
    return net.actor.logits_from(state, keys)[0], critic(state, keys)[:, 0]


def valid_softmax(logits: torch.Tensor, mask: torch.Tensor) -> tuple[list[float], list[float]]:
    valid = [j for j in range(K) if mask[j]]
    z = math.log(sum(math.exp(float(logits[j])) for j in valid))
    return ([math.exp(float(logits[j]) - z) if mask[j] else 0.0 for j in range(K)],
            [float(logits[j]) - z if mask[j] else 0.0 for j in range(K)])


def test_losses_match_a_sample_by_sample_computation(loss) -> None:
    td = batch(1)
    out = loss(td.clone()).detach()
    net, alpha = loss.network, 0.5
    q_loss = actor_loss = alpha_loss = entropy = 0.0
    with torch.no_grad():
        for i in range(B):
            mask, next_mask = td["action_mask"][i], td["next", "action_mask"][i]
            logits, q = heads(net, net.critic, td, i)
            next_logits, next_q = heads(net, loss.target_critic, td["next"], i)
            p_next, logp_next = valid_softmax(next_logits, next_mask)
            value = sum(p_next[j] * (float(next_q[:, j].min()) - alpha * logp_next[j])
                        for j in range(K) if next_mask[j])
            target = float(td["next", "reward"][i]) + GAMMA * value
            a = int(td["action"][i])
            for head in range(2):
                error = abs(float(q[head, a]) - target)
                q_loss += (0.5 * error ** 2 if error < 1 else error - 0.5) / B
            p, logp = valid_softmax(logits, mask)
            actor_loss += sum(p[j] * (alpha * logp[j] - float(q[:, j].min()))
                              for j in range(K) if mask[j]) / B
            neg_entropy = sum(p[j] * logp[j] for j in range(K))
            target_entropy = 0.8 * math.log(int(mask.sum()))
            alpha_loss += -math.log(alpha) * (neg_entropy + target_entropy) / B
            entropy += -neg_entropy / B
    assert float(out["loss_qvalue"]) == pytest.approx(q_loss, rel=1e-4)
    assert float(out["loss_actor"]) == pytest.approx(actor_loss, rel=1e-4, abs=1e-5)
    assert float(out["loss_alpha"]) == pytest.approx(alpha_loss, rel=1e-4, abs=1e-6)
    assert float(out["entropy"]) == pytest.approx(entropy, rel=1e-4)
    assert float(out["alpha"]) == pytest.approx(alpha)


def test_the_critic_trains_the_encoder_and_the_actor_only_its_pointer(loss) -> None:
    net = loss.network
    for name, trained in (("loss_qvalue", {id(p) for p in net.critic_parameters()}),
                          ("loss_actor", {id(p) for p in net.actor_parameters()}),
                          ("loss_alpha", {id(loss.log_alpha)})):
        loss.zero_grad(set_to_none=True)
        loss(batch(2))[name].backward()
        got = {id(p) for p in loss.parameters() if p.grad is not None and p.grad.any()}
        assert got <= trained, name
        assert got, name


def test_invalid_slots_neither_count_nor_get_gradients(loss) -> None:
    """Q values of invalid slots, current or next, change no loss value."""
    td = batch(3)
    reference = loss(td.clone())
    critic = loss.network.critic
    target_critic = loss.target_critic

    class Poisoned(torch.nn.Module):
        def __init__(self, base, mask):
            super().__init__()
            self.base, self.mask = base, mask

        def forward(self, state, keys):
            return self.base(state, keys).masked_fill(~self.mask, 1e6)

    loss.network.critic = Poisoned(critic, td["action_mask"])
    loss.target_critic = Poisoned(target_critic, td["next", "action_mask"])
    poisoned = loss(td.clone())
    for key in ("loss_qvalue", "loss_actor", "loss_alpha"):
        assert float(poisoned[key]) == pytest.approx(float(reference[key]), rel=1e-5), key


def test_a_terminated_transition_bootstraps_nothing(loss) -> None:
    td = batch(4, terminated=True)
    assert torch.equal(loss.bootstrap_target(td), td["next", "reward"].squeeze(-1))


def test_a_discount_per_second_discounts_each_drive_by_its_duration(loss) -> None:
    """``r + gamma_s ** elapsed_s * V(s')``: with ``gamma_per_second == gamma`` a one-second
    drive bootstraps as one decision does, and a drive of ``t`` seconds as ``t`` decisions."""
    td = batch(7)
    reward = td["next", "reward"].squeeze(-1)
    per_decision_value = (loss.bootstrap_target(td) - reward) / GAMMA  # V(s'), [B]
    timed = SharedTrunkSACLoss(loss.network, gamma=0.5, gamma_per_second=GAMMA)
    timed.target_critic.load_state_dict(loss.target_critic.state_dict())
    timed.log_alpha.data.copy_(loss.log_alpha.data)
    elapsed_s = torch.tensor([[1.0], [0.0], [2.0], [10.0]])
    td["next", "elapsed_s"] = elapsed_s
    expected = reward + GAMMA ** elapsed_s.squeeze(-1) * per_decision_value
    assert torch.allclose(timed.bootstrap_target(td), expected, atol=1e-5)
    assert float(timed.bootstrap_target(td)[1]) == pytest.approx(
        float(reward[1] + per_decision_value[1]), abs=1e-5)  # no time passed, no discount


def test_a_discount_per_second_needs_the_drive_durations(loss) -> None:
    timed = SharedTrunkSACLoss(loss.network, gamma=GAMMA, gamma_per_second=0.99)
    with pytest.raises(KeyError, match="elapsed_s"):
        timed.bootstrap_target(batch(8))


def test_target_heads_move_by_tau(loss) -> None:
    with torch.no_grad():
        for p in loss.network.critic.parameters():
            p.add_(1.0)
    before = [p.clone() for p in loss.target_critic.parameters()]
    loss.update_targets(0.25)
    for old, new, online in zip(before, loss.target_critic.parameters(),
                                loss.network.critic.parameters(), strict=True):
        assert torch.allclose(new, old + 0.25 * (online - old))
    assert not any(p.requires_grad for p in loss.target_critic.parameters())


def test_a_target_encoder_is_an_option_and_moves_too() -> None:
    loss = SharedTrunkSACLoss(SharedActorCritic(SMALL, F), gamma=GAMMA, target_encoder=True)
    with torch.no_grad():
        for p in loss.network.backbone.parameters():
            p.add_(1.0)
    loss.update_targets(1.0)
    for a, b in zip(loss.target_backbone.parameters(), loss.network.backbone.parameters(),
                    strict=True):
        assert torch.equal(a, b)
    assert loss(batch(5))["loss_qvalue"].isfinite()


@pytest.mark.parametrize(("kwargs", "word"), [
    ({"gamma": 1.0}, "gamma"), ({"target_entropy": "high"}, "target_entropy"),
    ({"loss_function": "huber"}, "loss_function"), ({"alpha_init": 100.0}, "alpha"),
    ({"gamma_per_second": 1.0}, "gamma_per_second"),
    ({"gamma_per_second": 0.0}, "gamma_per_second")])
def test_bad_arguments_are_refused_by_name(kwargs, word) -> None:
    with pytest.raises(ValueError, match=word):
        SharedTrunkSACLoss(SharedActorCritic(SMALL, F), **{"gamma": GAMMA, **kwargs})


def test_one_update_lowers_the_q_loss_on_a_fixed_batch(loss) -> None:
    td = batch(6)
    optimiser = torch.optim.Adam(loss.network.critic_parameters(), lr=1e-2)
    first = float(loss(td.clone())["loss_qvalue"])
    for _ in range(20):
        optimiser.zero_grad()
        loss(td.clone())["loss_qvalue"].backward()
        optimiser.step()
    assert float(loss(td.clone())["loss_qvalue"]) < first
