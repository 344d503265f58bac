"""The evaluation runner and the benchmark's command line: metrics, outputs, bad input."""

from __future__ import annotations

import csv
import json

import pytest
from PIL import Image

from rasls.baselines.frontier import NearestFrontierPlanner
from rasls.bench import main as bench_main
from rasls.env import RASLSEnv
from rasls.evaluate import EpisodeRecord, main, run_episode, summarise, table_markdown
from rasls.scene.embedded import load_embedded
from tests.conftest import tiny_policy


def record(method: str, success: bool, time_s: float, path_m: float,
           coverage: list[float], collisions: int = 0) -> EpisodeRecord:
    return EpisodeRecord(method=method, scene="s", episode=0, seed=0, success=success,
                         crashed=False, final_coverage=coverage[-1],
                         decision_steps=len(coverage) - 1, exploration_time_s=time_s,
                         path_length_m=path_m, collisions=collisions,
                         planning_ms_per_decision=2.0, coverage_per_step=coverage)


def test_summary_statistics_by_hand():
    records = [record("a", True, 100.0, 20.0, [0.2, 0.96]),
               record("a", False, 300.0, 40.0, [0.1, 0.5, 0.7], collisions=2),
               record("b", True, 50.0, 10.0, [0.3, 0.97])]
    summary = summarise(records, max_steps=3)
    a = summary["a"]
    assert a["episodes"] == 2 and a["success_rate"] == 0.5
    assert a["exploration_time_s"] == {"min": 100.0, "max": 300.0, "mean": 200.0, "std": 100.0}
    assert a["path_length_m"]["mean"] == 30.0
    assert a["collisions_per_episode"] == 1.0
    # Coverage after each step, an episode that ended holding its last value: (0.2, 0.96, 0.96,
    # 0.96) and (0.1, 0.5, 0.7, 0.7).
    assert a["coverage_per_step"] == pytest.approx([0.15, 0.73, 0.83, 0.83])
    assert summary["b"]["success_rate"] == 1.0


def test_table_has_the_paper_layout():
    table = table_markdown(summarise([record("frontier", True, 100.0, 20.0, [0.2, 0.96])], 1))
    header, rule, row = table.strip().splitlines()
    assert header.count("|") == rule.count("|") == row.count("|") == 15
    assert row.startswith("| frontier | 100.00 | 100.00 | 100.00 | 0.00 | 20.00")
    # Success 100 %, then the 95 % intervals: one episode's time is a point, one success out of
    # one is Wilson's [20.7 %, 100 %]; one policy, one episode.
    assert row.endswith("| 100.0 | 100.0–100.0 | 20.7–100.0 | 1 | 1 |")


def test_run_episode_measures_an_exploration():
    scene = min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1])
    env = RASLSEnv(scene)
    try:
        rec = run_episode(env, NearestFrontierPlanner(env.grid), "frontier", 0, seed=0)
    finally:
        env.close()
    assert rec.success and not rec.crashed
    assert rec.final_coverage >= 0.95
    assert rec.coverage_per_step[0] < rec.coverage_per_step[-1]
    assert len(rec.coverage_per_step) == rec.decision_steps + 1
    # Driving at most 0.26 m/s: the path cannot be longer than speed x time.
    assert 0 < rec.path_length_m <= 0.26 * rec.exploration_time_s + 1e-6
    assert len(rec.decision_xy) == rec.decision_steps


def test_command_line_writes_every_output(tmp_path):
    scene = str(min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1]).source)
    out = tmp_path / "eval"
    assert main([f"scenes={scene}", "methods=[frontier]", "episodes=1", f"out={out}"]) == 0
    for name in ("episodes.csv", "summary.json", "table.md", "coverage.png",
                 "trajectory_frontier.png"):
        assert (out / name).stat().st_size > 0
    assert not (out / "paired.md").exists()  # frontier alone: nothing to pair it with
    rows_so_far = list(csv.DictReader((out / "episodes.csv").open()))
    with Image.open(out / "animation_frontier.gif") as gif:  # the Fig. 6 episode, animated
        assert gif.n_frames == int(rows_so_far[0]["decision_steps"]) + 1
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert len(rows) == 1 and rows[0]["method"] == "frontier" and rows[0]["success"] == "True"
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["frontier"]) >= {"episodes", "success_rate", "exploration_time_s",
                                        "path_length_m", "collisions_per_episode",
                                        "coverage_per_step", "planning_ms_per_decision"}


def test_pose_graph_evaluation_reports_trajectory_error_and_map_accuracy(tmp_path):
    scene = str(min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1]).source)
    out = tmp_path / "eval"
    assert main([f"scenes={scene}", "methods=[frontier]", "episodes=1",
                 "world.episode.max_decision_steps=3",
                 "world.slam.backend=pose_graph", f"out={out}"]) == 0
    row = next(csv.DictReader((out / "episodes.csv").open()))
    # Noisy odometry corrected by scan matching: a small error, but not the oracle's zero.
    assert 0.0 < float(row["ate_rmse_m"]) < 0.2
    assert 0.9 < float(row["map_accuracy"]) <= 1.0
    summary = json.loads((out / "summary.json").read_text())["frontier"]
    assert summary["ate_rmse_m_mean"] == pytest.approx(float(row["ate_rmse_m"]), abs=1e-3)


@pytest.mark.parametrize("argv", [
    ["methods=[nope]"], ["methods=[]"], ["episodes=0"], ["seed=-1"],
    ["world.episode.max_decision_steps=0"],
    ["scenes=/nonexistent/folder"], ["colour=blue"], ["episodes"], ["world.slam.backend=gmapping"],
])
def test_command_line_refuses_bad_input(argv, tmp_path, capsys):
    assert main([*argv, f"out={tmp_path / 'x'}"]) == 2
    assert "rasls.evaluate:" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("argv", [["repeats=0"], ["steps=0"], ["world.camera.width_px=7"],
                                  ["x=1"], ["slam_suite=true", "slam_suite_scenes=no/such/map"]])
def test_bench_refuses_bad_input(argv, capsys):
    assert bench_main(argv) == 2
    assert "rasls.bench:" in capsys.readouterr().err


@pytest.mark.slow
def test_frontier_explores_every_validation_scene(tmp_path):
    assert main(["scenes=val", "methods=[frontier]", "episodes=1", f"out={tmp_path}"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["frontier"]["success_rate"] == 1.0


def _smallest_val_scene():
    return min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1])


def test_learned_methods_run_from_a_folder_of_policy_files(tmp_path):
    policies = tmp_path / "policies"
    tiny_policy(policies, "rasls", semantics=True)
    tiny_policy(policies, "ariadne", semantics=False)
    out = tmp_path / "eval"
    assert main([f"scenes={_smallest_val_scene().source}", "methods=[ariadne,rasls]",
                 f"checkpoint={policies}", "world.episode.max_decision_steps=2",
                 "world.slam.backend=oracle", f"out={out}"]) == 0
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert [r["method"] for r in rows] == ["ariadne", "rasls"]
    assert all(1 <= int(r["decision_steps"]) <= 2 and float(r["planning_ms_per_decision"]) > 0
               for r in rows)
    run = json.loads((out / "run.json").read_text())
    assert run["methods"] == {"ariadne": [str(policies / "ariadne.pt")],
                              "rasls": [str(policies / "rasls.pt")]}
    assert run["max_decision_steps"] == 2 and run["slam"] == "oracle"


def test_a_learned_method_needs_its_checkpoint(tmp_path, capsys):
    out = tmp_path / "x"
    assert main(["methods=[frontier,rasls]", f"out={out}"]) == 2
    assert "['rasls'] need checkpoint=" in capsys.readouterr().err
    assert main(["methods=[rasls]", f"checkpoint={tmp_path}", f"out={out}"]) == 2
    assert f"needs the checkpoint {tmp_path / 'rasls.pt'}, which does not exist" \
        in capsys.readouterr().err
    one = tiny_policy(tmp_path / "p", "rasls", semantics=True)
    assert main(["methods=[rasls,ariadne]", f"checkpoint={one}", f"out={out}"]) == 2
    assert "is one policy, but 2 learned methods" in capsys.readouterr().err
    one.write_bytes(b"not a policy")
    assert main(["methods=[rasls]", f"checkpoint={one}", f"out={out}"]) == 2
    assert f"method 'rasls': {one}: not a readable policy file" in capsys.readouterr().err
    assert not out.exists()


def test_worker_processes_give_the_in_process_results(tmp_path):
    scene = _smallest_val_scene().source
    rows = {}
    for workers in (0, 2):
        out = tmp_path / f"w{workers}"
        assert main([f"scenes={scene}", "methods=[frontier,random]", "episodes=1",
                     "world.episode.max_decision_steps=2", f"workers={workers}", f"out={out}"]) == 0
        rows[workers] = sorted(
            ({k: v for k, v in r.items() if k != "planning_ms_per_decision"}
             for r in csv.DictReader((out / "episodes.csv").open())),
            key=lambda r: r["method"])
    assert rows[0] == rows[2] and len(rows[0]) == 2


def test_a_failed_episode_keeps_the_others_and_a_valid_csv(tmp_path, monkeypatch):
    from dataclasses import replace

    from rasls.config import WorldConfig
    from rasls.evaluation import EpisodeFailed, evaluate, methods, resolve_checkpoints

    def broken(env, seed):
        raise RuntimeError("planner broke")

    monkeypatch.setitem(methods.BASELINES, "random", broken)
    config = WorldConfig()
    config = replace(config, episode=replace(config.episode, max_decision_steps=1))
    with pytest.raises(EpisodeFailed, match=r"(?s)1 of 2 episodes failed.*random on.*broke"):
        evaluate([_smallest_val_scene()], resolve_checkpoints(["frontier", "random"], ""), 1,
                 0, tmp_path, config, progress=False)
    rows = list(csv.DictReader((tmp_path / "episodes.csv").open()))
    assert [r["method"] for r in rows] == ["frontier"]
    assert set(json.loads((tmp_path / "summary.json").read_text())) == {"frontier"}


def _two_room_map(folder):
    """A 5 x 3 m map_server map at 0.05 m per pixel: two rooms joined by a 0.8 m doorway."""
    import cv2
    import numpy as np

    image = np.full((60, 100), 254, dtype=np.uint8)  # free
    image[:2, :] = image[-2:, :] = image[:, :2] = image[:, -2:] = 0  # outer walls
    image[:, 49:51] = 0
    image[22:38, 49:51] = 254  # the doorway
    folder.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(folder / "rooms.pgm"), image)
    (folder / "rooms.yaml").write_text("image: rooms.pgm\nresolution: 0.05\n"
                                       "origin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                       "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return folder / "rooms.yaml"


def test_a_users_occupancy_map_is_evaluated(tmp_path):
    out = tmp_path / "eval"
    assert main([f"scenes={_two_room_map(tmp_path / 'map')}", "methods=[frontier,random]",
                 "world.episode.max_decision_steps=2", f"out={out}"]) == 0
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert {r["scene"] for r in rows} == {"rooms"} and len(rows) == 2
    assert all(float(r["final_coverage"]) > 0.1 for r in rows)


def test_a_broken_map_yaml_is_refused_before_any_episode(tmp_path, capsys):
    good = _two_room_map(tmp_path / "map")
    missing = tmp_path / "map" / "missing.yaml"
    missing.write_text(good.read_text().replace("rooms.pgm", "nowhere.pgm"))
    thresholds = tmp_path / "map" / "thresholds.yaml"
    thresholds.write_text(good.read_text().replace("free_thresh: 0.196", "free_thresh: 0.7"))
    for bad, message in ((missing, "nowhere.pgm"), (thresholds, "free_thresh")):
        assert main([f"scenes={bad}", f"out={tmp_path / 'x'}"]) == 2
        err = capsys.readouterr().err
        assert str(bad) in err and message in err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("argv, message", [
    (["scenes={png}"], "is a floor-plan image: give resolution="),
    (["scenes={png}", "resolution=0.05", "start=[1,x]"],
     "start = [1, 'x']: must be a list of numbers"),
    (["start=[1,2,3,4]"], "start = [1.0, 2.0, 3.0, 4.0]: must be [x,y] or [x,y,yaw]"),
    (["world.mapping.map_size_m=[20]"], "world.mapping.map_size_m"),
    (["world.mapping.map_size_m=[20,-1]"], "must be two positive lengths"),
    (["scenes={empty}"], "holds no .yaml scene files"),
])
def test_bad_map_arguments_are_refused(argv, message, tmp_path, capsys):
    import cv2
    import numpy as np

    png = tmp_path / "plan.png"
    cv2.imwrite(str(png), np.full((40, 40), 255, dtype=np.uint8))
    (tmp_path / "empty").mkdir()
    argv = [a.format(png=png, empty=tmp_path / "empty") for a in argv]
    assert main([*argv, f"out={tmp_path / 'x'}"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_trajectory_plot_shows_the_first_successful_episode(tmp_path):
    from rasls.evaluation.methods import Method
    from rasls.evaluation.runner import episode_tasks, pick_trajectory_plots

    scenes = load_embedded("val")[:2]
    methods = [Method("frontier"), Method("random")]
    tasks = episode_tasks(methods, scenes, 3, 0, tmp_path)
    drawn = [t for t in tasks if t.render_png is not None]
    assert {t.scene.name for t in drawn} == {scenes[0].name} and len(drawn) == 6
    succeeded = {("frontier", 1), ("frontier", 2)}  # random never succeeds
    records = []
    for t in tasks:
        ok = (t.method.name, t.episode) in succeeded
        records.append(EpisodeRecord(t.method.name, t.scene.name, t.episode, t.seed, ok, False,
                                     0.5, 1, 1.0, 1.0, 0, 1.0))
        if t.render_png is not None:
            t.render_png.parent.mkdir(parents=True, exist_ok=True)
            t.render_png.write_text(f"{t.method.name} {t.episode}")
    chosen = pick_trajectory_plots(tasks, records, tmp_path)
    assert (tmp_path / "trajectory_frontier.png").read_text() == "frontier 1"
    assert (tmp_path / "trajectory_random.png").read_text() == "random 0"
    assert set(chosen) == {"frontier", "random"}


def test_a_floor_plan_png_is_evaluated_from_its_resolution_and_start(tmp_path):
    import cv2
    import numpy as np

    plan = np.full((60, 80), 255, dtype=np.uint8)  # a 4 x 3 m room at 0.05 m per pixel
    plan[:2, :] = plan[-2:, :] = plan[:, :2] = plan[:, -2:] = 0
    cv2.imwrite(str(tmp_path / "plan.png"), plan)
    out = tmp_path / "eval"
    assert main([f"scenes={tmp_path / 'plan.png'}", "resolution=0.05", "start=[1.0,1.5]",
                 "methods=[frontier]", "world.episode.max_decision_steps=1", f"out={out}"]) == 0
    row = next(csv.DictReader((out / "episodes.csv").open()))
    assert row["scene"] == "plan" and float(row["final_coverage"]) > 0.5
    run = json.loads((out / "run.json").read_text())
    assert run["scenes"] == ["plan"]


def test_a_reused_environment_gives_the_episode_of_a_fresh_one(tmp_path):
    import pickle

    from rasls.config import WorldConfig
    from rasls.evaluation.methods import Method
    from rasls.evaluation.runner import _EnvCache

    scene = _smallest_val_scene()
    cache = _EnvCache(size=2)
    try:  # a worker receives each task's scene as a new copy: the cache matches it by value
        env = cache.get(Method("frontier"), scene, WorldConfig())
        assert cache.get(Method("frontier"), pickle.loads(pickle.dumps(scene)),
                         WorldConfig()) is env
    finally:
        cache.close()
    rows = {}
    for name, argv in (("reused", ["episodes=2", "seed=0"]), ("fresh", ["episodes=1", "seed=1"])):
        assert main([f"scenes={scene.source}", "methods=[frontier]",
                     "world.episode.max_decision_steps=3", f"out={tmp_path / name}",
                     *argv]) == 0
        last = list(csv.DictReader((tmp_path / name / "episodes.csv").open()))[-1]
        rows[name] = {k: v for k, v in last.items()
                      if k not in ("episode", "planning_ms_per_decision")}
    assert rows["reused"] == rows["fresh"]


def test_method_errors_are_the_librarys_own_value_errors(tmp_path):
    from rasls.evaluation import Method, MethodError, UnknownMethodError, resolve_checkpoints
    from rasls.structured import UsageError

    with pytest.raises(UnknownMethodError, match="unknown method 'nope'") as unknown:
        Method("nope")
    with pytest.raises(MethodError, match="needs the checkpoint") as missing:
        resolve_checkpoints(["rasls"], str(tmp_path))
    for err in (unknown.value, missing.value):
        assert isinstance(err, ValueError) and not isinstance(err, UsageError)


def test_a_policy_of_another_slot_design_is_refused_naming_both(tmp_path, capsys):
    from rasls.evaluate import main

    policy = tiny_policy(tmp_path, "rasls", semantics=True, far_slots=0,
                         mask_visited_slots=False)
    args = [f"scenes={_smallest_val_scene().source}", "methods=[rasls]", f"checkpoint={policy}",
            "world.episode.max_decision_steps=1", "world.slam.backend=oracle",
            "animations=false"]
    assert main([*args, f"out={tmp_path / 'refused'}"]) == 2
    err = capsys.readouterr().err
    assert "20 slots: the 20 nearest neighbours" in err
    assert "12 nearest neighbours and 8 far targets 1.5 m apart" in err
    assert not (tmp_path / "refused" / "episodes.csv").exists()
    assert main([*args, "slots=paper", f"out={tmp_path / 'paper'}"]) == 0
    assert main([*args, "slots=any", f"out={tmp_path / 'any'}"]) == 0


def test_a_policy_with_the_path_feature_is_refused_on_the_reach_slots_and_runs_on_its_own(
        tmp_path, capsys):
    from rasls.evaluate import main

    policy = tiny_policy(tmp_path, "rasls", semantics=True, path_feature=True,
                         mask_visited_slots=False)
    args = [f"scenes={_smallest_val_scene().source}", "methods=[rasls]", f"checkpoint={policy}",
            "world.episode.max_decision_steps=1", "world.slam.backend=oracle",
            "animations=false"]
    assert main([*args, f"out={tmp_path / 'refused'}"]) == 2
    err = capsys.readouterr().err
    assert "graph paths per 10.0 m as a node feature" in err  # the file's chain, in words
    assert "'path_feature': True" in err
    assert main([*args, "slots=reach_path", f"out={tmp_path / 'own'}"]) == 0
    # A file that does not record the feature predates it: the default slots without it.
    old = tiny_policy(tmp_path / "old", "rasls", semantics=True)
    assert main([*args[:2], f"checkpoint={old}", *args[3:], f"out={tmp_path / 'old_out'}"]) == 0


def test_a_policy_trained_in_another_world_is_run_with_a_warning_naming_what_differs(tmp_path):
    import dataclasses
    import warnings

    from rasls.config import WorldConfig
    from rasls.evaluation.methods import resolve_checkpoints

    world = WorldConfig()
    recorded = {section: dataclasses.asdict(getattr(world, section))
                for section in ("robot", "lidar", "camera", "detector", "mapping")}
    same = tiny_policy(tmp_path / "same", "rasls", semantics=True,
                       world={**recorded, "slam": {"backend": "oracle"}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the whole recorded world, equal here: no warning
        (method,) = resolve_checkpoints(["rasls"], str(same), "reach_unvisited", world)
    assert method.checkpoint == same
    recorded["lidar"]["max_range_m"] = 5.0
    other = tiny_policy(tmp_path / "other", "rasls", semantics=True, world=recorded)
    with pytest.warns(UserWarning) as caught:
        resolve_checkpoints(["rasls"], str(other), "reach_unvisited", world)
    (message,) = [str(w.message) for w in caught]
    assert "lidar.max_range_m: 5.0 in training, 3.5 here" in message
    assert "camera" not in message and "robot" not in message


def test_a_policy_that_sees_the_budget_runs_and_is_warned_under_another_budget(tmp_path):
    import warnings

    from rasls.evaluation.methods import resolve_checkpoints

    trained_on_64 = tiny_policy(tmp_path / "b64", "rasls", semantics=True, budget_feature=True)
    from rasls.evaluate import evaluation_world

    world = evaluation_world()  # 32 decisions
    with pytest.warns(UserWarning, match="64-decision budget it was trained with; this "
                                         "evaluation allows 32"):
        resolve_checkpoints(["rasls"], str(trained_on_64), "any", world)
    trained_on_32 = tiny_policy(tmp_path / "b32", "rasls", semantics=True, budget_feature=True,
                                world={"slam": {"backend": "pose_graph"},
                                       "episode": {"max_decision_steps": 32}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolve_checkpoints(["rasls"], str(trained_on_32), "any", world)
    out = tmp_path / "eval"
    with pytest.warns(UserWarning, match="this evaluation allows 2, so the feature starts at 1"):
        assert main([f"scenes={_smallest_val_scene().source}", "methods=[rasls]",
                     f"checkpoint={trained_on_32}", "slots=any", "episodes=1",
                     "world.episode.max_decision_steps=2", "world.slam.backend=oracle",
                     "animations=false", f"out={out}"]) == 0
    (row,) = csv.DictReader((out / "episodes.csv").open())
    assert int(row["decision_steps"]) >= 1


def test_a_policy_without_the_visited_slot_mask_is_refused_by_the_default_naming_both(tmp_path):
    from rasls.evaluation.methods import MethodError, resolve_checkpoints

    for saved in (False, None):  # the reach design, and a file that predates the mask
        reach = tiny_policy(tmp_path / str(saved), "rasls", semantics=True,
                            mask_visited_slots=saved)
        with pytest.raises(MethodError) as refused:
            resolve_checkpoints(["rasls"], str(reach), "reach_unvisited")
        message = str(refused.value)
        # The file's design (no mask) and the asked one (the mask), each as a dict and in words.
        assert "'far_order': 'mixed'} (30 x 30 lattice" in message
        assert "'mask_visited_slots': True} (30 x 30 lattice" in message
        assert "most frontier in turn, visited nodes' slots masked" in message
        assert [m.name for m in resolve_checkpoints(["rasls"], str(reach), "reach")] == ["rasls"]


def test_a_policy_of_the_earlier_far_target_order_is_refused_naming_both(tmp_path):
    from rasls.evaluation.methods import MethodError, resolve_checkpoints

    legacy = tiny_policy(tmp_path, "rasls", semantics=True, far_order=None,
                         mask_visited_slots=None)
    with pytest.raises(MethodError) as refused:
        resolve_checkpoints(["rasls"], str(legacy), "reach")
    assert "8 far targets 1.5 m apart, most frontier first" in str(refused.value)
    assert "most frontier per metre and most frontier in turn" in str(refused.value)
    assert [m.name for m in resolve_checkpoints(["rasls"], str(legacy), "any")] == ["rasls"]


def test_every_seeds_policy_is_evaluated_and_pooled(tmp_path):
    seeds = tmp_path / "seeds"
    for seed in (2, 0):
        tiny_policy(seeds, "rasls", semantics=True).rename(seeds / f"rasls_seed{seed}.pt")
    (seeds / "ariadne_seed0.pt.bak").write_bytes(b"")  # neither a policy nor a seed's file
    out = tmp_path / "eval"
    assert main([f"scenes={_smallest_val_scene().source}", "methods=[frontier,rasls]",
                 f"checkpoint={seeds}", "episodes=2", "world.episode.max_decision_steps=1",
                 "world.slam.backend=oracle", "animations=false", f"out={out}"]) == 0
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert [(r["method"], r["policy"], r["episode"]) for r in rows] == [
        ("frontier", "", "0"), ("rasls", "seed0", "0"), ("rasls", "seed2", "0"),
        ("frontier", "", "1"), ("rasls", "seed0", "1"), ("rasls", "seed2", "1")]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rasls"]["policies"] == ["seed0", "seed2"]
    assert summary["rasls"]["episodes"] == 4 and summary["frontier"]["policies"] == [""]
    low, high = summary["rasls"]["ci95"]["final_coverage_mean"]
    assert low <= summary["rasls"]["final_coverage_mean"] <= high
    run = json.loads((out / "run.json").read_text())
    assert run["methods"] == {"frontier": None, "rasls": [str(seeds / "rasls_seed0.pt"),
                                                          str(seeds / "rasls_seed2.pt")]}
    table = (out / "table.md").read_text()
    assert "| Policies | Episodes |" in table and table.splitlines()[-1].endswith("| 2 | 4 |")
    # Every policy's episodes paired with frontier's runs of the same seeded episodes.
    paired = json.loads((out / "paired.json").read_text())
    assert paired["reference"] == "frontier" and list(paired["methods"]) == ["rasls"]
    assert paired["methods"]["rasls"]["paired_episodes"] == 4
    assert list(paired["methods"]["rasls"]["per_policy"]) == ["seed0", "seed2"]
    assert (out / "paired.md").read_text().count("| rasls") == 3  # pooled, then each seed


def test_a_folder_without_the_methods_policy_names_both_file_patterns(tmp_path):
    from rasls.evaluation import MethodError, resolve_checkpoints

    tiny_policy(tmp_path, "ariadne", semantics=False).rename(tmp_path / "ariadne_seed0.pt")
    with pytest.raises(MethodError, match=r"rasls\.pt, which does not exist \(nor does any "
                                          r"rasls_seed<N>\.pt"):
        resolve_checkpoints(["rasls"], str(tmp_path))
    (method,) = resolve_checkpoints(["ariadne"], str(tmp_path))
    assert method.policy == "seed0"
