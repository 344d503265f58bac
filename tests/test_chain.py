"""The standard transform chain on the waypoint environment (``rasls.make_env``)."""

from __future__ import annotations

import dataclasses
import functools
import math

import pytest
import torch
from torchrl.envs import ParallelEnv, SerialEnv
from torchrl.envs.utils import check_env_specs

import rasls
from rasls.config import ConfigError, WorldConfig
from rasls.env import RASLSEnv
from rasls.env.chain import ChainConfig, node_feature_count, transformed_env
from rasls.transforms.semantic import DEFAULT_PRIMES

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
    assert node_feature_count(ChainConfig()) == 5
    env.close()


def test_ablations_come_from_the_config():
    plain = rasls.make_env("val", chain={"semantics": False, "map_reward_scale": 0.0}, **SHORT)
    assert "node_codes" not in plain.observation_spec.keys(True, True)
    td = plain.rollout(1)
    assert set(td["next", "reward_terms"].keys()) == {"travel", "collision"}
    assert td["node_features"].shape[-1] == 4 == node_feature_count(ChainConfig(semantics=False))
    ariadne = rasls.make_env("val", chain={"semantics": False, "frontier_reward_scale": 0.1},
                             **SHORT)
    assert "frontier" in ariadne.rollout(1)["next", "reward_terms"].keys()  # noqa: SIM118
    timed = rasls.make_env("val", chain={"time_scale": 0.25}, **SHORT)
    td = timed.rollout(2)
    assert float(td["next", "elapsed_s"].min()) > 0
    torch.testing.assert_close(td["next", "reward_terms", "time"], -0.25 * td["next", "elapsed_s"])
    terms = td["next", "reward_terms"]
    torch.testing.assert_close(td["next", "reward"], sum(terms[k] for k in terms.keys()))  # noqa: SIM118
    for env in (plain, ariadne, timed):
        env.close()


def test_the_path_feature_chain_adds_one_column_between_the_graph_and_the_semantics():
    env = rasls.make_env("val", chain={"path_feature": True}, **SHORT)
    env.set_seed(0)
    check_env_specs(env)
    td = env.rollout(2)
    features = td["node_features"]
    assert features.shape[-2:] == (900, 6)
    assert node_feature_count(ChainConfig(path_feature=True)) == 6
    # Columns: x, y, utility, visited, path, semantic code.
    torch.testing.assert_close(features[..., :5], td["node_graph_features"])
    torch.testing.assert_close(features[..., 5:], td["node_semantic_feature"])
    current = td["current_node"].squeeze(-1)
    assert (features[torch.arange(2), current, 4] == 0).all()
    env.close()
    with pytest.raises(ConfigError, match="path_scale_m"):
        ChainConfig(path_scale_m=-1.0)


def test_the_slot_design_names_the_path_feature_only_when_it_is_on():
    from rasls.env.chain import describe_slot_design, named_slot_design, slot_design

    assert "path_feature" not in slot_design({})
    design = named_slot_design("reach_path")
    assert design == {**named_slot_design("reach"), "path_feature": True, "path_scale_m": 10.0}
    assert describe_slot_design(design).endswith(
        "most frontier per metre and most frontier in turn, graph paths per 10.0 m as a node "
        "feature")


def test_the_visited_mask_chain_never_offers_a_visited_node_while_another_is_valid():
    env = rasls.make_env("val", chain={"mask_visited_slots": True}, **SHORT)
    env.set_seed(0)
    check_env_specs(env)
    td = env.rollout(3)
    visited = td["node_visited"].gather(-1, td["action_nodes"])  # [T, k]: slot holds a visited node
    valid = td["action_mask"]
    assert visited[1:].any()  # after the first drive the nearest slots hold visited nodes
    for step_valid, step_visited in zip(valid, visited, strict=True):
        assert step_valid.any()
        if (step_valid & ~step_visited).any():  # a visited node is valid only when nothing else is
            assert not (step_valid & step_visited).any()
    env.close()


def test_the_slot_design_names_the_visited_mask_only_when_it_is_on():
    from rasls.env.chain import describe_slot_design, named_slot_design, slot_design

    assert "mask_visited_slots" not in slot_design({"mask_visited_slots": False})
    design = named_slot_design("reach_unvisited")
    assert design == {**named_slot_design("reach"), "mask_visited_slots": True}
    assert describe_slot_design(design).endswith("in turn, visited nodes' slots masked")


def test_the_default_chain_is_the_visited_slot_design():
    from rasls.env.chain import named_slot_design, slot_design

    assert slot_design({}) == named_slot_design("reach_unvisited")
    assert slot_design(dataclasses.asdict(ChainConfig())) == named_slot_design("reach_unvisited")


def test_the_finish_bonus_pays_the_decision_that_completes_the_exploration():
    # A success criterion the first scan already meets: the first decision ends the episode.
    env = rasls.make_env("val", chain={"finish_bonus": 10.0},
                         episode={"max_decision_steps": 3, "success_coverage": 0.01})
    env.set_seed(0)
    check_env_specs(env)
    td = env.rollout(3)
    assert td.shape == (1,) and bool(td["next", "terminated"].item())
    assert td["next", "reward_terms", "finish"].item() == 10.0
    terms = td["next", "reward_terms"]
    torch.testing.assert_close(td["next", "reward"], sum(terms[k] for k in terms.keys()))  # noqa: SIM118
    assert "finish" not in rasls.make_env("val", **SHORT).rollout(1)["next", "reward_terms"].keys()  # noqa: SIM118
    env.close()


def test_bad_chain_values_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"ChainConfig\.neighbours"):
        ChainConfig(neighbours=0)
    with pytest.raises(ConfigError, match="semantic_normalization"):
        ChainConfig(semantic_normalization="cubic")
    with pytest.raises(ConfigError, match=r"ChainConfig\.time_scale"):
        ChainConfig(time_scale=-1.0)
    with pytest.raises(ConfigError, match=r"ChainConfig\.finish_bonus"):
        ChainConfig(finish_bonus=-10.0)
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


def test_the_travel_term_reads_the_path_so_far_or_the_drive_alone():
    """``travel_reading=episode`` (the paper's) charges the path since the episode began at
    every decision; ``step`` charges each decision's own drive, so that the episode's terms sum
    to minus the scale times its path."""
    scale = 0.5
    for reading in ("episode", "step"):
        env = rasls.make_env("val", chain={"travel_scale": scale, "travel_reading": reading},
                             **SHORT)
        env.set_seed(2)
        torch.manual_seed(0)  # the random slots (drawn from torch's generator) that all drive
        rollout = env.rollout(3, break_when_any_done=False)
        env.close()
        term = rollout["next", "reward_terms", "travel"].squeeze(-1)
        drive_m = rollout["next", "travel_m"].squeeze(-1)
        assert bool((drive_m > 0).all())
        paid_m = drive_m.cumsum(0) if reading == "episode" else drive_m
        torch.testing.assert_close(term, -scale * paid_m)


def test_every_travel_reading_has_an_entry_to_read():
    from rasls.config import TRAVEL_READINGS
    from rasls.env.chain import TRAVEL_KEYS

    assert set(TRAVEL_KEYS) == set(TRAVEL_READINGS)


def test_an_unknown_travel_reading_is_refused_by_name():
    with pytest.raises(ConfigError, match="travel_reading"):
        ChainConfig(travel_reading="total")


@pytest.mark.parametrize("semantics", [True, False])
def test_node_features_keep_the_layout_shipped_policies_were_trained_on(semantics, sofa_room):
    """``node_features`` = ``(x, y)`` over the map, utility / scale, visited, then (with
    semantics) log(code) / log(2*3*5*7*11*13); zero for inactive nodes, recomputed here by hand
    from the chain's other outputs on a 4 x 4 lattice."""
    world = WorldConfig(mapping=dataclasses.replace(WorldConfig().mapping, map_size_m=(5.0, 4.0)))
    chain = ChainConfig(lattice_rows=4, lattice_cols=4, neighbours=3, far_slots=0,
                        semantics=semantics)
    env = transformed_env(RASLSEnv(sofa_room, world), chain)
    env.set_seed(0)
    try:
        first = env.reset()
        for td in (first, env.rand_step(first.clone())["next"]):
            features, active = td["node_features"], td["node_mask"]
            assert features.shape == (16, 5 if semantics else 4) and active.any()
            col, row = torch.arange(16) % 4, torch.arange(16) // 4
            expected = [(col + 0.5) / 4, (row + 0.5) / 4,
                        td["node_utility"] / chain.utility_scale, td["node_visited"].float()]
            if semantics:
                code = td["node_codes"].double()
                expected.append(torch.where(code > 0, code.clamp(min=1).log(), 0.0)
                                / math.log(math.prod(DEFAULT_PRIMES)))
            want = torch.stack(expected, dim=-1).float() * active[:, None]
            torch.testing.assert_close(features, want)
    finally:
        env.close()
