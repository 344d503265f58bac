"""The SLAM suite: nearest-frontier exploration with the pose-graph SLAM over many offices.

:data:`SUITE_OFFICES` lists generated offices of every procedural layout in two size bands (up
to 16 x 16 m). :func:`slam_suite_figures` explores each with
:class:`~rasls.baselines.frontier.NearestFrontierPlanner` under ``slam.backend=pose_graph`` and
again under the oracle, and reports what ``python -m rasls.bench slam_suite=true`` prints under
``slam_suite``:

- ``ate_median_m``, ``ate_max_m``: the episodes' absolute trajectory errors (metres);
- ``map_accuracy_min``: the worst final map accuracy (share of known cells the truth agrees with);
- ``loop_closures``: accepted closures over all episodes, ``false_loop_closures``: those whose
  relative pose is off the truth by more than 0.3 m or 10 degrees
  (:mod:`rasls.mapping.loop_audit`);
- ``decision_step_ratio``: mean wall time of a decision step (``env.step``, the planner
  excluded) under the pose graph over the same under the oracle, both over all offices, and
  ``decision_step_ratio_per_sim_s`` of the wall time per simulated second (the two back ends
  drive different paths, so steps can differ in length);
- ``crashes``, ``oracle_crashes``: explorations under the pose graph / the oracle that ended
  in a crash (``episode.crash_after_failures`` failed navigations in a row) short of success;
- ``offices``: one row per office (layout, side, ATE, map accuracy and where its map is wrong
  (:func:`~rasls.mapping.metrics.map_errors`), closures, steps, crashed).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from rasls.baselines.frontier import NearestFrontierPlanner
from rasls.config import SlamConfig, WorldConfig
from rasls.env import RASLSEnv
from rasls.mapping.loop_audit import false_closure_count, loop_closure_errors
from rasls.mapping.metrics import map_errors
from rasls.scene.layouts import Range
from rasls.scene.model import Scene
from rasls.scene.procedural import LAYOUT_NAMES, layout_office

SUITE_ENTROPY = 0x51A3_5017E
"""Entropy of the suite offices' seed sequences (spawn key ``(index,)``: apart from the training
and test domains, whose keys have two entries)."""
LARGE_SIDES_M: Range = (14.0, 16.0)
"""Outer sides of the large suite offices, metres."""
MEDIUM_SIDES_M: Range = (8.0, 12.0)
"""Outer sides of the medium suite offices, metres."""
SUITE_DENSITY: Range = (0.2, 0.9)
"""Furniture density range of the suite offices (the procedural default)."""


@dataclass(frozen=True)
class SuiteOffice:
    """One office of the suite: a layout and the range its outer sides are drawn from."""

    layout: str
    side_m: Range


SUITE_OFFICES: tuple[SuiteOffice, ...] = tuple(
    SuiteOffice(layout, sides) for sides in (LARGE_SIDES_M, MEDIUM_SIDES_M)
    for layout in LAYOUT_NAMES)
"""Every layout large, then every layout medium (14 offices); the first ``n`` are the suite of
``n`` offices."""


def suite_offices(count: int = len(SUITE_OFFICES)) -> list[Scene]:
    """The first ``count`` offices of :data:`SUITE_OFFICES`, office ``i`` seeded
    ``SeedSequence(SUITE_ENTROPY, spawn_key=(i,))``."""
    if not 1 <= count <= len(SUITE_OFFICES):
        raise ValueError(f"count = {count}: the suite has 1 to {len(SUITE_OFFICES)} offices")
    return [layout_office(np.random.SeedSequence(SUITE_ENTROPY, spawn_key=(i,)), office.layout,
                          office.side_m, SUITE_DENSITY, f"slam_suite_{i:02d}_{office.layout}")
            for i, office in enumerate(SUITE_OFFICES[:count])]


def explore_office(scene: Scene, config: WorldConfig, seed: int = 0) -> dict[str, object]:
    """One nearest-frontier episode in ``scene`` under ``config`` (to success, crash or the step
    budget); returns its ``steps``, ``step_s`` (summed wall seconds of ``env.step``),
    ``sim_s`` (simulated seconds), ``coverage``, ``crashed`` (ended by failed navigations short
    of success), ``ate_m``, ``map_accuracy``, ``map_errors``
    (:func:`~rasls.mapping.metrics.map_errors` of the final belief) and, with the pose
    graph, ``loop_closures``, ``false_loop_closures`` and ``loop_error_max_m`` /
    ``loop_error_max_rad`` (the largest closure errors against the truth)."""
    env = RASLSEnv(scene, config)
    try:
        td = env.reset(seed=seed)
        planner = NearestFrontierPlanner(env.grid, robot=config.robot,
                                         navigation=config.navigation)
        steps, step_s = 0, 0.0
        while True:
            td = planner(td)
            start = time.perf_counter()
            td = env.step(td)["next"]
            step_s += time.perf_counter() - start
            steps += 1
            if bool(td["done"]):
                break
        assert env.sim is not None
        metrics = env.sim.slam_metrics()
        out: dict[str, object] = {
            "steps": steps, "step_s": step_s, "sim_s": float(td["episode_time_s"]),
            "coverage": float(td["coverage"]),
            "crashed": bool(td["terminated"])
            and float(td["coverage"]) < config.episode.success_coverage,
            "ate_m": metrics["ate_rmse_m"],
            "map_accuracy": metrics["map_accuracy"],
            "map_errors": map_errors(env.sim.belief(), env.sim.ground_truth.occupancy),
        }
        slam = env.sim.slam
        if hasattr(slam, "loop_closure_measurements"):
            errors = loop_closure_errors(slam.loop_closures, slam.loop_closure_measurements,
                                         slam.keyframe_truth)
            out["loop_closures"] = len(errors)
            out["false_loop_closures"] = false_closure_count(errors)
            out["loop_error_max_m"] = float(np.nanmax(errors[:, 0])) if len(errors) else 0.0
            out["loop_error_max_rad"] = float(np.nanmax(errors[:, 1])) if len(errors) else 0.0
            out["keyframes"] = slam.keyframe_count
        return out
    finally:
        env.close()


def slam_suite_figures(offices: int = len(SUITE_OFFICES), seed: int = 0,
                       config: WorldConfig | None = None, slam: SlamConfig | None = None,
                       scenes: list[Scene] | None = None) -> dict[str, object]:
    """The suite's figures (see the module docstring) over the first ``offices`` suite offices
    (or over ``scenes`` when given), in the world ``config`` (default
    :class:`~rasls.config.WorldConfig`) with the SLAM settings ``slam`` (default: ``config.slam``
    with the back end set to ``"pose_graph"``)."""
    config = config or WorldConfig()
    slam = dataclasses.replace(slam or config.slam, backend="pose_graph")
    oracle = dataclasses.replace(config, slam=dataclasses.replace(slam, backend="oracle"))
    pose_graph = dataclasses.replace(config, slam=slam)
    rows: list[dict[str, object]] = []
    totals = {"pose_graph": [0, 0.0, 0.0], "oracle": [0, 0.0, 0.0]}
    if scenes is None:
        scenes = suite_offices(offices)
        layouts = [office.layout for office in SUITE_OFFICES[:offices]]
    else:
        layouts = ["" for _ in scenes]
    for scene, layout in zip(scenes, layouts, strict=True):
        row: dict[str, object] = {"scene": scene.name, "layout": layout,
                                  "side_m": [round(s, 2) for s in scene.size_m]}
        for name, world in (("pose_graph", pose_graph), ("oracle", oracle)):
            figures = explore_office(scene, world, seed)
            total = totals[name]
            total[0] += int(figures["steps"])
            total[1] += float(figures["step_s"])
            total[2] += float(figures["sim_s"])
            if name == "pose_graph":
                row.update(figures)
            else:
                row["oracle_coverage"] = figures["coverage"]
                row["oracle_crashed"] = figures["crashed"]
                row["oracle_map_accuracy"] = figures["map_accuracy"]
                row["oracle_map_errors"] = figures["map_errors"]
                row["oracle_ate_m"] = figures["ate_m"]
                row["oracle_step_s"] = figures["step_s"]
                row["oracle_steps"] = figures["steps"]
        rows.append(row)
    ates = np.array([float(r["ate_m"]) for r in rows])
    (pg_steps, pg_s, pg_sim), (or_steps, or_s, or_sim) = totals["pose_graph"], totals["oracle"]
    return {
        "offices": rows,
        "ate_median_m": float(np.median(ates)),
        "ate_max_m": float(ates.max()),
        "map_accuracy_min": float(min(float(r["map_accuracy"]) for r in rows)),
        "loop_closures": int(sum(int(r["loop_closures"]) for r in rows)),
        "false_loop_closures": int(sum(int(r["false_loop_closures"]) for r in rows)),
        "crashes": sum(bool(r["crashed"]) for r in rows),
        "oracle_crashes": sum(bool(r["oracle_crashed"]) for r in rows),
        "decision_step_ratio": (pg_s / max(pg_steps, 1)) / max(or_s / max(or_steps, 1), 1e-9),
        "decision_step_ratio_per_sim_s": (pg_s / max(pg_sim, 1e-9)) / max(or_s / max(or_sim,
                                                                                    1e-9), 1e-9),
        "pose_graph_step_ms": 1e3 * pg_s / max(pg_steps, 1),
        "oracle_step_ms": 1e3 * or_s / max(or_steps, 1),
    }
