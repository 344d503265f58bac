"""The RASLS training loop: collect with a multi-process collector, store compact graph
transitions, update the masked discrete SAC loss, evaluate greedily, log and checkpoint.

Everything runs from one :class:`~rasls.training.config.TrainSettings`; ``python -m rasls.train``
builds it from the Hydra config. The loop reads top to bottom like the algorithm:

    for batch in collector:                      # frames from the workers (local or Ray)
        replay.extend(compact(batch))
        for _ in range(updates_per_batch):       # once past the random warm-up
            loss = sac(replay.sample().to(device))
            clip each network's gradients on its own; step the optimisers; soft-update
        copy the learner's actor weights into the CPU policy; collector.update_policy_weights_()
        log; evaluate every few batches; checkpoint every few batches

Devices: the networks, the loss, the optimisers and the updates live on ``settings.device``
(``auto``: the GPU when there is one). The replay storage stays on the CPU (its compression
transform rebuilds neighbour lists with numpy on sampling) and each sampled batch is moved to
the device. The collector workers, the greedy evaluation and the saved policy use a CPU copy of
the actor (``policy``), which receives the learner's actor weights after every update round;
the code path is the same on a CPU-only machine.

Collectors: ``collector.backend=local`` collects with worker processes of a
:class:`~torchrl.collectors.MultiSyncCollector`; ``collector.backend=ray`` with remote
collectors on a Ray cluster (:mod:`rasls.training.ray_collector`, imported only then, so that
this module does not need Ray). Both build their environments with :func:`make_env_factory`
and yield ``[workers, frames]`` batches; nothing else in the loop depends on the backend, and
a resumed run may change it.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import json
import math
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.collectors import BaseCollector, MultiSyncCollector
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType
from torchrl.record.loggers import CSVLogger, Logger
from torchrl.weight_update import SharedMemWeightSyncScheme

import rasls
from rasls.env.chain import node_feature_count, viewpoint_graph
from rasls.losses import SharedTrunkSACLoss
from rasls.models import SharedActorCritic, model_config, probabilistic_actor, save_policy
from rasls.scene.resolve import resolve_scenes
from rasls.training.checkpoint import (
    REPLAY,
    CheckpointError,
    Counters,
    latest_checkpoint,
    load_checkpoint,
    restore_modules,
    save_checkpoint,
    set_rng_state,
)
from rasls.training.compare import greedy_episode
from rasls.training.config import OptimSection, TrainSettings, resolve_device
from rasls.training.replay import (
    bytes_per_transition,
    load_replay,
    make_replay_buffer,
    transition_keys,
)
from rasls.training.run_files import HISTORY_FILE, POLICY_FILE
from rasls.training.start_method import using_start_method

if TYPE_CHECKING:
    from rasls.training.ray_collector import RestartingRayCollector

SEED_STRIDE = 1_000_000_000
"""Collector seeds are ``seed * SEED_STRIDE + frames`` (frames collected so far): a resumed run
gets new worker seeds, and runs of different seeds never share one (the stride exceeds the
frames of any run; at 10 000 frames, seed 0 and seed 1 used to collide)."""
LOG_DIR = "logs"
"""The CSV logger's folder in a run folder (``logs/scalars/<name>.csv``: ``step,value`` rows)."""
RECENT_EPISODES = 20
"""Episodes the progress bar's recent success and coverage average over."""


def make_env_factory(settings: TrainSettings, scenes: str) -> functools.partial:
    """A picklable factory of the standard environment (for spawned collector workers)."""
    return functools.partial(rasls.make_env, scenes, chain=settings.env.chain,
                             procedural=settings.env.procedural,
                             **asdict(settings.env.world))


def episode_stats(batch: TensorDictBase, success_coverage: float) -> list[dict[str, float]]:
    """One row per episode that ended in ``batch`` (any batch shape): final coverage, success
    (coverage of at least ``success_coverage``), decision steps, return."""
    done = batch["next", "done"].reshape(-1)
    if not done.any():
        return []
    ended = batch["next"].reshape(-1)[done]
    columns = {"coverage": ended["coverage"].reshape(-1).tolist(),
               "length": ended["decision_step"].reshape(-1).tolist(),
               "return": ended["episode_reward"].reshape(-1).tolist()}
    return [{"coverage": float(c), "success": float(c >= success_coverage), "length": float(n),
             "return": float(r)}
            for c, n, r in zip(columns["coverage"], columns["length"], columns["return"],
                               strict=True)]


def reward_term_means(batch: TensorDictBase) -> dict[str, float]:
    """Mean per decision step of every reward term and of the total reward in ``batch``."""
    out = {"reward": float(batch["next", "reward"].mean())}
    terms = batch["next"].get("reward_terms", None)
    if terms is not None:
        for name, value in terms.items():
            out[f"reward_{name}"] = float(value.float().mean())
    return out


class EpisodeTermSums:
    """Per-episode sums over decision steps of every reward term ``("next", "reward_terms",
    <name>)``: one running sum per worker (the first dimension of a collected ``[workers,
    frames]`` batch, before it is flattened), carried across batches and reset when the
    worker's episode ends."""

    def __init__(self) -> None:
        self.sums: dict[str, torch.Tensor] = {}

    def update(self, batch: TensorDictBase) -> list[dict[str, float]]:
        """Add a ``[workers, frames]`` batch; one row (term -> sum) per episode that ended in
        it, in step order."""
        terms = batch["next"].get("reward_terms", None)
        if terms is None:
            return []
        workers, frames = batch.shape
        done = batch["next", "done"].reshape(workers, frames)
        values = {name: value.reshape(workers, frames).to(torch.float64)
                  for name, value in terms.items()}
        for name in values:
            self.sums.setdefault(name, torch.zeros(workers, dtype=torch.float64))
        ended: list[dict[str, float]] = []
        for t in range(frames):
            for name, value in values.items():
                self.sums[name] += value[:, t]
            for worker in done[:, t].nonzero().flatten().tolist():
                ended.append({name: float(self.sums[name][worker]) for name in values})
                for name in values:
                    self.sums[name][worker] = 0.0
        return ended

    @staticmethod
    def summary(ended: Sequence[dict[str, float]]) -> dict[str, float]:
        """``episode_reward_<name>_mean`` and ``_std`` (population) across ``ended``."""
        out: dict[str, float] = {}
        for name in ended[0] if ended else ():
            sums = np.array([episode[name] for episode in ended])
            out[f"episode_reward_{name}_mean"] = float(sums.mean())
            out[f"episode_reward_{name}_std"] = float(sums.std())
        return out


def make_optimisers(loss: SharedTrunkSACLoss, optim: OptimSection
                    ) -> dict[str, torch.optim.Optimizer]:
    """One Adam optimiser per trained part of the SAC ``loss`` (the actor's pointer head; the
    shared encoder with the Q heads; the temperature), keyed by :attr:`OptimSection.NETWORKS`
    (the keys of its per-network gradient clip norms)."""
    return {
        "actor": torch.optim.Adam(loss.actor_parameters(), lr=optim.actor_lr),
        "value": torch.optim.Adam(loss.critic_parameters(), lr=optim.value_lr),
        "alpha": torch.optim.Adam([loss.log_alpha], lr=optim.alpha_lr),
    }


def clip_gradients(optimisers: Mapping[str, torch.optim.Optimizer],
                   max_norms: Mapping[str, float | None]) -> dict[str, float]:
    """Clip each optimiser's gradients to its own largest L2 norm (``None``: no clip); returns
    each one's gradient norm before clipping."""
    norms: dict[str, float] = {}
    for name, optimiser in optimisers.items():
        params = [p for group in optimiser.param_groups for p in group["params"]
                  if p.grad is not None]
        max_norm = max_norms[name]
        if max_norm is None:
            norm = torch.nn.utils.get_total_norm([p.grad for p in params])
        else:
            norm = torch.nn.utils.clip_grad_norm_(params, max_norm)
        norms[name] = float(norm)
    return norms


def copy_actor_weights(actor: torch.nn.Module, policy: torch.nn.Module) -> None:
    """Copy the learner's ``actor`` weights (on any device) into the CPU ``policy`` (a copy of
    the same module) in place, so that the collector's weight sync and the evaluation see
    them."""
    TensorDict.from_module(policy).data.update_(TensorDict.from_module(actor).data)


def truncate_scalar_logs(log_dir: Path, frames: int) -> None:
    """Drop the rows of every ``scalars/*.csv`` of a CSV logger's ``log_dir`` logged after
    ``frames`` (a resumed run logs those steps again)."""
    for path in sorted((Path(log_dir) / "scalars").glob("*.csv")):
        lines = path.read_text().splitlines(keepends=True)
        kept = [line for line in lines if (step := _logged_step(line)) is not None
                and step <= frames]
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text("".join(kept))
        tmp.replace(path)


def _logged_step(line: str) -> int | None:
    """The step of a CSV log row ``step,value\n``; ``None`` for a torn (unterminated) row."""
    if not line.endswith("\n"):
        return None
    try:
        return int(line.split(",")[0])
    except ValueError:
        return None


def greedy_evaluation(envs: Sequence[EnvBase], actor: torch.nn.Module, episodes: int,
                      max_steps: int, seed: int) -> dict[str, float]:
    """Mean final coverage, success rate and decision steps of the greedy policy over
    ``episodes`` episodes, episode ``e`` on ``envs[e % len(envs)]`` (one environment per
    evaluation scene) seeded ``seed + e`` (:func:`rasls.training.compare.greedy_episode`)."""
    rows = [greedy_episode(envs[e % len(envs)], actor, max_steps, seed + e)
            for e in range(episodes)]
    return {f"eval_{name}": float(np.mean([r[key] for r in rows]))
            for name, key in (("coverage", "coverage"), ("success", "success"),
                              ("length", "steps"))}


@dataclass
class TrainResult:
    run_dir: Path
    counters: Counters
    history: list[dict[str, float]]
    """One row per collected batch."""
    evaluations: list[dict[str, float]]
    episodes: list[dict[str, float]]
    """One row per finished training episode, in order."""


def _make_loggers(settings: TrainSettings, run_dir: Path) -> list[Logger]:
    loggers: list[Logger] = [CSVLogger(exp_name=LOG_DIR, log_dir=str(run_dir))]
    if settings.logger.tensorboard in ("auto", True):
        try:
            from torchrl.record.loggers import TensorboardLogger

            loggers.append(TensorboardLogger(exp_name="tensorboard", log_dir=str(run_dir)))
        except ImportError:
            if settings.logger.tensorboard is True:
                raise
    return loggers


def _log(loggers: list[Logger], values: dict[str, float], step: int) -> None:
    for logger in loggers:
        for name, value in values.items():
            logger.log_scalar(name, value, step=step)


def train(settings: TrainSettings, run_dir: Path, config_dict: dict[str, Any],
          on_resume: Callable[[Path, Counters], None] | None = None) -> TrainResult:
    """Train from scratch into ``run_dir``, or continue the run there when it holds a checkpoint
    and ``settings.resume`` names it; ``on_resume(checkpoint folder, counters)`` runs once the
    checkpoint is restored, before anything is written."""
    torch.set_num_threads(settings.threads)
    torch.manual_seed(settings.seed)
    device = resolve_device(settings.device)

    success_coverage = settings.env.world.episode.success_coverage
    # The training scenes resolve here, so that a bad source is refused before workers start.
    resolve_scenes(settings.env.train_scenes, procedural=settings.env.procedural)
    num_features = node_feature_count(settings.env.chain)
    graph = viewpoint_graph(settings.env.world, settings.env.chain)  # the replay's neighbours
    k = graph.k
    net = model_config(settings.model.preset)
    network = SharedActorCritic(net, num_features)
    actor = probabilistic_actor(network.actor, k)  # shares the learner's encoder
    policy = copy.deepcopy(actor)  # the CPU copy the workers, the evaluation and the file use
    loss = SharedTrunkSACLoss(
        network, gamma=settings.loss.gamma, gamma_per_second=settings.loss.gamma_per_second,
        target_entropy=settings.loss.target_entropy,
        target_entropy_weight=settings.loss.target_entropy_weight,
        alpha_init=settings.loss.alpha_init, target_encoder=settings.loss.target_encoder
    ).to(device)
    optim = settings.optim
    optimisers = make_optimisers(loss, optim)
    replay = make_replay_buffer(graph, optim.replay_capacity, optim.batch_size)
    counters = Counters()
    history: list[dict[str, float]] = []
    evaluations: list[dict[str, float]] = []
    episodes: list[dict[str, float]] = []
    modules = {"loss": loss, **{f"{name}_optim": o for name, o in optimisers.items()}}

    if settings.resume is not None:
        folder = latest_checkpoint(Path(settings.resume))
        state = load_checkpoint(folder)
        _check_compatible(state["config"], config_dict, folder)
        restore_modules(state, modules, folder)
        try:
            load_replay(replay, folder / REPLAY)
        except Exception as err:  # a damaged file raises many types
            raise CheckpointError(f"{folder / REPLAY}: not a readable replay buffer "
                                  f"({type(err).__name__}: {err})") from err
        counters = Counters(**state["counters"])
        set_rng_state(state["rng"])
        logs = state.get("logs", {})
        history = logs.get("history", [])
        evaluations = logs.get("evaluations", [])
        episodes = logs.get("episodes", [])
        if on_resume is not None:
            on_resume(folder, counters)
        truncate_scalar_logs(run_dir / LOG_DIR, counters.frames)  # steps past it come again
    copy_actor_weights(actor, policy)

    remaining = settings.collector.total_frames - counters.frames
    if remaining <= 0:
        return TrainResult(run_dir, counters, history, evaluations, episodes)
    loggers = _make_loggers(settings, run_dir)
    collector, batches, resources = _make_collector(settings, policy, remaining, counters)
    eval_envs = [make_env_factory(settings, scene)()
                 for scene in resolve_scenes(settings.env.eval_scenes)]
    recent: deque[dict[str, float]] = deque(maxlen=RECENT_EPISODES)
    term_sums = EpisodeTermSums()
    saved_at: int | None = None  # frames of the last checkpoint this run wrote
    progress = _progress_bar(settings, counters)
    keys = transition_keys()
    start = time.perf_counter()
    start_frames = counters.frames
    try:
        for batch in batches:
            ended_terms = term_sums.update(batch)  # [workers, frames]: sums per worker
            batch = batch.reshape(-1)
            counters.frames += batch.numel()
            counters.batches += 1
            ended = episode_stats(batch, success_coverage)
            counters.episodes += len(ended)
            recent.extend(ended)
            episodes.extend({"frames": counters.frames, **e} for e in ended)
            replay.extend(batch.select(*keys))  # the storage copies; compaction makes new keys
            losses = _update(loss, replay, optimisers, settings, counters,
                             device) \
                if counters.frames >= settings.collector.init_random_frames else {}
            copy_actor_weights(actor, policy)
            collector.update_policy_weights_()

            row: dict[str, float] = {"frames": counters.frames, "episodes": counters.episodes,
                                     "updates": counters.updates}
            row.update(reward_term_means(batch))
            row.update(losses)
            if ended:
                for key in ended[0]:
                    row[f"episode_{key}"] = float(np.mean([e[key] for e in ended]))
            row.update(EpisodeTermSums.summary(ended_terms))
            row["frames_per_s"] = (counters.frames - start_frames) / (time.perf_counter() - start)
            if optim.eval_every_batches and counters.batches % optim.eval_every_batches == 0:
                evaluation = greedy_evaluation(eval_envs, policy, optim.eval_episodes,
                                               optim.eval_max_decision_steps,
                                               settings.seed + counters.batches)
                evaluation["frames"] = counters.frames
                evaluations.append(evaluation)
                row.update(evaluation)
            history.append(row)
            _log(loggers, {k: v for k, v in row.items() if k != "frames"}, counters.frames)
            if progress is not None:
                progress.update(batch.numel())
                progress.set_postfix(_postfix(counters, recent))
            if counters.batches % optim.checkpoint_every_batches == 0:
                _checkpoint(run_dir, modules, counters, config_dict, replay,
                            (history, evaluations, episodes), settings)
                saved_at = counters.frames
    finally:
        resources.close()  # the collector, its weight sync, a Ray instance started for the run
        if progress is not None:
            progress.close()
    if saved_at != counters.frames:  # the last periodic checkpoint may already be the final one
        _checkpoint(run_dir, modules, counters, config_dict, replay,
                    (history, evaluations, episodes), settings)
    for env in eval_envs:
        env.close()
    save_policy(run_dir / POLICY_FILE, policy, net, num_features, k,
                asdict(settings.env.chain), asdict(settings.env.world))
    if len(replay):
        (run_dir / "replay_bytes_per_transition.txt").write_text(
            f"{bytes_per_transition(replay):.0f}\n")
    return TrainResult(run_dir, counters, history, evaluations, episodes)


def _check_compatible(saved: dict[str, Any], current: dict[str, Any], where: Path) -> None:
    """Refuse to resume with settings that change the networks or the environment."""
    for section in ("model", "env", "loss"):
        if saved.get(section) != current.get(section):
            raise CheckpointError(
                f"{where}: the checkpoint was trained with {section} = {saved.get(section)!r}, "
                f"this run asks for {current.get(section)!r}; resume with the saved config")


def _make_collector(settings: TrainSettings, policy: torch.nn.Module, remaining: int,
                    counters: Counters
                    ) -> tuple[BaseCollector | RestartingRayCollector, Iterator[TensorDictBase],
                               contextlib.ExitStack]:
    """The collector of ``settings.collector.backend`` for the ``remaining`` frames (rounded up
    to whole batches), its batches, and what to close once the run ends (the collector, its
    weight sync and, with Ray, a Ray instance started for the run), closed here already when
    building fails."""
    c = settings.collector
    total = math.ceil(remaining / c.frames_per_batch) * c.frames_per_batch
    init_random = max(0, c.init_random_frames - counters.frames)
    # Distinct worker seeds that also differ between a run and its resumed continuation.
    seed = settings.seed * SEED_STRIDE + counters.frames
    env_fn = make_env_factory(settings, settings.env.train_scenes)
    resources = contextlib.ExitStack()
    try:
        if c.backend == "ray":
            from rasls.training.ray_collector import RestartingRayCollector, ray_runtime

            resources.enter_context(ray_runtime(c))
            ray_collector = RestartingRayCollector(c, env_fn, policy, total, init_random, seed)
            resources.callback(ray_collector.shutdown)
            return ray_collector, iter(ray_collector), resources
        weight_sync = SharedMemWeightSyncScheme(atomic=True)
        # Shut down with the run, not in __del__: a shutdown during garbage collection can hang.
        resources.callback(weight_sync.shutdown)
        with using_start_method(c.start_method):  # the workers start now
            collector = MultiSyncCollector(
                [env_fn] * c.workers, policy=policy, frames_per_batch=c.frames_per_batch,
                total_frames=total, init_random_frames=init_random,
                exploration_type=ExplorationType.RANDOM, num_threads=settings.threads,
                num_sub_threads=1, cat_results="stack",
                # Atomic: workers act with the weights of the last update_policy_weights_(),
                # never a mix.
                weight_sync_schemes={"policy": weight_sync})
        resources.callback(collector.shutdown)
        collector.set_seed(seed)
        return collector, iter(collector), resources
    except BaseException:
        resources.close()
        raise


def _update(loss: SharedTrunkSACLoss, replay: Any,
            optimisers: dict[str, torch.optim.Optimizer], settings: TrainSettings,
            counters: Counters,
            device: torch.device) -> dict[str, float]:
    """``updates_per_batch`` SAC updates on ``device``, each network's gradients clipped on
    their own; the mean of each logged loss value and gradient norm (before clipping)."""
    sums: dict[str, float] = {}
    n = settings.optim.updates_per_batch
    max_norms = settings.optim.clip_norms()
    for _ in range(n):
        sample = replay.sample().to(device, non_blocking=True)
        out = loss(sample)
        total = out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]
        for optimiser in optimisers.values():
            optimiser.zero_grad()
        total.backward()
        norms = clip_gradients(optimisers, max_norms)
        for optimiser in optimisers.values():
            optimiser.step()
        loss.update_targets(settings.loss.target_update_tau)
        counters.updates += 1
        for key in ("loss_actor", "loss_qvalue", "loss_alpha", "alpha", "entropy"):
            if key in out:
                sums[key] = sums.get(key, 0.0) + float(out[key].detach().mean())
        for name, norm in norms.items():
            sums[f"grad_norm_{name}"] = sums.get(f"grad_norm_{name}", 0.0) + norm
    return {key: value / n for key, value in sums.items()} if n else {}


def _checkpoint(run_dir: Path, modules: dict[str, Any], counters: Counters,
                config: dict[str, Any], replay: Any, logs: tuple[list, list, list],
                settings: TrainSettings) -> None:
    history, evaluations, episodes = logs
    saved = {"history": history, "evaluations": evaluations, "episodes": episodes}
    save_checkpoint(run_dir, modules=modules, counters=counters, config=config,
                    replay_buffer=replay, keep=settings.optim.keep_checkpoints, logs=saved)
    tmp = run_dir / f".{HISTORY_FILE}.tmp"
    tmp.write_text(json.dumps({**saved, "counters": asdict(counters)}))
    tmp.replace(run_dir / HISTORY_FILE)


def _progress_bar(settings: TrainSettings, counters: Counters) -> Any:
    if not settings.logger.progress_bar:
        return None
    from tqdm import tqdm

    return tqdm(total=settings.collector.total_frames, initial=counters.frames, unit="frame",
                dynamic_ncols=True)


def _postfix(counters: Counters, recent: deque) -> dict[str, str]:
    out = {"episodes": str(counters.episodes)}
    if recent:
        out["success"] = f"{np.mean([e['success'] for e in recent]):.0%}"
        out["coverage"] = f"{np.mean([e['coverage'] for e in recent]):.2f}"
    return out
