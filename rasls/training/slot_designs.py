"""``python -m rasls.training.slot_designs``: what a decision-slot design lets a policy reach,
measured with two fixed rules on the same scenes and seeds, before any training.

    python -m rasls.training.slot_designs "far_slots=[0,8]" \\
        "far_orders=[mixed,utility]" scenes=val episodes=2 max_steps=32 \\
        out=runs/slot_designs

``--help`` lists the keys.

Each design is the standard chain (:class:`~rasls.config.ChainConfig`) with ``far_slots`` of
its ``neighbours`` slots given to far targets (0: the paper's nearest-neighbour slots), ranked
by one of ``far_orders`` (every order for every ``far_slots`` above 0). Two rules act on its
slots:

- ``greedy``: :class:`GreedySlotRule`, the valid slot whose node sees the most frontier cells,
  else the valid slot farthest from the robot's node among unvisited nodes, else the first
  valid slot; what the slots offer a policy that reads nothing but utilities;
- ``random``: a uniformly random valid slot.

Every rule and design runs ``episodes`` episodes per scene, episode ``e`` seeded ``seed + e``,
in the evaluation's world (pose-graph SLAM unless ``world.slam.backend`` says otherwise).
Writes ``slot_designs.json`` and ``slot_designs.md`` (final coverage, success, decisions,
simulated time and metres driven per decision) and prints the table.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict import TensorDictBase

import rasls
from rasls.config import FAR_ORDERS, ChainConfig, WorldConfig, require, require_int
from rasls.scene import Scene
from rasls.scene.resolve import resolve_scenes
from rasls.structured import EXIT_USAGE, command
from rasls.training.compare import greedy_episode, write_results
from rasls.transforms import keys as K

RULES = ("greedy", "random")
"""The rules every design is measured with."""


@dataclass
class SlotDesignArgs:
    """The keys of ``python -m rasls.training.slot_designs``."""

    far_slots: list[int] = field(default_factory=lambda: [0, 8])
    """The designs: far slots among the chain's neighbour slots (0: the paper's design)."""
    far_orders: list[str] = field(default_factory=lambda: list(FAR_ORDERS))
    """How far targets are ranked (:data:`~rasls.config.FAR_ORDERS`), one design each."""
    far_separation_m: float = 1.5
    """Least distance between two far targets, metres (every design)."""
    scenes: str = "val"
    """Scenes: an embedded split, test, maps, a scene file or folder."""
    episodes: int = 2
    """Episodes per scene; episode e of a scene is seeded seed + e for every design and rule."""
    max_steps: int = 32
    """Decision budget per episode."""
    seed: int = 0
    """Seed of the first episode of every scene."""
    world: WorldConfig = field(default_factory=lambda: WorldConfig(
        slam=dataclasses.replace(WorldConfig().slam, backend="pose_graph")))
    """The world the episodes run in (pose-graph SLAM, as the evaluation)."""
    out: str = ""
    """Folder for slot_designs.json and slot_designs.md (empty: print the table only)."""

    def __post_init__(self) -> None:
        require_int(self, 1, "episodes", "max_steps")
        require_int(self, 0, "seed")
        require(bool(self.far_slots), "SlotDesignArgs", "far_slots", "must name a design",
                self.far_slots)
        require(bool(self.far_orders) and set(self.far_orders) <= set(FAR_ORDERS),
                "SlotDesignArgs", "far_orders", f"must name orders of {FAR_ORDERS}",
                self.far_orders)

    def designs(self) -> dict[str, ChainConfig]:
        """The designs by name: ``far_slots=<n>`` for none, ``far_slots=<n>,<order>`` else.

        Raises:
            ValueError: a design the chain refuses (its message names the field).
        """
        designs = {}
        for far in self.far_slots:
            for order in (self.far_orders if far else self.far_orders[:1]):
                name = f"far_slots={far}" + (f",{order}" if far else "")
                designs[name] = ChainConfig(far_slots=far, far_order=order,
                                            far_separation_m=self.far_separation_m)
        return designs


class GreedySlotRule:
    """The valid slot whose node has the highest utility (frontier cells seen); when no valid
    slot has any, the one farthest from the current node among unvisited nodes; else the first
    valid slot. Reads ``action_nodes``, ``action_mask``, ``node_utility``, ``node_visited``,
    ``node_xy`` and ``current_node``; writes ``action`` (``int64 []``).

    Example:
        >>> from tensordict import TensorDict
        >>> td = TensorDict({"action_nodes": torch.tensor([1, 2, 3]),
        ...     "action_mask": torch.tensor([True, True, False]),
        ...     "node_utility": torch.tensor([0.0, 0.0, 5.0, 9.0]),
        ...     "node_visited": torch.tensor([True, False, False, False]),
        ...     "node_xy": torch.tensor([[0.0, 0], [1, 0], [2, 0], [3, 0]]),
        ...     "current_node": torch.tensor([0])}, [])
        >>> int(GreedySlotRule()(td)["action"])  # slot 2 (utility 9) is not valid
        1
    """

    def __call__(self, tensordict: TensorDictBase) -> TensorDictBase:
        nodes, valid = tensordict[K.ACTION_NODES], tensordict[K.ACTION_MASK]
        utility = torch.where(valid, tensordict[K.NODE_UTILITY][nodes], -1.0)
        if bool((utility > 0).any()):
            slot = utility.argmax()
        else:
            xy = tensordict[K.NODE_XY]
            current = tensordict[K.CURRENT_NODE].reshape(())
            away = (xy[nodes] - xy[current]).norm(dim=-1)
            fresh = valid & ~tensordict[K.NODE_VISITED][nodes]
            slot = torch.where(fresh, away, -1.0).argmax() if bool(fresh.any()) \
                else valid.to(torch.int64).argmax()
        tensordict["action"] = slot.to(torch.int64)
        return tensordict


def design_episodes(args: SlotDesignArgs, scenes: list[Scene], design: ChainConfig,
                    rule: str) -> list[dict[str, float]]:
    """One row per episode (:func:`~rasls.training.compare.greedy_episode`) of ``rule`` on the
    chain ``design``."""
    chain = dataclasses.asdict(design)
    world = dataclasses.replace(args.world, episode=dataclasses.replace(
        args.world.episode, max_decision_steps=args.max_steps))
    actor = GreedySlotRule() if rule == "greedy" else None
    rows = []
    for scene in scenes:
        env = rasls.make_env(scene, chain=chain, **dataclasses.asdict(world))
        try:
            rows += [greedy_episode(env, actor, args.max_steps, args.seed + e)
                     for e in range(args.episodes)]
        finally:
            env.close()
    return rows


def summarise(rows: list[dict[str, float]]) -> dict[str, float]:
    """Means over the episodes (and the coverage's standard deviation)."""
    column = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    return {"episodes": len(rows), "coverage_mean": float(column["coverage"].mean()),
            "coverage_std": float(column["coverage"].std()),
            "success_rate": float(column["success"].mean()),
            "steps_mean": float(column["steps"].mean()),
            "time_s_mean": float(column["time_s"].mean()),
            "travel_m_per_decision": float(column["travel_m"].sum() / column["steps"].sum())}


def table_markdown(results: dict[str, dict[str, float]], max_steps: int) -> str:
    lines = [f"| design | rule | episodes | coverage ({max_steps} decisions) | success | "
             "decisions | time (s) | m per decision |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for name, r in results.items():
        design, rule = name.split("/")
        lines.append(f"| {design} | {rule} | {r['episodes']} | {r['coverage_mean']:.3f} ± "
                     f"{r['coverage_std']:.3f} | {r['success_rate']:.0%} | "
                     f"{r['steps_mean']:.1f} | {r['time_s_mean']:.0f} | "
                     f"{r['travel_m_per_decision']:.2f} |")
    return "\n".join(lines) + "\n"


@command(SlotDesignArgs, "rasls.training.slot_designs", __doc__)
def main(args: SlotDesignArgs) -> int:
    try:
        designs = args.designs()
        scenes = resolve_scenes(args.scenes)
    except ValueError as err:
        print(f"rasls.training.slot_designs: {err}", file=sys.stderr)
        return EXIT_USAGE
    results = {f"{name}/{rule}": summarise(design_episodes(args, scenes, design, rule))
               for name, design in designs.items() for rule in RULES}
    write_results(args.out, "slot_designs", results, table_markdown(results, args.max_steps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
