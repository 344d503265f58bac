"""The standard transform chain on the waypoint environment (``rasls.make_env``)."""

from __future__ import annotations

import functools

import pytest
import torch
from torchrl.envs import ParallelEnv, SerialEnv
from torchrl.envs.utils import check_env_specs

import rasls
from rasls.config import ConfigError
from rasls.env.chain import ChainConfig

SHORT = {"episode": {"max_decision_steps": 3}}


def test_standard_chain_passes_check_env_specs_and_sums_its_terms():
    env = rasls.make_env("val", **SHORT)
    env.set_seed(0)
    check_env_specs(env)
    rollout = env.rollout(3)
    terms = rollout["next", "reward_terms"]
    assert set(terms.keys()) == {"map", "layout", "travel", "collision"}
    total = sum(terms[k] for k in terms.keys())  # noqa: SIM118 (a TensorDict)
    torch.testing.assert_close(rollout["next", "reward"], total)
    torch.testing.assert_close(rollout["next", "episode_reward"][-1],
                               rollout["next", "reward"].sum(0))
    # Every action was one of the current node's valid neighbour slots.
    masks, actions = rollout["action_mask"], rollout["action"]
    assert masks.gather(-1, actions.unsqueeze(-1)).all()
    assert rollout["node_features"].shape[-2:] == (900, 5)
    env.close()


def test_ablations_come_from_the_config():
    plain = rasls.make_env("val", chain={"semantics": False, "map_reward_scale": 0.0}, **SHORT)
    assert "node_codes" not in plain.observation_spec.keys(True, True)
    td = plain.rollout(1)
    assert set(td["next", "reward_terms"].keys()) == {"travel", "collision"}
    assert td["node_features"].shape[-1] == 4
    ariadne = rasls.make_env("val", chain={"semantics": False, "frontier_reward_scale": 0.1},
                             **SHORT)
    assert "frontier" in ariadne.rollout(1)["next", "reward_terms"].keys()  # noqa: SIM118
    for env in (plain, ariadne):
        env.close()


def test_bad_chain_values_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"ChainConfig\.neighbours"):
        ChainConfig(neighbours=0)
    with pytest.raises(ConfigError, match="semantic_normalization"):
        ChainConfig(semantic_normalization="cubic")
    with pytest.raises(ConfigError, match="unknown key"):
        rasls.make_env("val", chain={"lattice": 30})


def test_chain_in_a_serial_env():
    env = SerialEnv(2, functools.partial(rasls.make_env, "val", **SHORT))
    env.set_seed(0)
    check_env_specs(env)
    assert env.rollout(2)["next", "reward"].shape == (2, 2, 1)
    env.close()


@pytest.mark.slow
def test_chain_in_a_parallel_env():
    env = ParallelEnv(2, functools.partial(rasls.make_env, "val", **SHORT))
    env.set_seed(0)
    check_env_specs(env)
    env.close()


def test_terms_start_afresh_after_an_automatic_reset():
    env = rasls.make_env("val", **SHORT)
    env.set_seed(1)
    rollout = env.rollout(6, break_when_any_done=False)
    done = rollout["next", "done"].squeeze(-1)
    first = int(done.nonzero()[0]) + 1  # the step after the first episode ended
    assert first < 6
    scale = ChainConfig().travel_scale
    travel = rollout["next", "travel_m"][first]
    torch.testing.assert_close(rollout["next", "reward_terms", "travel"][first], -scale * travel)
    torch.testing.assert_close(rollout["next", "episode_reward"][first],
                               rollout["next", "reward"][first])
    assert int(rollout["decision_step"][first]) == 0
    env.close()
