"""The slot-design measurement: the greedy slot rule and a tiny end-to-end run."""

from __future__ import annotations

import json

import torch
from tensordict import TensorDict

from rasls.scene.embedded import load_embedded
from rasls.training.slot_designs import GreedySlotRule, SlotDesignArgs, main


def _slots(utility, visited, mask):
    """Four nodes on the x axis 0, 1, 2, 3 m; the robot at node 0; slots on nodes 1, 2, 3."""
    return TensorDict({
        "action_nodes": torch.tensor([1, 2, 3]), "action_mask": torch.tensor(mask),
        "node_utility": torch.tensor(utility), "node_visited": torch.tensor(visited),
        "node_xy": torch.tensor([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]),
        "current_node": torch.tensor([0])}, [])


def test_greedy_rule_takes_the_most_useful_valid_slot():
    td = _slots([0.0, 3.0, 7.0, 5.0], [False] * 4, [True, True, True])
    assert int(GreedySlotRule()(td)["action"]) == 1  # node 2, utility 7


def test_greedy_rule_without_utility_takes_the_farthest_unvisited_then_any_valid():
    td = _slots([0.0] * 4, [False, False, False, True], [True, True, True])
    assert int(GreedySlotRule()(td)["action"]) == 1  # node 3 is visited: node 2, 2 m away
    td = _slots([0.0] * 4, [True] * 4, [False, True, True])
    assert int(GreedySlotRule()(td)["action"]) == 1  # all visited: the first valid slot


def test_a_tiny_measurement_writes_its_table(tmp_path):
    scene = min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1])
    assert main(["far_slots=[0,4]", "far_orders=[utility]", f"scenes={scene.source}",
                 "episodes=1", "max_steps=2", "world.slam.backend=oracle",
                 f"out={tmp_path}"]) == 0
    results = json.loads((tmp_path / "slot_designs.json").read_text())
    assert sorted(results) == ["far_slots=0/greedy", "far_slots=0/random",
                               "far_slots=4,utility/greedy", "far_slots=4,utility/random"]
    assert all(r["episodes"] == 1 and 0 < r["coverage_mean"] <= 1 and r["steps_mean"] <= 2
               for r in results.values())
    assert "| far_slots=4,utility | greedy |" in (tmp_path / "slot_designs.md").read_text()


def test_designs_cross_far_slots_with_orders_and_unknown_orders_are_refused(capsys):
    args = SlotDesignArgs(far_slots=[0, 8])
    assert list(args.designs()) == ["far_slots=0", "far_slots=8,mixed",
                                    "far_slots=8,utility_per_metre", "far_slots=8,utility",
                                    "far_slots=8,frontier_first"]
    assert args.designs()["far_slots=8,utility"].far_order == "utility"
    assert main(["far_orders=[nearest]", "episodes=1"]) == 2
    assert "far_orders" in capsys.readouterr().err


def test_a_design_without_a_nearest_slot_is_refused(capsys):
    assert main(["far_slots=[20]", "episodes=1"]) == 2
    assert "far_slots" in capsys.readouterr().err
