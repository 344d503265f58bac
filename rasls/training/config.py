"""Validated training settings: the Hydra config groups of ``configs/`` as structured configs.

:class:`TrainSettings` is the schema of ``python -m rasls.train``: it is registered in Hydra's
``ConfigStore`` (:func:`register_schema`), so composing the YAML groups already refuses an unknown
key or a value of the wrong type, and :func:`settings_from` builds it from the composed (or a
saved) config, refusing a value out of range with a message naming the key as a command line
spells it (``optim.batch_size``), before anything runs.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from rasls.config import (
    WORLD_PROFILES,
    ChainConfig,
    ConfigError,
    WorldConfig,
    is_finite_number,
    require,
    require_int,
    require_positive,
    world_profile,
)
from rasls.ray_extra import RuntimeEnv, require_ray
from rasls.scene.procedural import ProceduralConfig

if TYPE_CHECKING:
    import torch


@dataclass
class EnvSection:
    train_scenes: str = "procedural"
    """A scene source name or path (see rasls.scene.resolve.resolve_scenes)."""
    eval_scenes: str = "val"
    """The scenes of the greedy evaluation during training."""
    world: WorldConfig = field(default_factory=WorldConfig)
    chain: ChainConfig = field(default_factory=ChainConfig)
    procedural: ProceduralConfig = field(default_factory=ProceduralConfig)

    def __post_init__(self) -> None:
        try:
            self.procedural.check_map(self.world.mapping.map_size_m)
        except ConfigError as err:
            raise err.under("procedural") from None


@dataclass
class ModelSection:
    preset: str = "cpu"

    def __post_init__(self) -> None:
        from rasls.models.config import PRESETS

        require(self.preset in PRESETS, "model", "preset", f"must be one of {sorted(PRESETS)}",
                self.preset)


@dataclass
class LossSection:
    gamma: float = 0.99
    """Discount per decision (the paper's)."""
    gamma_per_second: float | None = None
    """When set, the discount per simulated second of a decision's drive instead of ``gamma``
    (``gamma_per_second ** elapsed_s``, a semi-Markov discount): a view reached sooner is worth
    more. ``None``: per decision."""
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
        require(self.gamma_per_second is None or (is_finite_number(self.gamma_per_second)
                                                   and 0 < self.gamma_per_second < 1),
                "loss", "gamma_per_second", "must be null or lie in (0, 1)",
                self.gamma_per_second)
        require(self.target_update_tau <= 1, "loss", "target_update_tau", "must be <= 1",
                self.target_update_tau)
        require(self.target_entropy == "auto" or is_finite_number(self.target_entropy), "loss",
                "target_entropy", "must be 'auto' or a finite number", self.target_entropy)


COLLECTOR_BACKENDS = ("local", "ray")
"""The values of ``collector.backend``."""


@dataclass
class RaySection:
    """Where the Ray collectors of ``collector.backend=ray`` run and what each one reserves."""

    address: str = ""
    """``""``: start a local Ray instance for the command (stopped when it ends); ``auto``: join
    the cluster that ``ray start`` started on this machine; ``host:port`` or
    ``ray://host:port``: join the cluster at that address. A process that has already called
    ``ray.init`` uses its own Ray instance whatever the address."""
    num_cpus_per_collector: float = 1.0
    """CPUs that each remote collector reserves on the cluster (it runs one environment)."""
    memory_mb_per_collector: int = 2048
    """Memory (MiB) that each remote collector reserves on the cluster."""
    connect_timeout_s: float = 20.0
    """Longest wait to reach the cluster at ``address``; past it the run stops, naming it."""
    max_restarts: int = 2
    """Times the remote collectors are rebuilt when one dies (its process killed, its node
    lost) before the run stops naming it; 0 stops at the first loss."""
    runtime_env: RuntimeEnv = field(default_factory=RuntimeEnv)
    """Ray's ``runtime_env`` for the collectors, so that nodes without this package get its
    code: ``runtime_env.working_dir=.`` ships the current folder,
    ``runtime_env.py_modules=[rasls]`` the package (empty: the nodes have the package
    installed). Ignored when Ray is already initialised in the process."""

    def __post_init__(self) -> None:
        require(isinstance(self.address, str), "ray", "address",
                "must be '', auto, host:port or ray://host:port", self.address)
        require_positive(self, "num_cpus_per_collector", "connect_timeout_s")
        require_int(self, 1, "memory_mb_per_collector")
        require_int(self, 0, "max_restarts")


@dataclass
class CollectorSection:
    workers: int = 2
    """Environments collecting in parallel: worker processes of a ``MultiSyncCollector``
    (``backend=local``) or remote collectors of a ``RayCollector`` (``backend=ray``)."""
    frames_per_batch: int = 64
    total_frames: int = 2048
    init_random_frames: int = 256
    start_method: str = "spawn"
    """Start method of the local worker processes (unused by ``backend=ray``)."""
    backend: str = "local"
    """``local``: worker processes on this machine; ``ray``: remote collectors on a Ray
    cluster (:class:`RaySection`)."""
    ray: RaySection = field(default_factory=RaySection)

    def __post_init__(self) -> None:
        require(self.backend in COLLECTOR_BACKENDS, "collector", "backend",
                f"must be one of {list(COLLECTOR_BACKENDS)}", self.backend)
        if self.backend == "ray":
            require_ray("collector", "backend", self.backend)
        require_int(self, 1, "workers", "frames_per_batch", "total_frames")
        require_int(self, 0, "init_random_frames")
        require(self.frames_per_batch % self.workers == 0, "collector", "frames_per_batch",
                f"must be a multiple of collector.workers = {self.workers}",
                self.frames_per_batch)
        require(self.start_method in ("spawn", "fork", "forkserver"), "collector",
                "start_method", "must be spawn, fork or forkserver", self.start_method)


@dataclass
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


@dataclass
class LoggerSection:
    tensorboard: Any = "auto"
    """``"auto"`` (when the package is installed), ``True`` or ``False``."""
    progress_bar: bool = True

    def __post_init__(self) -> None:
        require(self.tensorboard in ("auto", True, False), "logger", "tensorboard",
                "must be auto, true or false", self.tensorboard)


DEVICE = re.compile(r"cpu|auto|cuda(:\d+)?")
"""The values of ``device``."""


def resolve_device(name: str) -> torch.device:
    """The torch device of a ``device`` setting: ``auto`` takes the GPU when there is one."""
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


@dataclass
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


SCHEMA_NAME = "rasls_train_schema"
"""The name :class:`TrainSettings` is stored under in Hydra's ``ConfigStore``."""


WORLD_PROFILE_GROUP = "world"
"""The Hydra config group of the sensing profiles (``python -m rasls.train world=clean``); its
options are :data:`rasls.config.WORLD_PROFILES`, placed at ``env.world``."""


def register_schema() -> None:
    """Store :class:`TrainSettings` in Hydra's ``ConfigStore`` (the first entry of
    ``configs/config.yaml``'s defaults list), so that composition type-checks every key, and the
    sensing profiles as the options of config group :data:`WORLD_PROFILE_GROUP` (package
    ``env.world``): the defaults list selects ``realistic``, and ``env.world.*`` overrides apply
    after the chosen profile."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    store.store(name=SCHEMA_NAME, node=TrainSettings)
    for name in WORLD_PROFILES:
        store.store(group=WORLD_PROFILE_GROUP, name=name, node=world_profile(name),
                    package="env.world")


def settings_from(config: Mapping[str, Any]) -> TrainSettings:
    """:class:`TrainSettings` from a composed or saved config (Hydra's own ``hydra`` key is
    ignored; keys a saved config lacks take their defaults).

    Raises:
        ConfigError: an unknown key, a wrong type or a value out of range, named by its dotted
            key.
    """
    from rasls.structured import build

    return build(TrainSettings, {k: v for k, v in config.items() if k != "hydra"})
