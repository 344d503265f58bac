"""``python -m rasls.bench``: speed figures of the office world, printed as one JSON object.

    python -m rasls.bench [steps=40] [repeats=200] [scene=val] [training=true] [slam=true]
                          [environment=true] [collector=true] [ray=false] [slam_suite=false]
                          [world.camera.width_px=160 ...]

``environment=false`` skips the environment, graph, reward and scene figures,
``collector=false`` the collector and actor throughput, ``slam=false`` the SLAM figures;
``ray=true`` adds the Ray collector's figures (the ``ray`` extra); ``slam_suite=true`` adds the
SLAM suite (off by default: several minutes);
``world.*`` sets the world (:class:`rasls.config.WorldConfig`, e.g. ``world.camera.width_px=160
world.camera.height_px=120`` for a larger camera image). ``--help`` lists every key.

Measured on the first scene of ``scene`` (the embedded validation set by default) with the lidar
and camera at their configured rates during motion, all in one process on one thread:

- ``cli_help_s``: ``python -m rasls.evaluate --help`` in a fresh interpreter (median of three);
- ``first_call_s``: the first decision steps of a fresh standard environment (numba
  compilation or its cache included), timed before the figures below, which run warm;

- ``decision_steps_per_s``: steps per wall second of the standard environment (the transform
  chain of :mod:`rasls.env.chain`: graph, semantic code, reward terms) with random valid
  neighbour-slot actions, and ``realtime_factor_standard_env`` over the same steps;
- ``realtime_factor``: simulated seconds per wall second of the bare waypoint environment with
  random reachable waypoints (long drives; ``waypoint_steps_per_s`` over the same steps);
- ``scan_update_ms``: one lidar scan (``rayTestBatch``) and its insertion into the map;
- ``camera_detect_ms``: one camera frame rendered, detected and written into the semantic layer;
- ``camera_render_ms``, ``lidar_raycast_ms``: the rendering and ray-casting parts alone;
- ``graph_update_ms``: one full graph update (:class:`rasls.transforms.GraphAugmentation`, 900
  candidates, k = 20, utility included) on the belief after the random steps, and
  ``graph_update_ms_by_candidates`` for 900, 1600 and 3600 candidates and
  ``graph_update_ms_by_map_side_cells`` for 200, 320 and 480 cell maps (900 candidates);
- ``graph_update_ms_office_episode``: the per-step graph update along a nearest-frontier episode
  on a map fitted to the office, so that all 900 candidates lie inside it: mean and maximum over
  the steps, incremental (the default) and rebuilt from scratch at every step, on the same
  recorded beliefs;
- ``policy_forward_ms``: one actor forward at batch 1 (900 nodes, k = 20, five features) for the
  ``cpu`` preset, and ``policy_forward_ms_by_preset`` for ``cpu`` and ``paper``;
- ``sac_update_ms``: one masked discrete SAC update of the training design (replay sample,
  loss, backward, optimiser step) on late-episode states of a frontier-led episode, per preset
  and batch (``cpu@128``, ``paper@16``); ``sac_update_ms_per_sample`` of the training design
  (``shared``: one encoder, dense attention) and of the first design (``first_design``:
  separate actor and twin Q encoders, gather attention) on the same batches, and their ratio
  ``sac_update_speedup``; ``sac_update_ms_per_sample_by_batch`` of the training design; see
  :mod:`rasls.training.update_timing`;
- ``collector_steps_per_s``: decision steps per second of a two-worker ``MultiSyncCollector``
  with the ``cpu`` actor (after the workers started), against ``single_process_actor_steps_per_s``
  (one environment, the same actor; ``collector_speedup`` = their ratio) and against
  ``independent_two_process_steps_per_s`` (two such single-process actors side by side, sharing
  nothing: the most two cores give; ``collector_share_of_independent`` = the ratio);
- with ``ray=true``: ``ray_collector_steps_per_s`` of a two-collector ``RayCollector`` on a local
  Ray instance (the same actor and batches, timed the same way), its ratio to
  ``collector_steps_per_s`` (``ray_collector_share_of_multisync``) and ``ray_startup_s`` (Ray's
  start, the remote collectors' and their first batch);
- ``replay_bytes_per_transition``: storage bytes of one compact stored transition;
- with SLAM (``slam=true``, the default): ``slam_update_ms`` per keyframe of the pose-graph back
  end (scan matching, iSAM2, loop closures), ``map_redraw_ms`` with 300 keyframes and
  ``slam_decision_step``: a decision step of the waypoint environment under the oracle and under
  ``pose_graph`` on the same waypoints, and their ratio (see
  :mod:`rasls.slam_bench`);
- with ``slam_suite=true``: ``slam_suite``, nearest-frontier exploration with the pose-graph
  SLAM over ``slam_suite_offices`` generated offices of every layout up to 16 x 16 m, and again
  with the oracle: ``ate_median_m``, ``ate_max_m``, ``map_accuracy_min``, ``loop_closures``,
  ``false_loop_closures`` (off the truth by more than 0.3 m or 10 degrees),
  ``decision_step_ratio`` (pose graph / oracle) and a row per office (see
  :mod:`rasls.slam_suite`); ``slam_suite_scenes=maps`` (or any scene source) explores those
  scenes instead, e.g. the corridor maps with loops;
- ``diffmap_reward_ms``: the differential-map filter (``filter_new_area``) on the beliefs before and
  after one decision step, cropped to 300 x 300 cells;
- ``explorable_area_ms``: the coverage denominator of the bench scene worked out afresh from its
  ground-truth raster (configuration space, reachable poses, line of sight within the lidar's
  range; :func:`rasls.scene.explorable.compute_explorable_area`), once per scene in an episode
  stream since the result is cached.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable, Iterable

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs.utils import step_mdp

from rasls.baselines.frontier import NearestFrontierPlanner
from rasls.baselines.random_waypoint import RandomWaypointPlanner
from rasls.config import WorldConfig, require, require_int
from rasls.env.chain import ChainConfig, transformed_env, viewpoint_graph
from rasls.env.simulation import OfficeSimulation
from rasls.env.waypoint_env import RASLSEnv
from rasls.scene import Scene
from rasls.scene.resolve import resolve_scenes
from rasls.slam_suite import SUITE_OFFICES, slam_suite_figures
from rasls.structured import EXIT_USAGE, command
from rasls.transforms import GraphAugmentation, filter_new_area


@dataclasses.dataclass
class BenchArgs:
    """The keys of ``python -m rasls.bench``."""

    steps: int = 40
    """Decision steps of the environment figures (and collector frames)."""
    repeats: int = 200
    """Repetitions of the per-call figures (sensors, rewards, graph)."""
    scene: str = "val"
    """Scene source (train, val, test, maps, a file or folder); the first scene is measured."""
    seed: int = 0
    """Seed of the environments and networks."""
    training: bool = True
    """Policy forward, SAC update, replay and collector figures."""
    slam: bool = True
    """The pose-graph SLAM figures."""
    environment: bool = True
    """The environment, graph, reward and scene generation figures."""
    collector: bool = True
    """The collector and actor throughput (with training)."""
    ray: bool = False
    """The Ray collector's figures (with the collector figures; needs the ``ray`` extra)."""
    slam_suite: bool = False
    """The SLAM suite: frontier exploration with the pose graph over many offices (minutes)."""
    slam_suite_offices: int = 14
    """Offices of the SLAM suite (the first of every layout large, then medium; 1 to 14)."""
    slam_suite_scenes: str = ""
    """Scenes the SLAM suite explores instead of its generated offices (a scene set such as
    maps, a folder, a scene file or a map_server YAML); empty: the generated offices."""
    world: WorldConfig = dataclasses.field(default_factory=WorldConfig)

    def __post_init__(self) -> None:
        require_int(self, 1, "steps", "repeats", "slam_suite_offices")
        require(self.slam_suite_offices <= len(SUITE_OFFICES), "BenchArgs",
                "slam_suite_offices", f"must lie in [1, {len(SUITE_OFFICES)}]",
                self.slam_suite_offices)
        require_int(self, 0, "seed")


SAC_BATCH = {"cpu": 128, "paper": 16}
"""Batch size of the ``sac_update_ms`` figure per preset: the ``paper`` network at batch 128
needs more than the 24 GB of a 2-core CPU machine."""
PRESETS_MEASURED = ("cpu", "paper")


def _ms_per_call(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm up
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return 1e3 * (time.perf_counter() - start) / repeats


def sensor_figures(sim: OfficeSimulation, repeats: int) -> dict[str, float]:
    """Per-call costs of the sensing pipeline at the robot's current pose."""
    rng = np.random.default_rng(0)
    pose = sim.true_pose

    def scan_update() -> None:
        sim.slam.update(np.zeros(3), sim.lidar.scan(rng), true_pose=pose)

    def camera_detect() -> None:
        for detection in sim.detector.detect(sim.camera.capture(), rng):
            sim.semantic.add_footprint(detection.class_index, detection.footprint_xy)

    return {
        "scan_update_ms": _ms_per_call(scan_update, repeats),
        "lidar_raycast_ms": _ms_per_call(lambda: sim.lidar.scan(rng), repeats),
        "camera_detect_ms": _ms_per_call(camera_detect, repeats),
        "camera_render_ms": _ms_per_call(sim.camera.capture, repeats),
    }


def environment_figures(env: RASLSEnv, steps: int, seed: int) -> dict[str, float]:
    """Waypoint-environment steps and simulated seconds per wall second under random reachable
    waypoints (long drives: the world's own speed)."""
    env.set_seed(seed)
    td = env.reset()
    planner = RandomWaypointPlanner(env.grid, np.random.default_rng(seed),
                                    env.world_config.robot, env.world_config.navigation)
    sim_seconds, done_steps = 0.0, 0
    start = time.perf_counter()
    for _ in range(steps):
        td = env.step(planner(td))
        sim_seconds += float(td["next", "elapsed_s"])
        done_steps += 1
        td = env.reset() if bool(td["next", "done"]) else step_mdp(td)
    wall = time.perf_counter() - start
    return {"waypoint_steps_per_s": done_steps / wall, "realtime_factor": sim_seconds / wall,
            "simulated_s_per_waypoint": sim_seconds / max(done_steps, 1)}


WARMUP_DECISIONS = 3
"""Decision steps of a fresh environment timed as ``first_call_s`` (numba compilation or cache
loading included) before the decision figures are measured on warm code."""


def decision_figures(env: RASLSEnv, steps: int, seed: int) -> dict[str, float]:
    """Decision steps per wall second of the standard environment (the transform chain of
    :mod:`rasls.env.chain`) under random valid neighbour-slot actions, after
    :data:`WARMUP_DECISIONS` steps whose wall time is reported as ``first_call_s``."""
    standard = transformed_env(env, ChainConfig())
    standard.set_seed(seed)
    torch.manual_seed(seed)
    start = time.perf_counter()
    standard.rollout(WARMUP_DECISIONS, break_when_any_done=False)
    first_call_s = time.perf_counter() - start
    standard.set_seed(seed)
    torch.manual_seed(seed)
    start = time.perf_counter()
    rollout = standard.rollout(steps, break_when_any_done=False)
    wall = time.perf_counter() - start
    sim_seconds = float(rollout["next", "elapsed_s"].sum())
    return {"first_call_s": first_call_s, "decision_steps_per_s": rollout.shape[0] / wall,
            "realtime_factor_standard_env": sim_seconds / wall}


CLI_HELP_REPEATS = 3
"""Runs of ``python -m rasls.evaluate --help`` whose median is ``cli_help_s``."""


def cli_help_s() -> float:
    """Median wall seconds of ``python -m rasls.evaluate --help`` in a fresh interpreter: what a
    command costs before it does anything."""
    import statistics
    import subprocess

    times = []
    for _ in range(CLI_HELP_REPEATS):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "rasls.evaluate", "--help"], check=True,
                       capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


GRAPH_LATTICES = ((30, 30), (40, 40), (60, 60))
"""Candidate lattices the graph-update figure is measured on (900, 1600, 3600 nodes)."""
GRAPH_MAP_SIDES_CELLS = (200, 320, 480)
"""Map sides (cells) the graph-update figure is measured on, with 900 candidates."""


def graph_figures(env: RASLSEnv, repeats: int) -> dict[str, object]:
    """Cost of one full graph update on the environment's current belief and pose."""
    assert env.sim is not None
    belief = env.sim.belief().copy()
    pose = env.sim.pose_estimate.astype(np.float32)
    by_size: dict[str, float] = {}
    for shape in GRAPH_LATTICES:
        graph = GraphAugmentation(env.grid, lattice_shape=shape)

        def update(graph: GraphAugmentation = graph) -> None:
            graph.reset_state()  # every active node's utility is recomputed: the worst case
            graph.graph_observation(belief, pose)

        by_size[str(shape[0] * shape[1])] = _ms_per_call(update, repeats)
    by_map: dict[str, float] = {}
    for side in GRAPH_MAP_SIDES_CELLS:
        # The same office, cropped or padded with unknown cells to a side x side map.
        grid = dataclasses.replace(env.grid, height_cells=side, width_cells=side)
        resized = np.zeros((side, side), dtype=belief.dtype)  # UNKNOWN
        rows, cols = min(side, belief.shape[0]), min(side, belief.shape[1])
        resized[:rows, :cols] = belief[:rows, :cols]
        graph = GraphAugmentation(grid)

        def update_map(graph: GraphAugmentation = graph, resized: np.ndarray = resized) -> None:
            graph.reset_state()
            graph.graph_observation(resized, pose)

        by_map[str(side)] = _ms_per_call(update_map, repeats)
    return {"graph_update_ms": by_size["900"], "graph_update_ms_by_candidates": by_size,
            "graph_update_ms_by_map_side_cells": by_map}


def graph_episode_figures(scene: Scene, config: WorldConfig, seed: int) -> dict[str, object]:
    """Per-step graph updates along a nearest-frontier episode on a map fitted to ``scene``."""
    (x0, y0), (x1, y1) = scene.bounds
    fitted = dataclasses.replace(config, mapping=dataclasses.replace(
        config.mapping, map_size_m=(x1 - x0, y1 - y0)))
    env = RASLSEnv(scene, fitted)
    env.set_seed(seed)
    planner = NearestFrontierPlanner(env.grid, navigation=fitted.navigation)
    td = env.reset()
    observations = []
    for _ in range(fitted.episode.max_decision_steps):
        observations.append((td["belief"].numpy().copy(), td["pose"].numpy().copy(),
                             td["path_xy"].numpy().copy()))
        td = env.step(planner(td))
        if bool(td["next", "done"]):
            break
        td = step_mdp(td)
    figures: dict[str, object] = {"steps": len(observations),
                                  "map_cells": list(env.map_shape)}
    for name, incremental in (("incremental", True), ("full", False)):
        graph = GraphAugmentation(env.grid, incremental=incremental)
        times = []
        for belief, pose, path in observations:
            start = time.perf_counter()
            graph.graph_observation(belief, pose, path)
            times.append(1e3 * (time.perf_counter() - start))
        figures[f"{name}_mean"] = float(np.mean(times[1:] or times))  # after the first rebuild
        figures[f"{name}_max"] = float(np.max(times[1:] or times))
    env.close()
    return {"graph_update_ms_office_episode": figures}


def _actor_steps_per_s(env_fn: Callable[[], object], actor: torch.nn.Module, steps: int,
                       seed: int, barrier: object | None = None) -> float:
    """Decision steps per second of ``actor`` on one environment in this process, timed after a
    short warm-up (and after ``barrier``, when given, so that side-by-side runs overlap)."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    env = env_fn()
    env.set_seed(seed)
    # Sampled actions, as the collector takes them: drive lengths, and so step times, depend on
    # the actions.
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        env.rollout(2, actor)  # warm up
        if barrier is not None:
            barrier.wait()
        start = time.perf_counter()
        rollout = env.rollout(steps, actor, break_when_any_done=False)
        wall = time.perf_counter() - start
    env.close()
    return rollout.shape[0] / wall


def _independent_steps_per_s(env_fn: Callable[[], object], actor: torch.nn.Module, steps: int,
                             seed: int, processes: int = 2) -> float:
    """Decision steps per second of ``processes`` single-process actors running side by side
    with nothing shared: what the machine's cores give, the ceiling of any collector."""
    import torch.multiprocessing as mp

    context = mp.get_context("spawn")
    barrier, results = context.Barrier(processes), context.Queue()
    workers = [context.Process(target=_timed_actor,
                               args=(env_fn, actor, steps, seed + i, barrier, results))
               for i in range(processes)]
    for worker in workers:
        worker.start()
    rates = [results.get() for _ in workers]
    for worker in workers:
        worker.join()
    return float(sum(rates))


def _timed_actor(env_fn: Callable[[], object], actor: torch.nn.Module, steps: int, seed: int,
                 barrier: object, results: object) -> None:
    torch.set_num_threads(1)
    results.put(_actor_steps_per_s(env_fn, actor, steps, seed, barrier))


COLLECTOR_TIMED_BATCHES = 4
"""Collector batches timed after the first (which includes the workers' start-up)."""


def _collector_steps_per_s(env_fn: Callable[[], object], actor: torch.nn.Module, steps: int,
                           seed: int) -> float:
    from torchrl.collectors import MultiSyncCollector
    from torchrl.envs.utils import ExplorationType
    from torchrl.weight_update import SharedMemWeightSyncScheme

    from rasls.training.config import CollectorSection
    from rasls.training.start_method import using_start_method

    per_batch = CollectorSection().frames_per_batch  # as training collects
    weight_sync = SharedMemWeightSyncScheme(atomic=True)
    with using_start_method("fork"):
        collector = MultiSyncCollector(
            [env_fn, env_fn], policy=actor, frames_per_batch=per_batch,
            total_frames=(COLLECTOR_TIMED_BATCHES + 1) * per_batch,
            exploration_type=ExplorationType.RANDOM, num_threads=1, cat_results="stack",
            weight_sync_schemes={"policy": weight_sync})
    collector.set_seed(seed)
    try:
        frames, _, wall = _timed_batches(collector)
    finally:
        collector.shutdown()
        weight_sync.shutdown()  # now, not in __del__: a shutdown during garbage collection can hang
    return frames / wall


def _timed_batches(collector: Iterable[TensorDictBase]) -> tuple[int, float, float]:
    """Run ``collector`` to its end: the frames collected after its first batch (which includes
    the workers' start-up), the ``time.perf_counter()`` at which that first batch arrived and
    the wall seconds after it (NaN without batches)."""
    frames, start = 0, float("nan")
    for batch in collector:
        if math.isnan(start):
            start = time.perf_counter()
            continue
        frames += batch.numel()
    return frames, start, time.perf_counter() - start


def _ray_collector_figures(env_fn: Callable[[], object], actor: torch.nn.Module,
                           seed: int) -> dict[str, float]:
    """``ray_collector_steps_per_s`` of a :class:`~torchrl.collectors.distributed.RayCollector`
    with two collectors on a local Ray instance started for it, timed like
    :func:`_collector_steps_per_s` (the batches after the first), and ``ray_startup_s``: Ray's
    start, the remote collectors' and the first batch."""
    from rasls.training.config import CollectorSection
    from rasls.training.ray_collector import make_ray_collector, ray_runtime

    settings = CollectorSection(workers=2, backend="ray")  # as training collects
    per_batch = settings.frames_per_batch
    started = time.perf_counter()
    with ray_runtime(settings):
        collector = make_ray_collector(
            settings, env_fn, actor, total_frames=(COLLECTOR_TIMED_BATCHES + 1) * per_batch,
            init_random_frames=0, seed=seed)
        try:
            frames, start, wall = _timed_batches(collector)
        finally:
            collector.shutdown()
    return {"ray_collector_steps_per_s": frames / wall, "ray_startup_s": start - started}


SAC_TIMED_UPDATES = 5
"""Updates timed per design and batch size (their median is reported)."""
SAC_BATCH_SIZES = (16, 32, 64, 128)
"""Batch sizes of ``sac_update_ms_per_sample_by_batch`` (the training design)."""


def sac_update_figures(scene: Scene, config: WorldConfig, seed: int) -> dict[str, object]:
    """SAC updates on late-episode states of ``scene`` (see :mod:`rasls.training.update_timing`):
    the training design against the first one at the ``cpu`` preset's batch, the training
    design by batch size, and the ``paper`` preset at the batch that fits in memory."""
    from rasls.training.update_timing import late_episode_transitions, update_timings

    transitions, graph = late_episode_transitions(scene, config, seed)
    compared = update_timings(transitions, graph, "cpu", SAC_BATCH["cpu"], SAC_TIMED_UPDATES,
                              seed=seed)
    by_batch = {str(b): update_timings(transitions, graph, "cpu", b, SAC_TIMED_UPDATES,
                                       first_design=False, seed=seed)["shared_ms_per_sample"]
                for b in SAC_BATCH_SIZES}
    paper = update_timings(transitions, graph, "paper", SAC_BATCH["paper"], SAC_TIMED_UPDATES,
                           first_design=False, seed=seed)
    return {
        "sac_update_active_nodes": compared["active_nodes"],
        "sac_update_ms_per_sample": {"shared": compared["shared_ms_per_sample"],
                                     "first_design": compared["first_ms_per_sample"]},
        "sac_update_speedup": compared["speedup"],
        "sac_update_ms": {f"cpu@{SAC_BATCH['cpu']}": compared["shared_ms"],
                          f"paper@{SAC_BATCH['paper']}": paper["shared_ms"]},
        "sac_update_ms_per_sample_by_batch": by_batch,
    }


def training_figures(scene: Scene, config: WorldConfig, steps: int, seed: int,
                     repeats: int, collector: bool = True,
                     ray: bool = False) -> dict[str, object]:
    """Policy forward, SAC update, replay size and (with ``collector``) collector
    throughput, with ``ray`` the Ray collector's too."""
    import functools

    import rasls
    from rasls.models import make_actor, model_config, policy_forward_ms
    from rasls.training.config import CollectorSection
    from rasls.training.replay import bytes_per_transition, make_replay_buffer, transition_keys

    env_fn = functools.partial(rasls.make_env, scene, **dataclasses.asdict(config))
    env = env_fn()
    env.set_seed(seed)
    graph = viewpoint_graph(config, ChainConfig(), env.base_env.grid)
    num_features = env.observation_spec["node_features"].shape[-1]
    data = env.rollout(16, break_when_any_done=False).select(*transition_keys())
    env.close()
    largest = max(SAC_BATCH.values())
    buffer = make_replay_buffer(graph, 4 * largest, largest)
    while len(buffer) < 2 * largest:
        buffer.extend(data.clone())
    figures: dict[str, object] = {
        "replay_bytes_per_transition": bytes_per_transition(buffer),
        "policy_forward_ms_by_preset": {
            p: policy_forward_ms(p, num_features=num_features, repeats=repeats)
            for p in PRESETS_MEASURED},
    }
    figures["policy_forward_ms"] = figures["policy_forward_ms_by_preset"]["cpu"]
    figures.update(sac_update_figures(scene, config, seed))
    if not collector:
        return figures
    actor = make_actor(model_config("cpu"), num_features, graph.k)
    # Step times vary with the sampled drives: time the single actors over as many steps as
    # the collector collects after its first batch.
    actor_steps = COLLECTOR_TIMED_BATCHES * CollectorSection().frames_per_batch // 2
    single = _actor_steps_per_s(env_fn, actor, actor_steps, seed)
    independent = _independent_steps_per_s(env_fn, actor, actor_steps, seed)
    collected = _collector_steps_per_s(env_fn, actor, steps, seed)
    figures.update(single_process_actor_steps_per_s=single,
                   independent_two_process_steps_per_s=independent,
                   collector_steps_per_s=collected, collector_speedup=collected / single,
                   collector_share_of_independent=collected / independent)
    if ray:
        ray_figures = _ray_collector_figures(env_fn, actor, seed)
        figures.update(ray_figures, ray_collector_share_of_multisync=(
            ray_figures["ray_collector_steps_per_s"] / collected))
    return figures


DIFFMAP_CELLS = 300
"""Side of the belief crop the differential-map figure is measured on."""


def reward_figures(env: RASLSEnv, seed: int, repeats: int) -> dict[str, float]:
    """Cost of the differential-map filter on the beliefs around one real decision step."""
    env.set_seed(seed)
    td = env.reset()
    planner = RandomWaypointPlanner(env.grid, np.random.default_rng(seed),
                                    env.world_config.robot, env.world_config.navigation)
    before = td["belief"].numpy()[:DIFFMAP_CELLS, :DIFFMAP_CELLS].copy()
    after = env.step(planner(td))["next", "belief"].numpy()[:DIFFMAP_CELLS, :DIFFMAP_CELLS].copy()
    return {"diffmap_reward_ms": _ms_per_call(lambda: filter_new_area(before, after), repeats)}


def scene_generation_figures(seed: int, offices: int = 36,
                             warmup: int = 3) -> dict[str, float]:
    """``scene_generation_ms``: mean wall-clock milliseconds to generate one procedural office
    (the training stream of environment seed ``seed``, all layouts and sizes), over ``offices``
    offices after ``warmup`` first ones."""
    from rasls.scene.procedural import ProceduralScenes

    source = ProceduralScenes()
    for episode in range(warmup):
        source.scene_for_episode(episode, seed)
    started = time.perf_counter()
    for episode in range(warmup, warmup + offices):
        source.scene_for_episode(episode, seed)
    return {"scene_generation_ms": (time.perf_counter() - started) * 1e3 / offices}


def explorable_area_figures(env: RASLSEnv, repeats: int) -> dict[str, float]:
    """``explorable_area_ms``: the uncached explorable area of the environment's scene."""
    from rasls.scene.explorable import compute_explorable_area

    assert env.sim is not None
    raster, config = env.sim.ground_truth, env.world_config

    def compute() -> None:
        compute_explorable_area(raster.free, raster.grid, raster.start_cell,
                                config.lidar.max_range_m, config.robot.radius_m,
                                config.navigation.start_snap_radius_m)

    return {"explorable_area_ms": _ms_per_call(compute, repeats)}


def _rounded(value: object) -> object:
    """``value`` with every float rounded to 3 decimals (nested dicts too)."""
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


@command(BenchArgs, "rasls.bench", __doc__)
def main(args: BenchArgs) -> int:
    try:
        scene = resolve_scenes(args.scene)[0]
        suite_scenes = (resolve_scenes(args.slam_suite_scenes)
                        if args.slam_suite and args.slam_suite_scenes else None)
    except ValueError as err:
        print(f"rasls.bench: {err}", file=sys.stderr)
        return EXIT_USAGE
    torch.set_num_threads(1)
    config = args.world
    env = RASLSEnv(scene, config)
    figures: dict[str, object] = {
        "scene": scene.name, "map_cells": list(env.map_shape),
        "lidar_hz": config.lidar.rate_hz, "lidar_beams": config.lidar.num_beams,
        "camera_hz": config.camera.rate_hz,
        "camera_px": [config.camera.width_px, config.camera.height_px],
    }
    figures["cli_help_s"] = cli_help_s()
    if args.environment:
        figures.update(decision_figures(env, args.steps, args.seed))
        figures.update(environment_figures(env, args.steps, args.seed))
        figures.update(graph_figures(env, max(1, args.repeats // 10)))
        figures.update(graph_episode_figures(scene, config, args.seed))
        figures.update(reward_figures(env, args.seed, args.repeats))
        figures.update(scene_generation_figures(args.seed))
        figures.update(explorable_area_figures(env, max(1, args.repeats // 20)))
    if args.slam:
        from rasls.slam_bench import decision_step_figures, slam_figures

        figures.update(slam_figures(keyframes=300, seed=args.seed))
        figures["slam_decision_step"] = decision_step_figures(steps=8, seed=args.seed)
    if args.slam_suite:
        figures["slam_suite"] = slam_suite_figures(args.slam_suite_offices, args.seed, config,
                                                   scenes=suite_scenes)
    if args.training:
        figures.update(training_figures(scene, config, args.steps, args.seed,
                                        max(5, args.repeats // 10), args.collector,
                                        args.ray))
    env.reset()
    assert env.sim is not None
    figures.update(sensor_figures(env.sim, args.repeats))
    env.close()
    print(json.dumps(_rounded(figures), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
