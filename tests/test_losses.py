"""``rasls.losses.MaskedDiscreteSACLoss``: discrete SAC over a per-sample mask of valid actions.

Tiny linear nets over an ``"observation"`` key; the expected values are computed by hand from the
nets' weights, with the policy's softmax taken over each sample's valid slots only."""

from __future__ import annotations

import copy
import doctest
import importlib
import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import MaskedCategorical, ProbabilisticActor
from torchrl.objectives import DiscreteSACLoss, SoftUpdate

import rasls.losses
from rasls.losses import MaskedDiscreteSACLoss, make_masked_sac_loss

pytestmark = pytest.mark.filterwarnings("ignore:No target network updater")

OBS = 4
LOSS_KEYS = ("loss_actor", "loss_qvalue", "loss_alpha", "alpha", "entropy")


class SlotOverride(nn.Module):
    """``base(observation)``, with the invalid slots overwritten by ``fill`` (unless None)."""

    def __init__(self, base: nn.Module, fill: float | None = None) -> None:
        super().__init__()
        self.base = base
        self.fill = fill

    def forward(self, observation: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        out = self.base(observation)
        return out if self.fill is None else out.masked_fill(~mask, self.fill)


def make_actor(k: int, fill: float | None = None, neg_inf: float = -1e9) -> ProbabilisticActor:
    net = SlotOverride(nn.Linear(OBS, k), fill)
    module = TensorDictModule(net, ["observation", "action_mask"], ["logits"])
    return ProbabilisticActor(
        module, in_keys={"logits": "logits", "mask": "action_mask"},
        distribution_class=MaskedCategorical, distribution_kwargs={"neg_inf": neg_inf})


def make_qvalue(k: int, fill: float | None = None, hidden: int | None = None) -> TensorDictModule:
    base = nn.Linear(OBS, k) if hidden is None else nn.Sequential(
        nn.Linear(OBS, hidden), nn.Tanh(), nn.Linear(hidden, k))
    return TensorDictModule(SlotOverride(base, fill), ["observation", "action_mask"],
                            ["action_value"])


def make_batch(mask: torch.Tensor, next_mask: torch.Tensor, seed: int = 0,
               terminated: torch.Tensor | None = None) -> TensorDict:
    """A replay-buffer batch; each action is drawn among its sample's valid slots."""
    g = torch.Generator().manual_seed(seed)
    b = mask.shape[0]
    action = torch.multinomial(mask.float(), 1, generator=g).squeeze(-1)
    if terminated is None:
        terminated = torch.zeros(b, 1, dtype=torch.bool)
    return TensorDict({
        "observation": torch.randn(b, OBS, generator=g),
        "action_mask": mask,
        "action": action,
        "next": {
            "observation": torch.randn(b, OBS, generator=g),
            "action_mask": next_mask,
            "reward": torch.randn(b, 1, generator=g),
            "done": terminated.clone(),
            "terminated": terminated.clone(),
        },
    }, batch_size=[b])


def random_mask(b: int, k: int, seed: int) -> torch.Tensor:
    """Random masks with 1..k valid slots (never all False)."""
    g = torch.Generator().manual_seed(seed)
    mask = torch.rand(b, k, generator=g) < 0.5
    mask[torch.arange(b), torch.randint(k, (b,), generator=g)] = True
    return mask


def grads(loss: nn.Module) -> dict[str, torch.Tensor]:
    return {name: p.grad.clone() for name, p in loss.named_parameters() if p.grad is not None}


def total(out: TensorDict) -> torch.Tensor:
    return out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]


def linear_out(params, obs: torch.Tensor) -> torch.Tensor:
    return obs @ params["weight"].T + params["bias"]


# ---------------------------------------------------------------------------- API


def test_exports_and_helper() -> None:
    assert set(rasls.losses.__all__) == {
        "MaskedDiscreteSACLoss", "SharedTrunkSACLoss", "make_masked_sac_loss", "masked_policy",
        "per_sample_target_entropy"}
    k = 3
    loss = make_masked_sac_loss(make_actor(k), make_qvalue(k), k, gamma=0.9, alpha_init=2.0)
    assert isinstance(loss, MaskedDiscreteSACLoss) and isinstance(loss, DiscreteSACLoss)
    assert loss.value_estimator.gamma == pytest.approx(0.9)
    assert loss.num_qvalue_nets == 2 and loss.delay_qvalue
    assert loss.log_alpha.requires_grad and loss.alpha.item() == pytest.approx(2.0)
    assert loss.per_sample_target_entropy
    assert {"action_mask", ("next", "action_mask")} <= set(loss.in_keys)
    with pytest.raises(ValueError, match="categorical"):
        MaskedDiscreteSACLoss(make_actor(k), make_qvalue(k), num_actions=k, action_space="one-hot")
    with pytest.raises(ValueError, match="bool tensor"):
        batch = make_batch(torch.ones(2, k, dtype=torch.bool), torch.ones(2, k, dtype=torch.bool))
        batch["action_mask"] = torch.ones(2, k + 1, dtype=torch.bool)
        loss(batch)


def test_keyword_call_and_mask_key() -> None:
    """The parent's tensordict-free call (``next_action_mask=...``) works, and ``set_keys``
    renames the mask."""
    k = 3
    torch.manual_seed(24)
    loss = make_masked_sac_loss(make_actor(k), make_qvalue(k), k, gamma=0.9, alpha_init=1.3)
    mask = torch.tensor([[True, True, False], [False, False, True]])
    batch = make_batch(mask, mask.flip(0), seed=25)
    expected = loss(batch.clone())
    kwargs = {"_".join(key) if isinstance(key, tuple) else key: batch.get(key)
              for key in loss.in_keys}
    assert "next_action_mask" in kwargs
    for value, key in zip(loss(**kwargs), LOSS_KEYS, strict=True):
        torch.testing.assert_close(value, expected[key])
    loss.set_keys(action_mask="valid")
    assert {"valid", ("next", "valid")} <= set(loss.in_keys)


@pytest.mark.parametrize("module", ["masked_sac", "shared_sac"])
def test_docstring_examples(module: str) -> None:
    """``losses/`` lies outside the doctest paths (it installs as ``rasls.losses``)."""
    result = doctest.testmod(importlib.import_module(f"rasls.losses.{module}"),
                             optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted > 0


# ------------------------------------------------------------------ against parent


@pytest.mark.parametrize("target_entropy", [0.7, "auto"])
def test_equals_parent_when_all_actions_valid(target_entropy) -> None:
    k, b = 4, 6
    torch.manual_seed(0)
    actor, qvalue = make_actor(k), make_qvalue(k)
    kw = dict(num_actions=k, target_entropy=target_entropy, alpha_init=1.7)
    parent = DiscreteSACLoss(actor, qvalue, action_space="categorical", **kw)
    masked = MaskedDiscreteSACLoss(copy.deepcopy(actor), copy.deepcopy(qvalue), **kw)
    masked.load_state_dict(parent.state_dict())  # same twin Q and target initialisation
    for loss in (parent, masked):
        loss.make_value_estimator(gamma=0.9)
    all_valid = torch.ones(b, k, dtype=torch.bool)
    terminated = torch.tensor([[False], [True], [False], [False], [True], [False]])
    batch_p = make_batch(all_valid, all_valid, seed=1, terminated=terminated)
    batch_m = batch_p.clone()
    out_p, out_m = parent(batch_p), masked(batch_m)
    for key in LOSS_KEYS:
        torch.testing.assert_close(out_m[key], out_p[key], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(batch_m["td_error"], batch_p["td_error"], atol=1e-5, rtol=1e-5)
    total(out_p).backward()
    grads_p = grads(parent)
    total(out_m).backward()
    for name, grad in grads(masked).items():
        torch.testing.assert_close(grad, grads_p[name], atol=1e-5, rtol=1e-5)


# ------------------------------------------------------------------- hand computed


def test_hand_computed_losses() -> None:
    """K=3, B=2: sample 0 has slots {0, 1} valid, sample 1 only {0}; their next states {0, 2}
    and {1, 2}; sample 1's next state is terminal."""
    k, gamma, alpha, w = 3, 0.9, 2.0, 0.98
    torch.manual_seed(3)
    loss = make_masked_sac_loss(make_actor(k), make_qvalue(k), k, gamma=gamma, alpha_init=alpha,
                                target_entropy_weight=w, loss_function="l2")
    with torch.no_grad():  # target nets distinct from the online nets
        loss.target_qvalue_network_params.apply_(lambda p: p.add_(0.25))
    mask = torch.tensor([[True, True, False], [True, False, False]])
    next_mask = torch.tensor([[True, False, True], [False, True, True]])
    batch = make_batch(mask, next_mask, seed=2, terminated=torch.tensor([[False], [True]]))
    out = loss(batch)

    obs, next_obs = batch["observation"], batch["next", "observation"]
    reward, action = batch["next", "reward"].squeeze(-1), batch["action"]
    actor_p = loss.actor_network_params["module", "0", "module", "base"]
    q_p = [loss.qvalue_network_params[j]["module", "base"] for j in range(2)]
    qt_p = [loss.target_qvalue_network_params[j]["module", "base"] for j in range(2)]
    with torch.no_grad():
        logits, next_logits = linear_out(actor_p, obs), linear_out(actor_p, next_obs)
        q = [linear_out(p, obs) for p in q_p]
        q_next = [linear_out(p, next_obs) for p in qt_p]

    def policy(lgt: torch.Tensor, valid: list[int]) -> tuple[torch.Tensor, torch.Tensor]:
        p = lgt[valid].softmax(-1)
        return p, p.log()

    actor_terms, alpha_terms, q_terms, td_errors, entropies = [], [], [], [], []
    for i in range(2):
        valid = mask[i].nonzero().squeeze(-1).tolist()
        next_valid = next_mask[i].nonzero().squeeze(-1).tolist()
        p, logp = policy(logits[i], valid)
        min_q = torch.minimum(q[0][i, valid], q[1][i, valid])
        actor_terms.append((p * (alpha * logp - min_q)).sum())
        neg_entropy = (p * logp).sum()
        entropies.append(-neg_entropy)
        alpha_terms.append(-math.log(alpha) * (neg_entropy + w * math.log(len(valid))))
        pn, logpn = policy(next_logits[i], next_valid)
        min_qn = torch.minimum(q_next[0][i, next_valid], q_next[1][i, next_valid])
        v_next = (pn * (min_qn - alpha * logpn)).sum()
        not_term = 0.0 if batch["next", "terminated"][i].item() else 1.0
        y = reward[i] + gamma * not_term * v_next
        chosen = [q[j][i, action[i]] for j in range(2)]
        q_terms.append(sum((c - y) ** 2 for c in chosen))
        td_errors.append(max(abs(c - y) for c in chosen))

    def close(actual: torch.Tensor, expected: list[torch.Tensor]) -> None:
        torch.testing.assert_close(actual.detach(), torch.stack(expected).mean(),
                                   atol=1e-5, rtol=1e-5)

    close(out["loss_actor"], actor_terms)
    close(out["loss_qvalue"], q_terms)
    close(out["loss_alpha"], alpha_terms)
    close(out["entropy"], entropies)
    torch.testing.assert_close(out["alpha"], torch.tensor(alpha))
    torch.testing.assert_close(batch["td_error"], torch.stack(td_errors), atol=1e-5, rtol=1e-5)
    assert entropies[1] == 0  # one valid action: a deterministic policy


@pytest.mark.parametrize("target_entropy", ["auto", 0.3])
def test_per_sample_target_entropy(target_entropy) -> None:
    k, b, alpha, w = 5, 6, 0.5, 0.8
    torch.manual_seed(4)
    mask = torch.tensor([[1, 1, 1, 1, 1], [1, 1, 0, 0, 0], [0, 0, 1, 0, 0],
                         [1, 0, 1, 0, 1], [0, 1, 1, 1, 1], [0, 0, 0, 1, 0]], dtype=torch.bool)
    loss = make_masked_sac_loss(make_actor(k), make_qvalue(k), k, gamma=0.9, alpha_init=alpha,
                                target_entropy=target_entropy, target_entropy_weight=w,
                                reduction="none", scalar_output_mode="exclude")
    batch = make_batch(mask, random_mask(b, k, 5), seed=6)
    out = loss(batch)
    assert out["loss_alpha"].shape == (b,)

    actor_p = loss.actor_network_params["module", "0", "module", "base"]
    with torch.no_grad():
        logits = linear_out(actor_p, batch["observation"])
    n_valid = mask.sum(-1)
    expected_target = (w * n_valid.float().log() if target_entropy == "auto"
                       else torch.full((b,), target_entropy))
    torch.testing.assert_close(loss.target_entropy_per_sample(mask), expected_target)
    expected = []
    for i in range(b):
        p = logits[i, mask[i]].softmax(-1)
        expected.append(-math.log(alpha) * ((p * p.log()).sum() + expected_target[i]))
    torch.testing.assert_close(out["loss_alpha"].detach(), torch.stack(expected),
                               atol=1e-5, rtol=1e-5)


# -------------------------------------------------------------------- invalid slots


@pytest.mark.parametrize("fill", [1e6, -1e30, math.inf, math.nan])
def test_invalid_slots_do_not_matter(fill: float) -> None:
    """Networks that write garbage (huge, infinite, NaN) on invalid slots give the same losses,
    td_error and gradients as the plain networks."""
    k, b = 4, 8
    mask, next_mask = random_mask(b, k, 7), random_mask(b, k, 8)
    mask[0] = torch.tensor([False, False, True, False])  # and a single-action sample
    results = []
    for slot_fill in (None, fill):
        torch.manual_seed(9)
        loss = make_masked_sac_loss(make_actor(k, slot_fill), make_qvalue(k, slot_fill), k,
                                    gamma=0.9, alpha_init=1.5)
        batch = make_batch(mask, next_mask, seed=10)
        out = loss(batch)
        total(out).backward()
        results.append((out, batch["td_error"], grads(loss)))
    (out_a, td_a, grads_a), (out_b, td_b, grads_b) = results
    for key in LOSS_KEYS:
        assert out_b[key].isfinite()
        torch.testing.assert_close(out_b[key], out_a[key])
    torch.testing.assert_close(td_b, td_a)
    assert grads_a.keys() == grads_b.keys() and len(grads_a) == 5  # actor (2), Q (2), alpha
    for name, grad in grads_b.items():
        assert grad.isfinite().all(), name
        torch.testing.assert_close(grad, grads_a[name])


def test_parent_is_corrupted_by_invalid_slots() -> None:
    """The reason for the subclass: TorchRL's loss multiplies an invalid slot's Q by 0."""
    k, b = 3, 4
    mask = random_mask(b, k, 11)
    mask[0] = torch.tensor([True, False, False])
    parent = DiscreteSACLoss(make_actor(k), make_qvalue(k, math.inf), action_space="categorical",
                             num_actions=k)
    out = parent(make_batch(mask, mask, seed=12))
    assert not out["loss_actor"].isfinite()


# ---------------------------------------------------------------------- gradients


@pytest.mark.parametrize("neg_inf", [-1e9, -math.inf])
@pytest.mark.parametrize("target_entropy", ["auto", 0.5])
def test_single_valid_action_gradients_are_finite(neg_inf: float, target_entropy) -> None:
    k = 3
    one_hot = torch.eye(k, dtype=torch.bool)
    mask = one_hot[torch.tensor([0, 1, 2, 1, 0])]
    next_mask = one_hot[torch.tensor([2, 2, 0, 1, 1])]
    torch.manual_seed(13)
    loss = make_masked_sac_loss(make_actor(k, neg_inf=neg_inf), make_qvalue(k), k, gamma=0.9,
                                alpha_init=0.7, target_entropy=target_entropy)
    out = loss(make_batch(mask, next_mask, seed=14))
    for key in LOSS_KEYS:
        assert out[key].isfinite(), key
    assert out["entropy"] == 0
    total(out).backward()
    g = grads(loss)
    assert len(g) == 5
    for name, grad in g.items():
        assert grad.isfinite().all(), name
    # a deterministic policy: the actor has nothing to learn
    for name, grad in g.items():
        if name.startswith("actor"):
            assert grad.abs().max() < 1e-6, name
    alpha_grad = loss.log_alpha.grad
    if target_entropy == "auto":
        assert alpha_grad == 0  # target log(1) = 0 = the entropy: alpha does not drift
    else:
        assert alpha_grad < 0  # entropy 0 < 0.5: descending the loss raises alpha


# ------------------------------------------------------------------------ training


def test_skip_done_states_matches() -> None:
    k, b = 3, 6
    mask, next_mask = random_mask(b, k, 15), random_mask(b, k, 16)
    terminated = torch.tensor([[False], [True], [False], [True], [False], [False]])
    outs = []
    for skip in (False, True):
        torch.manual_seed(17)
        loss = make_masked_sac_loss(make_actor(k), make_qvalue(k), k, gamma=0.9,
                                    skip_done_states=skip)
        batch = make_batch(mask, next_mask, seed=18, terminated=terminated)
        outs.append((loss(batch), batch["td_error"]))
    for key in LOSS_KEYS:
        torch.testing.assert_close(outs[1][0][key], outs[0][0][key])
    torch.testing.assert_close(outs[1][1], outs[0][1])


def test_overfits_a_fixed_batch_with_soft_updates() -> None:
    k, b = 4, 16
    torch.manual_seed(19)
    loss = make_masked_sac_loss(make_actor(k), make_qvalue(k, hidden=32), k, gamma=0.9)
    updater = SoftUpdate(loss, tau=0.05)
    optimiser = torch.optim.Adam(loss.parameters(), lr=1e-2)
    mask, next_mask = random_mask(b, k, 20), random_mask(b, k, 21)
    terminated = torch.rand(b, 1, generator=torch.Generator().manual_seed(22)) < 0.25
    batch = make_batch(mask, next_mask, seed=23, terminated=terminated)
    history = []
    for _ in range(200):
        out = loss(batch.clone())
        optimiser.zero_grad()
        total(out).backward()
        optimiser.step()
        updater.step()
        history.append(out["loss_qvalue"].item())
        assert all(out[key].isfinite() for key in LOSS_KEYS)
    assert history[-1] < 0.1 * history[0], (history[0], history[-1])
