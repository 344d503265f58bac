"""The evaluation runner and the benchmark's command line: metrics, outputs, bad input."""

from __future__ import annotations

import csv
import json

import pytest

from rasls.baselines.frontier import NearestFrontierPlanner
from rasls.bench import main as bench_main
from rasls.env import RASLSEnv
from rasls.evaluate import EpisodeRecord, main, run_episode, summarise, table_markdown
from rasls.scene.embedded import load_embedded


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
    assert header.count("|") == rule.count("|") == row.count("|") == 11
    assert row.startswith("| frontier | 100.00 | 100.00 | 100.00 | 0.00 | 20.00")
    assert row.endswith("| 100.0 |")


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
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert len(rows) == 1 and rows[0]["method"] == "frontier" and rows[0]["success"] == "True"
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["frontier"]) >= {"episodes", "success_rate", "exploration_time_s",
                                        "path_length_m", "collisions_per_episode",
                                        "coverage_per_step", "planning_ms_per_decision"}


def test_pose_graph_evaluation_reports_trajectory_error_and_map_accuracy(tmp_path):
    scene = str(min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1]).source)
    out = tmp_path / "eval"
    assert main([f"scenes={scene}", "methods=[frontier]", "episodes=1", "max_steps=3",
                 "slam=pose_graph", f"out={out}"]) == 0
    row = next(csv.DictReader((out / "episodes.csv").open()))
    # Noisy odometry corrected by scan matching: a small error, but not the oracle's zero.
    assert 0.0 < float(row["ate_rmse_m"]) < 0.2
    assert 0.9 < float(row["map_accuracy"]) <= 1.0
    summary = json.loads((out / "summary.json").read_text())["frontier"]
    assert summary["ate_rmse_m_mean"] == pytest.approx(float(row["ate_rmse_m"]), abs=1e-3)


@pytest.mark.parametrize("argv", [
    ["methods=[nope]"], ["methods=[]"], ["episodes=0"], ["seed=-1"], ["max_steps=-3"],
    ["scenes=/nonexistent/folder"], ["colour=blue"], ["episodes"], ["slam=gmapping"],
])
def test_command_line_refuses_bad_input(argv, tmp_path, capsys):
    assert main([*argv, f"out={tmp_path / 'x'}"]) == 2
    assert "rasls.evaluate:" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("argv", [["repeats=0"], ["steps=0"], ["camera=160by120"], ["x=1"]])
def test_bench_refuses_bad_input(argv, capsys):
    assert bench_main(argv) == 2
    assert "rasls.bench:" in capsys.readouterr().err


@pytest.mark.slow
def test_frontier_explores_every_validation_scene(tmp_path):
    assert main(["scenes=val", "methods=[frontier]", "episodes=1", f"out={tmp_path}"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["frontier"]["success_rate"] == 1.0
