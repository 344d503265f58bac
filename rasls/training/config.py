"""Validated training settings: the Hydra config groups of ``configs/`` as frozen dataclasses.

``TrainSettings.from_dict`` takes the resolved Hydra config (a plain mapping) and refuses an
unknown key or a bad value with a message naming the group and the key, before anything runs.
The ``env.world`` and ``env.chain`` mappings are checked by building the world and chain configs.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import torch

from rasls.config import (
    ConfigError,
    WorldConfig,
    from_mapping,
    is_finite_number,
    require,
    require_int,
    require_positive,
)
from rasls.env.chain import ChainConfig
from rasls.scene.procedural import ProceduralConfig


@dataclass(frozen=True)
class EnvSection:
    train_scenes: str = "procedural"
    """A scene source name or path (see :func:`rasls.scene.resolve.resolve_scenes`)."""
    eval_scenes: str = "val"
    world: dict = field(default_factory=dict)
    chain: dict = field(default_factory=dict)
    procedural: dict = field(default_factory=dict)
    """:class:`rasls.scene.procedural.ProceduralConfig` fields: ``layouts``, ``size_m``,
    ``density``; what ``procedural`` scenes draw."""

    def __post_init__(self) -> None:
        world = self.world_config()  # validates
        self.chain_config()
        self.procedural_config().check_map(world.mapping.map_size_m, "env.procedural")

    def world_config(self) -> WorldConfig:
        return from_mapping(WorldConfig, self.world, "env.world")

    def procedural_config(self) -> ProceduralConfig:
        return ProceduralConfig.from_mapping(self.procedural, "env.procedural")

    def chain_config(self) -> ChainConfig:
        return from_mapping(ChainConfig, self.chain, "env.chain")


@dataclass(frozen=True)
class ModelSection:
    preset: str = "cpu"

    def __post_init__(self) -> None:
        from rasls.models import PRESETS

        require(self.preset in PRESETS, "model", "preset", f"must be one of {sorted(PRESETS)}",
                self.preset)


@dataclass(frozen=True)
class LossSection:
    gamma: float = 0.99
    target_update_tau: float = 0.005
    target_entropy: Any = "auto"
    """``"auto"`` (per sample, from its number of valid actions) or a fixed number."""
    target_entropy_weight: float = 0.5
    alpha_init: float = 0.2
    target_encoder: bool = False
    """Give the target Q heads a moving-average encoder of their own (SAC-AE); by default they
    read the online encoder's next-state features (DrQ-v2), one encoder pass fewer."""

    def __post_init__(self) -> None:
        require_positive(self, "target_update_tau", "target_entropy_weight", "alpha_init")
        require(isinstance(self.target_encoder, bool), "loss", "target_encoder",
                "must be true or false", self.target_encoder)
        require(is_finite_number(self.gamma) and 0 < self.gamma < 1, "loss", "gamma",
                "must lie in (0, 1)", self.gamma)
        require(self.target_update_tau <= 1, "loss", "target_update_tau", "must be <= 1",
                self.target_update_tau)
        require(self.target_entropy == "auto" or is_finite_number(self.target_entropy), "loss",
                "target_entropy", "must be 'auto' or a finite number", self.target_entropy)


@dataclass(frozen=True)
class CollectorSection:
    workers: int = 2
    frames_per_batch: int = 64
    total_frames: int = 2048
    init_random_frames: int = 256
    start_method: str = "spawn"

    def __post_init__(self) -> None:
        require_int(self, 1, "workers", "frames_per_batch", "total_frames")
        require_int(self, 0, "init_random_frames")
        require(self.frames_per_batch % self.workers == 0, "collector", "frames_per_batch",
                f"must be a multiple of collector.workers = {self.workers}",
                self.frames_per_batch)
        require(self.start_method in ("spawn", "fork", "forkserver"), "collector",
                "start_method", "must be spawn, fork or forkserver", self.start_method)


@dataclass(frozen=True)
class OptimSection:
    actor_lr: float = 3e-4
    value_lr: float = 3e-4
    alpha_lr: float = 3e-4
    grad_clip_norm: Any = 10.0
    """Largest gradient L2 norm, per network (each optimiser's own parameters, clipped on its
    own): one number for every network, or a mapping of :attr:`NETWORKS` to numbers; 0 or
    null: no clip."""
    batch_size: int = 64
    updates_per_batch: int = 8
    replay_capacity: int = 50_000
    eval_every_batches: int = 8
    eval_episodes: int = 4
    eval_max_decision_steps: int = 32
    checkpoint_every_batches: int = 8
    keep_checkpoints: int = 2

    NETWORKS = ("actor", "value", "alpha")
    """The optimisers of :func:`rasls.training.loop.make_optimisers`, one clip norm each."""

    def __post_init__(self) -> None:
        require_positive(self, "actor_lr", "value_lr", "alpha_lr")
        clip = self.grad_clip_norm
        if isinstance(clip, dict):
            unknown = sorted(set(clip) - set(self.NETWORKS))
            require(not unknown, "OptimSection", "grad_clip_norm",
                    f"unknown network(s) {unknown}; known: {list(self.NETWORKS)}", clip)
        for name, norm in self.clip_norms().items():
            require(norm is None or (is_finite_number(norm) and norm > 0), "OptimSection",
                    f"grad_clip_norm.{name}", "must be a finite number >= 0 or null", norm)
        require_int(self, 1, "batch_size", "replay_capacity", "eval_episodes",
                     "eval_max_decision_steps", "checkpoint_every_batches", "keep_checkpoints")
        require_int(self, 0, "updates_per_batch", "eval_every_batches")


    def clip_norms(self) -> dict[str, float | None]:
        """The gradient clip norm of each of :attr:`NETWORKS`; ``None``: no clip."""
        clip = self.grad_clip_norm
        norms = clip if isinstance(clip, dict) else dict.fromkeys(self.NETWORKS, clip)
        out: dict[str, float | None] = {}
        for name in self.NETWORKS:
            norm = norms.get(name)
            out[name] = None if norm is None or norm == 0 else norm
        return out


@dataclass(frozen=True)
class LoggerSection:
    tensorboard: Any = "auto"
    """``"auto"`` (when the package is installed), ``True`` or ``False``."""
    progress_bar: bool = True

    def __post_init__(self) -> None:
        require(self.tensorboard in ("auto", True, False), "logger", "tensorboard",
                "must be auto, true or false", self.tensorboard)


SECTIONS = {"env": EnvSection, "model": ModelSection, "loss": LossSection,
            "collector": CollectorSection, "optim": OptimSection, "logger": LoggerSection}


DEVICE = re.compile(r"cpu|auto|cuda(:\d+)?")
"""The values of ``device``."""


def resolve_device(name: str) -> torch.device:
    """The torch device of a ``device`` setting: ``auto`` takes the GPU when there is one."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


@dataclass(frozen=True)
class TrainSettings:
    """Everything ``python -m rasls.train`` reads."""

    experiment_name: str = "default"
    seed: int = 0
    device: str = "cpu"
    """Where the networks, the loss and the updates run: ``cpu``, ``cuda``, ``cuda:N`` or
    ``auto`` (:func:`resolve_device`); the collector workers act on CPU copies."""
    out_root: str = "runs"
    resume: str | None = None
    threads: int = 1
    env: EnvSection = field(default_factory=EnvSection)
    model: ModelSection = field(default_factory=ModelSection)
    loss: LossSection = field(default_factory=LossSection)
    collector: CollectorSection = field(default_factory=CollectorSection)
    optim: OptimSection = field(default_factory=OptimSection)
    logger: LoggerSection = field(default_factory=LoggerSection)

    def __post_init__(self) -> None:
        require_int(self, 0, "seed")
        require_int(self, 1, "threads")
        require(isinstance(self.device, str) and DEVICE.fullmatch(self.device) is not None,
                "TrainSettings", "device", "must be cpu, cuda, cuda:N or auto", self.device)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainSettings:
        values = {k: v for k, v in values.items() if k != "hydra"}
        known = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f"unknown top-level key(s) {unknown}; known: {sorted(known)}")
        kwargs: dict[str, Any] = {}
        for name, value in values.items():
            section = SECTIONS.get(name)
            if section is None:
                kwargs[name] = value
                continue
            if not isinstance(value, dict):
                raise ConfigError(f"{name} = {value!r}: must be a mapping")
            fields = set(section.__dataclass_fields__)
            bad = sorted(set(value) - fields)
            if bad:
                raise ConfigError(f"{name}: unknown key(s) {bad}; known: {sorted(fields)}")
            kwargs[name] = section(**value)
        return cls(**kwargs)
