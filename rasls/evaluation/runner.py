"""Run evaluation episodes, in worker processes, on Ray actors or in this one, and write the
results.

Every ``(method, scene, episode)`` is one task; episode ``e`` of every scene is seeded
``seed + e`` for every method, so all methods meet the same sensor and odometry noise streams.
Rows go into ``episodes.csv`` as episodes finish (a partial run leaves a valid file); the
summary, the table and the plots are written at the end from the rows in task order.
"""

from __future__ import annotations

import contextlib
import csv
import json
import multiprocessing
import shutil
import sys
import traceback
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from torchrl.envs import EnvBase
from tqdm import tqdm

from rasls.config import WorldConfig
from rasls.evaluation.animation import EpisodeRecorder, episode_title, write_episode_animations
from rasls.evaluation.episodes import EPISODES_FILE, EpisodeRecord, bare_env, run_episode
from rasls.evaluation.methods import Method
from rasls.evaluation.paired import (
    PAIRED_REFERENCE,
    paired_comparison,
    pairs_with_reference,
    write_paired,
)
from rasls.evaluation.summary import plot_coverage, summarise, table_markdown
from rasls.ray_extra import RayTarget
from rasls.scene.model import Scene

SUMMARY_FILE = "summary.json"
TABLE_FILE = "table.md"
COVERAGE_PLOT = "coverage.png"
RUN_FILE = "run.json"
"""What was evaluated: methods and their policy files, scenes, episodes, seed, SLAM back end."""


TRAJECTORY_FOLDER = "trajectories"
"""Every episode of the first scene drawn, one PNG per method and episode."""


def trajectory_plot_name(method: str) -> str:
    return f"trajectory_{method}.png"


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to run; ``render_png`` draws it (trajectory and decision points) when set,
    ``animate`` records its animation frames."""

    method: Method
    scene: Scene
    episode: int
    seed: int
    render_png: Path | None = None
    animate: bool = False


def episode_tasks(methods: Sequence[Method], scenes: Sequence[Scene], episodes: int, seed: int,
                  out: Path, animations: bool = True) -> list[EpisodeTask]:
    """Scene by scene, episode by episode, every method in turn (so a partial run has rows of
    every method); every episode of the first scene is drawn (:func:`pick_trajectory_plots`)
    and, with ``animations``, recorded for its animation."""
    return [EpisodeTask(method, scene, e, seed + e,
                        out / TRAJECTORY_FOLDER / f"{method.label}_{scene.name}_{e}.png"
                        if scene is scenes[0] else None, animate=animations and scene is scenes[0])
            for scene in scenes for e in range(episodes) for method in methods]


def fig6_episodes(tasks: Sequence[EpisodeTask], records: Sequence[EpisodeRecord],
                  ) -> dict[str, tuple[EpisodeTask, EpisodeRecord]]:
    """Per method, its first successful drawn episode (on the first scene, as the paper's
    Fig. 6 shows successful explorations), or its first drawn episode when none succeeded."""
    by_key = {record_key(r): r for r in records}
    chosen: dict[str, tuple[EpisodeTask, EpisodeRecord]] = {}
    for task in tasks:  # in episode order
        record = by_key.get(task_key(task))
        if task.render_png is None or record is None:
            continue
        name = task.method.name
        if name not in chosen or (record.success and not chosen[name][1].success):
            chosen[name] = (task, record)
    return chosen


def pick_trajectory_plots(tasks: Sequence[EpisodeTask], records: Sequence[EpisodeRecord],
                          out: Path) -> dict[str, Path]:
    """Copy, per method, the drawing of its :func:`fig6_episodes` episode to
    ``trajectory_<method>.png``; returns the chosen drawings."""
    chosen = {name: task.render_png for name, (task, _) in fig6_episodes(tasks, records).items()
              if task.render_png is not None and task.render_png.is_file()}
    for name, png in chosen.items():
        shutil.copyfile(png, out / trajectory_plot_name(name))
    return chosen


class _EnvCache:
    """The last few environments of a process, by method and scene (building one loads the
    scene into pybullet, so consecutive episodes of a method on a scene reuse it)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._envs: OrderedDict[tuple, EnvBase] = OrderedDict()

    def get(self, method: Method, scene: Scene, config: WorldConfig) -> EnvBase:
        key = (method, scene)  # by value: a worker receives each task's scene as a new copy
        if key in self._envs:
            self._envs.move_to_end(key)
            return self._envs[key]
        while len(self._envs) >= self.size:
            _, old = self._envs.popitem(last=False)
            old.close()
        env = self._envs[key] = method.make_env(scene, config)
        return env

    def close(self) -> None:
        while self._envs:
            self._envs.popitem()[1].close()


_CACHE: _EnvCache | None = None
_CONFIG: WorldConfig | None = None


def init_worker(config: WorldConfig, cache_size: int) -> None:
    """Set up this process to run episodes of ``config`` (a worker process, a Ray actor or the
    command's own process), keeping up to ``cache_size`` environments."""
    global _CACHE, _CONFIG
    torch.set_num_threads(1)
    _CACHE, _CONFIG = _EnvCache(cache_size), config


def run_task(task: EpisodeTask) -> EpisodeRecord:
    """Run one episode in a process set up by :func:`init_worker` (drawing and recording it
    when the task asks)."""
    assert _CACHE is not None and _CONFIG is not None, "worker not initialised"
    env = _CACHE.get(task.method, task.scene, _CONFIG)
    planner = task.method.make_planner(env, task.seed)
    recorder = EpisodeRecorder(env) if task.animate else None
    record = run_episode(env, planner, task.method.name, task.episode, task.seed,
                         observer=recorder, policy=task.method.policy)
    if task.render_png is not None:
        bare_env(env).render_episode(task.render_png, episode_title(record))
    if recorder is not None:
        record = replace(record, frames=recorder.frames(episode_title(record)))
    return record


class EpisodeFailed(RuntimeError):
    """An episode raised; the message names the task and carries the worker's traceback."""


def _describe(task: EpisodeTask) -> str:
    return (f"{task.method.label} on {task.scene.name}, episode {task.episode} "
            f"(seed {task.seed})")


def _in_process(tasks: Sequence[EpisodeTask], config: WorldConfig,
                cache_size: int) -> Iterator[tuple[EpisodeTask, EpisodeRecord | str]]:
    init_worker(config, cache_size)
    assert _CACHE is not None
    try:
        for task in tasks:
            try:
                yield task, run_task(task)
            except Exception:  # reported with the task; the other episodes go on
                yield task, traceback.format_exc()
    finally:
        _CACHE.close()


def _in_workers(tasks: Sequence[EpisodeTask], config: WorldConfig, workers: int,
                cache_size: int) -> Iterator[tuple[EpisodeTask, EpisodeRecord | str]]:
    # spawn, not fork: the parent holds pybullet clients and torch threads.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=init_worker,
                             initargs=(config, cache_size)) as pool:
        pending: dict[Future, EpisodeTask] = {pool.submit(run_task, t): t for t in tasks}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    task = pending.pop(future)
                    err = future.exception()
                    yield task, (future.result() if err is None else
                                 "".join(traceback.format_exception(err)))
        finally:
            for future in pending:
                future.cancel()


def evaluate(scenes: Sequence[Scene], methods: Sequence[Method], episodes: int, seed: int,
             out: Path, config: WorldConfig, workers: int = 0,
             progress: bool = True, animations: bool = True,
             ray_target: RayTarget | None = None) -> dict[str, dict]:
    """Run every method for ``episodes`` episodes on each scene and write the outputs.

    Args:
        workers: worker processes (``0`` runs the episodes in this process), or with
            ``ray_target`` Ray actors.
        animations: also write, per method, the animation of its Fig. 6 episode
            (:mod:`rasls.evaluation.animation`).
        ray_target: run the episodes on ``workers`` actors of this Ray cluster
            (:mod:`rasls.evaluation.ray_backend`; needs the ``ray`` extra).

    Returns:
        The summary (``summary.json``), per method in the order given.

    Raises:
        EpisodeFailed: after all other episodes ran and their results were written, when an
            episode raised.
        rasls.ray_cluster.RayClusterError: with ``ray_target``, before anything is written,
            when the cluster cannot be reached or cannot host ``workers`` workers.
    """
    with contextlib.ExitStack() as cluster:
        if ray_target is not None:
            from rasls.evaluation.ray_backend import ray_evaluation

            cluster.enter_context(ray_evaluation(ray_target, workers))
        return _evaluate(scenes, methods, episodes, seed, out, config, workers, progress,
                         animations, ray=ray_target is not None)


def _evaluate(scenes: Sequence[Scene], methods: Sequence[Method], episodes: int, seed: int,
              out: Path, config: WorldConfig, workers: int, progress: bool, animations: bool,
              ray: bool) -> dict[str, dict]:
    out.mkdir(parents=True, exist_ok=True)
    tasks = episode_tasks(methods, scenes, episodes, seed, out, animations)
    (out / RUN_FILE).write_text(json.dumps({
        "methods": {name: [str(m.checkpoint) for m in methods if m.name == name and m.checkpoint]
                    or None for name in dict.fromkeys(m.name for m in methods)},
        "scenes": [s.name for s in scenes], "episodes_per_scene": episodes, "seed": seed,
        "slam": config.slam.backend, "max_decision_steps": config.episode.max_decision_steps,
        "success_coverage": config.episode.success_coverage, "workers": workers,
        "backend": "ray" if ray else "local",
    }, indent=2) + "\n")
    order = {task_key(t): i for i, t in enumerate(tasks)}
    cache_size = len(methods) + 1
    if ray:
        from rasls.evaluation.ray_backend import in_ray_workers

        results = in_ray_workers(tasks, config, workers, cache_size)
    elif workers > 0:
        results = _in_workers(tasks, config, workers, cache_size)
    else:
        results = _in_process(tasks, config, cache_size)
    records: list[EpisodeRecord] = []
    failures: list[str] = []
    with (out / EPISODES_FILE).open("w", newline="") as f, \
            tqdm(total=len(tasks), desc="episodes", disable=not progress, file=sys.stderr) as bar:
        writer = csv.DictWriter(f, fieldnames=EpisodeRecord.CSV_FIELDS)
        writer.writeheader()
        f.flush()
        for task, result in results:
            if isinstance(result, str):
                failures.append(f"{_describe(task)} failed:\n{result}")
                print(f"rasls.evaluate: {failures[-1]}", file=sys.stderr)
            else:
                records.append(result)
                writer.writerow(result.csv_row())
                f.flush()
            bar.update()
            if records:
                bar.set_postfix(success=f"{np.mean([r.success for r in records]):.2f}")
    records.sort(key=lambda r: order[record_key(r)])
    summary = summarise(records, config.episode.max_decision_steps)
    if records:
        (out / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n")
        (out / TABLE_FILE).write_text(table_markdown(summary))
        if pairs_with_reference(summary):
            write_paired(out, paired_comparison(records, PAIRED_REFERENCE), PAIRED_REFERENCE)
        plot_coverage(summary, out / COVERAGE_PLOT)
        pick_trajectory_plots(tasks, records, out)
        write_episode_animations({name: record for name, (_, record)
                                  in fig6_episodes(tasks, records).items()}, out)
    if failures:
        raise EpisodeFailed(f"{len(failures)} of {len(tasks)} episodes failed; the others are "
                            f"in {out / EPISODES_FILE}. First failure: {failures[0]}")
    return summary


def task_key(task: EpisodeTask) -> tuple[str, str, str, int]:
    return task.method.name, task.method.policy, task.scene.name, task.episode


def record_key(record: EpisodeRecord) -> tuple[str, str, str, int]:
    """The :func:`task_key` of the task that produced ``record``."""
    return record.method, record.policy, record.scene, record.episode
