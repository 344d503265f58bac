"""The decisions-left node feature: worked examples, bad input, and the chain that carries it."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

import rasls
from rasls.env.chain import ChainConfig, describe_slot_design, node_feature_count, slot_design
from rasls.transforms import DecisionBudgetFeature


def observation(step: int, mask: list[bool]) -> TensorDict:
    return TensorDict({"decision_step": torch.tensor([step]),
                       "node_mask": torch.tensor(mask)}, [])


def test_the_feature_by_hand():
    # A budget of 5: after 0, 2 and 5 decisions 5/5, 3/5 and 0/5 are left; inactive nodes keep 0.
    budget = DecisionBudgetFeature(budget_steps=5)
    for step, left in ((0, 1.0), (2, 0.6), (5, 0.0), (7, 0.0)):
        feature = budget._call(observation(step, [True, False, True]))["node_budget_feature"]
        assert feature.shape == (3, 1)
        assert feature.squeeze(-1).tolist() == pytest.approx([left, 0.0, left])


def test_a_stored_transition_gets_the_feature_at_both_ends():
    budget = DecisionBudgetFeature(budget_steps=4)
    td = observation(1, [True, True])
    td["next"] = observation(2, [True, False])
    out = budget(td)
    assert out["node_budget_feature"].squeeze(-1).tolist() == [0.75, 0.75]
    assert out["next", "node_budget_feature"].squeeze(-1).tolist() == [0.5, 0.0]


@pytest.mark.parametrize("budget_steps", [0, -3, 2.5, True, "32"])
def test_a_budget_that_is_not_a_positive_integer_is_refused(budget_steps):
    with pytest.raises(ValueError, match="'budget_steps' must be an integer >= 1"):
        DecisionBudgetFeature(budget_steps=budget_steps)


def test_missing_entries_are_named():
    budget = DecisionBudgetFeature(budget_steps=4)
    with pytest.raises(KeyError, match="no 'decision_step' entry"):
        budget._call(TensorDict({"node_mask": torch.ones(3, dtype=torch.bool)}, []))
    with pytest.raises(ValueError, match=r"in_keys must be \[decision_step, node_mask\]"):
        DecisionBudgetFeature(4, in_keys=["decision_step"])


def test_the_chain_appends_the_column_and_counts_down_the_episodes_budget():
    budget = 3
    env = rasls.make_env("val", chain={"budget_feature": True},
                         episode={"max_decision_steps": budget})
    env.set_seed(0)
    check_env_specs(env)
    assert node_feature_count(ChainConfig(budget_feature=True)) == 6
    td = env.rollout(budget, break_when_any_done=True)
    steps = td["next", "decision_step"].squeeze(-1).tolist()
    for t, step in enumerate(steps):
        nxt = td["next"][t]
        active = nxt["node_mask"]
        assert torch.all(nxt["node_features"][active, -1] == (budget - step) / budget)
        assert torch.all(nxt["node_features"][~active, -1] == 0)
    assert torch.all(td["node_features"][0][td["node_mask"][0], -1] == 1.0)  # after the reset
    env.close()


def test_the_slot_design_names_the_budget_feature_only_when_it_is_on():
    assert "budget_feature" not in slot_design({"budget_feature": False})
    design = slot_design({"budget_feature": True})
    assert design == {**slot_design({}), "budget_feature": True}
    assert describe_slot_design(design).endswith(", the decision budget left as a node feature")
