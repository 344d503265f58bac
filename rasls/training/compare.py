"""``python -m rasls.training.compare``: trained policies against a random-neighbour policy on
the same scenes and seeds, in the standard environment each policy was trained with.

    python -m rasls.training.compare "policies=[policies/rasls.pt,policies/ariadne.pt]" \\
        scenes=val episodes=3 max_steps=32 seed=0 out=runs/compare

``--help`` lists the keys.

Every method runs ``episodes`` episodes on each scene, episode ``e`` of a scene seeded
``seed + e`` for all methods. The greedy action of a policy is its masked argmax; the random
neighbour picks uniformly among the valid slots (``ActionMask``). Writes ``compare.json`` and
``compare.md`` (mean and standard deviation of the final coverage, success rate and decision
steps) and prints the table.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

import rasls
from rasls.config import WorldConfig, from_mapping, require, require_int
from rasls.models import load_policy
from rasls.scene import Scene
from rasls.scene.resolve import resolve_scenes
from rasls.structured import EXIT_USAGE, command

RANDOM = "random_neighbour"


@dataclass
class CompareArgs:
    """The keys of ``python -m rasls.training.compare``."""

    policies: list[str] = field(default_factory=list)
    """Policy files (``policy.pt`` of a run, or ``policies/<method>.pt``)."""
    scenes: str = "val"
    """Scenes: an embedded split, test, maps, a scene file or folder."""
    episodes: int = 3
    """Episodes per scene; episode e of a scene is seeded seed + e for every method."""
    max_steps: int = 32
    """Decision budget per episode."""
    seed: int = 0
    """Seed of the first episode of every scene."""
    out: str = ""
    """Folder for compare.json and compare.md (empty: print the table only)."""
    random: bool = True
    """Also run a random-neighbour policy (in the first policy's environment)."""

    def __post_init__(self) -> None:
        require_int(self, 1, "episodes", "max_steps")
        require_int(self, 0, "seed")
        require(bool(self.policies) or self.random, "CompareArgs", "policies",
                "nothing to compare: give policies=[...] or random=true", self.policies)


def greedy_episode(env: EnvBase, actor: torch.nn.Module | None, max_steps: int,
                   seed: int) -> dict[str, float]:
    """One episode of at most ``max_steps`` decisions, seeded ``seed``: the masked argmax of
    ``actor``, or random valid slots when ``None``. Final coverage, success (the environment's
    ``episode.success_coverage``), decision steps, simulated time and metres driven."""
    env.set_seed(seed)
    if actor is None:  # random slots come from torch's global stream; a greedy actor draws none
        torch.manual_seed(seed)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        rollout = env.rollout(max_steps, actor, break_when_any_done=True)
    last = rollout[-1]["next"]
    coverage = float(last["coverage"])
    threshold = env.base_env.world_config.episode.success_coverage
    return {"coverage": coverage, "success": float(coverage >= threshold),
            "steps": float(rollout.shape[0]), "time_s": float(last["episode_time_s"]),
            "travel_m": float(last["episode_travel_m"])}


def run_method(scene: Scene, actor: torch.nn.Module | None, chain: dict[str, Any],
               world: dict[str, Any], episodes: int, max_steps: int,
               seed: int) -> list[dict[str, float]]:
    """``episodes`` greedy episodes of ``actor`` (random valid slots when ``None``) on
    ``scene`` in the world the policy was trained in (``world`` overrides), episode ``e`` seeded
    ``seed + e``; one row per episode."""
    config = from_mapping(WorldConfig, world)
    config.episode = dataclasses.replace(config.episode, max_decision_steps=max_steps)
    env = rasls.make_env(scene, chain=chain, **dataclasses.asdict(config))
    try:
        return [greedy_episode(env, actor, max_steps, seed + e) for e in range(episodes)]
    finally:
        env.close()


def method_names(paths: Sequence[Path]) -> dict[str, Path]:
    """Each policy file under a name of its own: its stem (``policies/rasls.pt`` -> ``rasls``),
    or ``<folder>/<stem>`` where stems repeat (two runs' ``policy.pt``).

    Example:
        >>> list(method_names([Path("a/policy.pt"), Path("b/policy.pt"), Path("p/rasls.pt")]))
        ['a/policy', 'b/policy', 'rasls']
    """
    stems = [p.stem for p in paths]
    return {(f"{p.parent.name}/{p.stem}" if stems.count(p.stem) > 1 else p.stem): p
            for p in paths}


def compare(policies: dict[str, Path], scenes: list[Scene], episodes: int, max_steps: int,
            seed: int, include_random: bool) -> dict[str, dict]:
    methods: dict[str, tuple[torch.nn.Module | None, dict[str, Any], dict[str, Any]]] = {}
    for name, path in policies.items():
        actor, meta = load_policy(path)
        methods[name] = (actor.eval(), meta["chain"], meta["world"])
    if include_random:  # in the first policy's environment
        _, chain, world = next(iter(methods.values()), (None, {}, {}))
        methods[RANDOM] = (None, chain, world)
    results: dict[str, dict] = {}
    for name, (actor, chain, world) in methods.items():
        rows = [row for scene in scenes
                for row in run_method(scene, actor, chain, world, episodes, max_steps, seed)]
        coverage = np.array([r["coverage"] for r in rows])
        steps = np.array([r["steps"] for r in rows])
        results[name] = {"episodes": len(rows),
                         "coverage": {"mean": float(coverage.mean()), "std": float(coverage.std())},
                         "success_rate": float(np.mean([r["success"] for r in rows])),
                         "steps": {"mean": float(steps.mean()), "std": float(steps.std())},
                         "time_s_mean": float(np.mean([r["time_s"] for r in rows]))}
    return results


def table_markdown(results: dict[str, dict], max_steps: int) -> str:
    lines = [f"| method | episodes | final coverage ({max_steps} steps) | success | steps | "
             "time (s) |", "|---|---:|---:|---:|---:|---:|"]
    for name, r in results.items():
        lines.append(f"| {name} | {r['episodes']} | {r['coverage']['mean']:.3f} ± "
                     f"{r['coverage']['std']:.3f} | {r['success_rate']:.0%} | "
                     f"{r['steps']['mean']:.1f} | {r['time_s_mean']:.0f} |")
    return "\n".join(lines) + "\n"


def write_results(out: str, stem: str, results: dict, table: str) -> None:
    """Print ``table`` and, when ``out`` names a folder, write ``<stem>.json`` (``results``)
    and ``<stem>.md`` (``table``) into it."""
    if out:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{stem}.json").write_text(json.dumps(results, indent=2) + "\n")
        (folder / f"{stem}.md").write_text(table)
    print(table, end="")


@command(CompareArgs, "rasls.training.compare", __doc__)
def main(args: CompareArgs) -> int:
    try:
        policies = method_names([Path(p) for p in args.policies])
        for path in policies.values():
            if not path.is_file():
                raise ValueError(f"policies: {path}: no such file")
        scenes = resolve_scenes(args.scenes)
        results = compare(policies, scenes, args.episodes, args.max_steps, args.seed,
                          args.random)
    except ValueError as err:
        print(f"rasls.training.compare: {err}", file=sys.stderr)
        return EXIT_USAGE
    write_results(args.out, "compare", results, table_markdown(results, args.max_steps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
