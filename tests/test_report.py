"""``rasls.report``: the Fig. 7 curves and the per-experiment table from run folders."""

from __future__ import annotations

import json

import pytest
import yaml

from rasls.report import report


def _run(folder, experiment: str, seed: int, lengths: list[int], coverages: list[float]) -> None:
    folder.mkdir(parents=True)
    (folder / "config.yaml").write_text(yaml.safe_dump({"experiment_name": experiment,
                                                        "seed": seed}))
    episodes = [{"frames": 8 * (i + 1), "coverage": c, "success": float(c >= 0.95),
                 "length": n, "return": 0.0}
                for i, (n, c) in enumerate(zip(lengths, coverages, strict=True))]
    (folder / "history.json").write_text(json.dumps(
        {"episodes": episodes, "evaluations": [{"eval_coverage": 0.9, "frames": 8}]}))


def test_the_table_averages_the_last_episodes_of_each_seed_then_over_seeds(tmp_path):
    _run(tmp_path / "a", "rasls", 0, [30, 10, 6], [0.8, 0.96, 0.97])
    _run(tmp_path / "b", "rasls", 1, [20, 12, 8], [0.9, 0.95, 0.5])
    _run(tmp_path / "c", "no_semantics", 0, [40, 40], [0.6, 0.7])
    table = report(tmp_path, tmp_path / "out", window=2)
    rasls = table["rasls"]
    assert rasls["seeds"] == [0, 1] and rasls["episodes"] == [3, 3]
    # Seed 0's last two episodes: 8 decisions, seed 1's: 10; mean 9, std 1.
    assert rasls["train_decisions"] == pytest.approx({"mean": 9.0, "std": 1.0})
    # Success over the last two: seed 0 1.0, seed 1 0.5.
    assert rasls["train_success"] == pytest.approx({"mean": 0.75, "std": 0.25})
    assert table["no_semantics"]["train_decisions"] == pytest.approx({"mean": 40.0, "std": 0.0})
    assert (tmp_path / "out" / "fig7_explored_area.png").stat().st_size > 0
    assert "| rasls | [0, 1] | [3, 3] |" in (tmp_path / "out" / "report.md").read_text()
    assert json.loads((tmp_path / "out" / "report.json").read_text()) == table


def test_a_folder_without_runs_is_refused_naming_it(tmp_path):
    with pytest.raises(ValueError, match=f"{tmp_path}: no training runs"):
        report(tmp_path, tmp_path / "out", window=2)
