"""The exploration methods ``rasls.evaluate`` compares, by name, and what each one drives.

Every method drives the same waypoint environment (:class:`rasls.env.RASLSEnv`: the same
simulator, SLAM back end and navigation stack); they differ only in how the next waypoint is
chosen.

- Baselines act on the bare environment's observation (belief, semantic layer, pose):
  ``frontier`` (nearest frontier, :mod:`rasls.baselines.frontier`), ``dude`` (region-by-region
  exploration on a dual-space decomposition, :mod:`rasls.baselines.dude`) and ``random`` (a
  uniformly random reachable known-free cell).
- Learned methods are saved policies (:func:`rasls.models.load_policy`) acting greedily (the
  masked argmax) on the environment wrapped in the transform chain they were trained with:
  ``rasls`` (the full method), ``no_semantics`` (its ablation) and ``ariadne`` (the ARiADNE
  baseline), each the policy of the training experiment of the same name.

A learned method needs a policy file: ``checkpoint=`` names a policy file (when one learned method
is evaluated), a training run folder holding ``policy.pt`` (likewise), or a folder of
``<method>.pt`` files such as the shipped ``policies/``. In such a folder a method without a
``<method>.pt`` may instead have one file per training seed, ``<method>_seed<N>.pt`` (the shipped
``policies/seeds/``): the method is then evaluated with every seed's policy, and its intervals
span the seeds (:mod:`rasls.evaluation.intervals`).
"""

from __future__ import annotations

import dataclasses
import functools
import re
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rasls.config import EpisodeConfig, WorldConfig, from_mapping
from rasls.env.waypoint_env import RASLSEnv
from rasls.evaluation.episodes import Planner
from rasls.scene.model import Scene
from rasls.training.run_files import POLICY_FILE


class MethodError(ValueError):
    """A method cannot be evaluated as asked: no policy file where a learned method needs one, or
    a damaged one (the message names the method and the file). A ``ValueError``, so a command
    line that reports ``ValueError`` as a usage error reports this one too."""


class UnknownMethodError(MethodError):
    """A method name that is not one of :data:`METHODS`."""


def _frontier(env: RASLSEnv, seed: int) -> Planner:
    from rasls.baselines.frontier import NearestFrontierPlanner

    cfg = env.world_config
    return NearestFrontierPlanner(env.grid, robot=cfg.robot, navigation=cfg.navigation)


def _dude(env: RASLSEnv, seed: int) -> Planner:
    from rasls.baselines.dude import DudePlanner

    cfg = env.world_config
    return DudePlanner(env.grid, robot=cfg.robot, navigation=cfg.navigation)


def _random(env: RASLSEnv, seed: int) -> Planner:
    from rasls.baselines.random_waypoint import RandomWaypointPlanner

    cfg = env.world_config
    return RandomWaypointPlanner(env.grid, rng=np.random.default_rng(seed), robot=cfg.robot,
                                 navigation=cfg.navigation)


BASELINES: dict[str, Callable[[RASLSEnv, int], Planner]] = {
    "frontier": _frontier, "dude": _dude, "random": _random,
}
"""Planner factories of the baselines: ``(environment, episode seed) -> planner``."""

LEARNED: tuple[str, ...] = ("rasls", "no_semantics", "ariadne")
"""Methods that are saved policies (one per training experiment of the same name)."""

METHODS: tuple[str, ...] = (*BASELINES, *LEARNED)

WORLD_KEYS_SET_BY_EVALUATION = ("episode", "slam")
"""World settings the evaluation fixes for every method alike (the episode budget and the SLAM
back end); a policy trained with other world overrides is evaluated in the evaluation's world,
with a warning."""


SEED_POLICY = re.compile(r"(?P<method>.+)_seed(?P<seed>\d+)\.pt")
"""File name of one training seed's policy of a learned method: ``<method>_seed<N>.pt``."""


@dataclass(frozen=True)
class Method:
    """One method to evaluate: its name and, for a learned method, its policy file and, when the
    method is evaluated over several training seeds, which one this is (``policy``)."""

    name: str
    checkpoint: Path | None = None
    policy: str = ""
    """The policy's label among the method's (``seed2``); ``""`` for a baseline or one policy."""

    def __post_init__(self) -> None:
        if self.name not in METHODS:
            raise UnknownMethodError(f"unknown method {self.name!r}; known: {', '.join(METHODS)}")
        if self.learned and self.checkpoint is None:
            raise MethodError(f"method {self.name!r} is a learned policy and needs a checkpoint "
                             f"(checkpoint=<{self.name}.pt, a run folder or a folder holding "
                             f"{self.name}.pt>)")

    @property
    def label(self) -> str:
        """The method's name, with its policy's label when it has one (``rasls_seed2``)."""
        return f"{self.name}_{self.policy}" if self.policy else self.name

    @property
    def learned(self) -> bool:
        return self.name in LEARNED

    def make_env(self, scene: Scene, config: WorldConfig) -> EnvBase:
        """The environment the method acts on: the bare waypoint environment for a baseline,
        wrapped in the policy's own transform chain for a learned method."""
        env = RASLSEnv(scene, config)
        if not self.learned:
            return env
        from rasls.env.chain import ChainConfig, transformed_env

        _, meta = load_checkpoint(self.checkpoint)
        return transformed_env(env, from_mapping(ChainConfig, meta["chain"],
                                                 f"{self.checkpoint}: chain"))

    def make_planner(self, env: EnvBase, seed: int) -> Planner:
        """A fresh planner for one episode seeded ``seed`` on ``env`` (from :meth:`make_env`)."""
        if not self.learned:
            return BASELINES[self.name](env, seed)
        actor, _ = load_checkpoint(self.checkpoint)
        return GreedyPolicy(actor)


class GreedyPolicy:
    """A saved actor acting greedily: the masked argmax of its logits, without gradients."""

    def __init__(self, actor: torch.nn.Module) -> None:
        self.actor = actor.eval()

    def __call__(self, tensordict: TensorDictBase) -> TensorDictBase:
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            return self.actor(tensordict)


@functools.lru_cache(maxsize=8)
def load_checkpoint(path: Path) -> tuple[torch.nn.Module, dict[str, Any]]:
    """The actor and metadata of the policy file ``path`` (loaded once per process).

    Raises:
        ValueError: the file is damaged or not a policy file (the message names it).
    """
    from rasls.models import load_policy

    return load_policy(path)


def check_slot_design(name: str, path: Path, chain: dict[str, Any], slots: str) -> None:
    """Refuse a policy file whose chain has another decision-slot design than ``slots`` (a
    name of :func:`~rasls.env.chain.chain_designs`; ``"any"`` accepts every design).

    Raises:
        MethodError: the designs differ (the message names both).
    """
    if slots == "any":
        return
    from rasls.env.chain import describe_slot_design, named_slot_design, slot_design

    expected, trained = named_slot_design(slots), slot_design(chain)
    if trained != expected:
        raise MethodError(
            f"method {name!r}: {path} was trained with the chain {trained} "
            f"({describe_slot_design(trained)}), but this evaluation's slots={slots} chain is "
            f"{expected} ({describe_slot_design(expected)}); evaluate it with the slots it was "
            "trained on (slots=<design> or slots=any) or train it on this one")


def resolve_checkpoints(methods: Sequence[str], checkpoint: str,
                        slots: str = "any", world: WorldConfig | None = None) -> list[Method]:
    """The methods named in ``methods`` with the policy files of the learned ones.

    ``checkpoint`` is ``""`` (no learned method may be asked for), a policy file or a training
    run folder holding ``policy.pt`` (exactly one learned method), or a folder of
    ``<method>.pt`` files or, for a method without one, ``<method>_seed<N>.pt`` files (one
    :class:`Method` per seed, in seed order, labelled ``seed<N>``). Every file is opened here,
    so a missing or damaged one, or one trained on another decision-slot design than ``slots``
    (:func:`check_slot_design`), is refused before any episode runs; one trained in another
    world than ``world`` (default :class:`~rasls.config.WorldConfig`) is accepted with a warning
    that names the settings that differ (:func:`world_differences`).

    Raises:
        UnknownMethodError: an unknown method, or none.
        MethodError: a learned method without a usable policy file (the message says which file
            is missing or damaged), or with another slot design (the message names both).
    """
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise UnknownMethodError(f"unknown or no method(s) {unknown}; known: {', '.join(METHODS)}")
    learned = [m for m in methods if m in LEARNED]
    files: dict[str, dict[str, Path]] = {}  # method -> policy label -> file
    if learned:
        if not checkpoint:
            raise MethodError(f"learned method(s) {learned} need checkpoint=<policy file, run "
                             "folder, or folder of <method>.pt files>")
        root = Path(checkpoint)
        if not root.exists():
            raise MethodError(f"checkpoint={checkpoint}: no such file or folder")
        if root.is_file() or (root / POLICY_FILE).is_file():
            if len(learned) > 1:
                raise MethodError(f"checkpoint={checkpoint} is one policy, but {len(learned)} "
                                 f"learned methods {learned} were asked for: give a folder "
                                 "holding " + ", ".join(f"{m}.pt" for m in learned))
            files[learned[0]] = {"": root if root.is_file() else root / POLICY_FILE}
        else:
            files = {name: _policies_in(root, name) for name in learned}
        for name, policies in files.items():
            for path in policies.values():
                try:
                    _, meta = load_checkpoint(path)
                except ValueError as err:
                    raise MethodError(f"method {name!r}: {err}") from err
                check_slot_design(name, path, meta["chain"], slots)
                _warn_about_world(name, path, meta["world"], world or WorldConfig())
                _warn_about_budget(name, path, meta, world or WorldConfig())
    return [Method(m, path, label) for m in methods
            for label, path in files.get(m, {"": None}).items()]


def _policies_in(folder: Path, name: str) -> dict[str, Path]:
    """``name``'s policy files in ``folder``: ``<name>.pt``, else every ``<name>_seed<N>.pt``."""
    single = folder / f"{name}.pt"
    if single.is_file():
        return {"": single}
    seeds = sorted((int(match["seed"]), path) for path in folder.iterdir()
                   if (match := SEED_POLICY.fullmatch(path.name)) and match["method"] == name)
    if not seeds:
        raise MethodError(f"method {name!r} needs the checkpoint {single}, which does not "
                         f"exist (nor does any {name}_seed<N>.pt beside it)")
    return {f"seed{seed}": path for seed, path in seeds}


def world_differences(trained: Mapping[str, Any], world: WorldConfig) -> list[str]:
    """The settings of a policy's training world (its file's ``world``: sections of
    :class:`~rasls.config.WorldConfig` as mappings) that differ from ``world``, as
    ``"section.key: trained value, here value"``, leaving out the sections the evaluation sets
    for every method (:data:`WORLD_KEYS_SET_BY_EVALUATION`) and sections ``world`` lacks.

    Example:
        >>> world_differences({"lidar": {"max_range_m": 5.0, "num_beams": 360},
        ...                    "slam": {"backend": "oracle"}}, WorldConfig())
        ['lidar.max_range_m: 5.0 in training, 3.5 here']
    """
    here = dataclasses.asdict(world)
    differences = []
    for section in sorted(set(trained) - set(WORLD_KEYS_SET_BY_EVALUATION)):
        values = trained[section]
        if section not in here or not isinstance(values, Mapping):
            continue
        for key in sorted(values):
            ours = here[section].get(key)
            if _plain(values[key]) != _plain(ours):
                differences.append(f"{section}.{key}: {values[key]!r} in training, "
                                   f"{ours!r} here")
    return differences


def _plain(value: Any) -> Any:
    """``value`` with tuples as lists, so that a recorded list and a config tuple compare equal
    (world sections hold numbers, strings and flat sequences only)."""
    return list(value) if isinstance(value, tuple) else value


def _warn_about_world(name: str, path: Path, trained: Mapping[str, Any],
                      world: WorldConfig) -> None:
    differences = world_differences(trained, world)
    if differences:
        warnings.warn(f"method {name!r}: {path} was trained in another world than this "
                      f"evaluation's, which every method runs in: {'; '.join(differences)}",
                      stacklevel=3)


def trained_budget_steps(trained: Mapping[str, Any]) -> int:
    """The decision budget of a policy's training world (its file's ``world``; the default
    episode's where the file does not record one)."""
    episode = trained.get("episode")
    recorded = episode.get("max_decision_steps") if isinstance(episode, Mapping) else None
    return EpisodeConfig().max_decision_steps if recorded is None else int(recorded)


def _warn_about_budget(name: str, path: Path, meta: Mapping[str, Any],
                       world: WorldConfig) -> None:
    """A policy that observes the decisions left reads them as a share of its training budget;
    under another budget the same share means another number of decisions."""
    if not meta["chain"].get("budget_feature"):
        return
    trained = trained_budget_steps(meta["world"])
    here = world.episode.max_decision_steps
    if trained != here:
        warnings.warn(f"method {name!r}: {path} sees the decisions left as a share of the "
                      f"{trained}-decision budget it was trained with; this evaluation allows "
                      f"{here}, so the feature starts at 1 with {here} decisions left",
                      stacklevel=3)
