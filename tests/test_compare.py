"""Saved policies and the policy comparison against a random neighbour."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
import torch

from rasls.config import EpisodeConfig, SlamConfig, WorldConfig
from rasls.models import load_policy, make_actor, model_config, random_observation, save_policy
from rasls.training import compare

ROOT = Path(__file__).resolve().parents[1]


def test_saved_policy_gives_the_same_greedy_actions(tmp_path):
    actor = make_actor(model_config("cpu"), 5, 20)
    path = save_policy(tmp_path / "p.pt", actor, model_config("cpu"), 5, 20, {"semantics": True})
    loaded, meta = load_policy(path)
    td = random_observation(200, 20, 5, batch_shape=(6,))
    with torch.no_grad():
        assert torch.equal(loaded(td.clone())["action"], actor(td.clone())["action"])
    # A chain without far_slots predates the far decision slots: the paper's nearest slots;
    # one without far_order predates the per-metre order, one without path_feature the feature,
    # one without mask_visited_slots the mask, one without budget_feature the budget.
    assert meta["chain"] == {"semantics": True, "far_slots": 0, "far_order": "utility",
                             "path_feature": False, "mask_visited_slots": False,
                             "budget_feature": False}
    assert meta["k"] == 20


def test_a_saved_policy_records_its_world_and_compare_builds_that_world(tmp_path, monkeypatch):
    actor = make_actor(model_config("cpu"), 4, 20)
    world = {"slam": {"backend": "pose_graph"}, "episode": {"max_decision_steps": 64}}
    path = save_policy(tmp_path / "p.pt", actor, model_config("cpu"), 4, 20,
                       {"semantics": False}, world)
    assert load_policy(path)[1]["world"] == world
    built = []
    real_make_env = compare.rasls.make_env

    def spy(scene, chain=None, **config):
        built.append(config)
        return real_make_env(scene, chain=chain, **config)

    monkeypatch.setattr(compare.rasls, "make_env", spy)
    compare.compare({"p": path}, compare.resolve_scenes("val")[:1], 1, 1, 0, include_random=True)
    expected = WorldConfig(slam=SlamConfig(backend="pose_graph"),
                           episode=EpisodeConfig(max_decision_steps=1))
    assert built == [dataclasses.asdict(expected)] * 2  # the saved world, the compare's budget


def test_a_policy_file_without_a_world_loads_with_the_defaults(tmp_path):
    actor = make_actor(model_config("cpu"), 4, 20)
    path = save_policy(tmp_path / "p.pt", actor, model_config("cpu"), 4, 20)
    saved = torch.load(path, weights_only=True)
    del saved["world"]
    torch.save(saved, path)
    assert load_policy(path)[1]["world"] == {}


def test_a_damaged_policy_file_is_refused_by_name(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00garbage")
    with pytest.raises(ValueError, match=r"bad\.pt: not a readable policy file"):
        load_policy(bad)
    torch.save({"format": "something-else"}, bad)
    with pytest.raises(ValueError, match="not a rasls-policy/1 file"):
        load_policy(bad)


def test_compare_runs_a_policy_and_the_random_neighbour_on_the_same_seeds(tmp_path):
    actor = make_actor(model_config("cpu"), 4, 20)
    path = save_policy(tmp_path / "tiny.pt", actor, model_config("cpu"), 4, 20,
                       {"semantics": False})
    out = tmp_path / "out"
    code = compare.main([f"policies=[{path}]", "scenes=val", "episodes=1", "max_steps=2",
                         f"out={out}"])
    assert code == 0
    results = json.loads((out / "compare.json").read_text())
    assert set(results) == {"tiny", compare.RANDOM}
    for row in results.values():
        assert row["episodes"] == 4  # one per validation office
        assert 0.0 < row["coverage"]["mean"] <= 1.0
        assert row["steps"]["mean"] <= 2


def test_compare_refuses_a_missing_policy_file(tmp_path, capsys):
    assert compare.main([f"policies=[{tmp_path / 'none.pt'}]"]) == 2
    assert "none.pt: no such file" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["rasls", "no_semantics", "ariadne"])
def test_shipped_policies_load_and_act_validly(name):
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "policies" / f"{name}.pt"
    actor, meta = load_policy(path)
    assert meta["num_features"] == (5 if meta["chain"].get("semantics", True) else 4)
    td = random_observation(900, meta["k"], meta["num_features"], batch_shape=(8,))
    with torch.no_grad():
        action = actor(td)["action"]
    assert td["action_mask"].gather(-1, action.unsqueeze(-1)).all()


def test_two_runs_policy_files_keep_their_own_names():
    """Two ``policy.pt`` of different runs are two methods, not one overwriting the other."""
    from rasls.training.compare import method_names

    names = method_names([Path("runs/a/policy.pt"), Path("runs/b/policy.pt"),
                          Path("policies/rasls.pt")])
    assert names == {"a/policy": Path("runs/a/policy.pt"), "b/policy": Path("runs/b/policy.pt"),
                     "rasls": Path("policies/rasls.pt")}


class _NotWeights:
    """An arbitrary pickled object: a weights-only load must refuse it."""


def test_a_policy_file_holding_pickled_objects_is_refused_by_name(tmp_path):
    actor = make_actor(model_config("cpu"), 4, 20)
    path = save_policy(tmp_path / "p.pt", actor, model_config("cpu"), 4, 20)
    saved = torch.load(path, weights_only=True)
    torch.save({**saved, "chain": _NotWeights()}, path)
    with pytest.raises(ValueError, match=r"p\.pt: not a readable policy file.*[Ww]eights"):
        load_policy(path)


SHIPPED_POLICIES = sorted([*(ROOT / "policies").rglob("*.pt"),
                           *(ROOT / "docs" / "training").glob("*/policy.pt")])


def test_the_shipped_policy_files_are_found():
    assert len(SHIPPED_POLICIES) >= 6


@pytest.mark.parametrize("path", SHIPPED_POLICIES, ids=lambda p: p.parent.name + "/" + p.name)
def test_the_shipped_policy_files_load_weights_only(path):
    torch.load(path, map_location="cpu", weights_only=True)
    actor, meta = load_policy(path)
    td = random_observation(200, meta["k"], meta["num_features"], batch_shape=(2,))
    with torch.no_grad():
        assert actor(td)["action"].shape == (2,)
