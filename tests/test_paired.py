"""Methods against a reference episode by episode: worked examples, joining evaluations, the
command line."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasls.evaluation.episodes import EpisodeRecord
from rasls.evaluation.paired import join_episodes, paired_comparison, paired_markdown
from rasls.paired import main


def record(method: str, scene: str, episode: int, time_s: float, success: bool = True,
           policy: str = "", seed: int | None = None) -> EpisodeRecord:
    return EpisodeRecord(method=method, scene=scene, episode=episode,
                         seed=episode if seed is None else seed, success=success,
                         crashed=False, final_coverage=0.96 if success else 0.9,
                         decision_steps=10, exploration_time_s=time_s,
                         path_length_m=time_s / 4, collisions=0,
                         planning_ms_per_decision=1.0, ate_rmse_m=0.03, map_accuracy=0.96,
                         policy=policy)


def write_csv(folder: Path, records: list[EpisodeRecord]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=EpisodeRecord.CSV_FIELDS)
        writer.writeheader()
        for r in records:
            writer.writerow(r.csv_row())
    return folder


FRONTIER = [record("frontier", "a", 0, 100.0), record("frontier", "a", 1, 120.0),
            record("frontier", "b", 0, 300.0), record("frontier", "b", 1, 280.0, success=False)]


def test_differences_by_hand():
    # seed0: -10, +20, -30, +40 s; seed1: +10, +10, +10, +10 s against frontier's episodes.
    seed0 = [record("rasls", "a", 0, 90.0, policy="seed0"),
             record("rasls", "a", 1, 140.0, policy="seed0"),
             record("rasls", "b", 0, 270.0, policy="seed0"),
             record("rasls", "b", 1, 320.0, policy="seed0")]
    seed1 = [record("rasls", s, e, t + 10.0, policy="seed1")
             for s, e, t in (("a", 0, 100.0), ("a", 1, 120.0), ("b", 0, 300.0), ("b", 1, 280.0))]
    row = paired_comparison(FRONTIER + seed0 + seed1, "frontier")["rasls"]
    assert row["paired_episodes"] == 8 and row["episodes"] == 8
    assert row["time_s_difference"]["mean"] == pytest.approx(7.5)  # (20 + 40) / 8
    low, high = row["time_s_difference"]["low"], row["time_s_difference"]["high"]
    assert -30.0 <= low <= 7.5 <= high <= 40.0
    assert row["faster"] == 2  # seed0's -10 and -30 s
    # frontier failed b/1; both seeds succeeded there: +1/8 of the episodes each.
    assert row["success_difference"]["mean"] == pytest.approx(2 / 8)
    assert row["per_policy"]["seed0"]["time_s_difference"] == pytest.approx(5.0)
    assert row["per_policy"]["seed1"]["time_s_difference"] == pytest.approx(10.0)
    assert row["path_m_difference"]["mean"] == pytest.approx(7.5 / 4)
    table = paired_markdown({"rasls": row}, "frontier")
    assert "| rasls | 2 | 8 |" in table and "| +7.5 (" in table and "| 2 of 8 |" in table
    assert "| rasls, seed1 | 1 | 4 | 100.0 | 210.0 |" in table  # (110+130+310+290)/4


def test_only_episodes_with_the_same_seed_are_paired():
    other_seed = [record("dude", "a", 0, 50.0, seed=7), record("dude", "a", 1, 130.0)]
    row = paired_comparison(FRONTIER + other_seed, "frontier")["dude"]
    assert row["paired_episodes"] == 1 and row["time_s_difference"]["mean"] == 10.0
    assert row["episodes"] == 2 and row["time_s"]["mean"] == 90.0
    alone = paired_comparison([*FRONTIER, record("dude", "c", 0, 1.0)], "frontier")["dude"]
    assert alone["paired_episodes"] == 0 and "time_s_difference" not in alone
    assert "| dude | 1 | 1 |" in paired_markdown({"dude": alone}, "frontier")


def test_a_reference_with_several_seeds_counts_with_its_mean_on_each_episode():
    reference = [record("no_semantics", "a", 0, 100.0, policy="seed0"),
                 record("no_semantics", "a", 0, 140.0, policy="seed1", success=False)]
    row = paired_comparison([*reference, record("rasls", "a", 0, 110.0, policy="seed0")],
                            "no_semantics")["rasls"]
    assert row["time_s_difference"]["mean"] == pytest.approx(-10.0)  # 110 - (100 + 140) / 2
    assert row["success_difference"]["mean"] == pytest.approx(0.5)
    assert row["faster"] == 1 and row["paired_episodes"] == 1


def test_a_missing_reference_is_refused_naming_the_methods():
    with pytest.raises(ValueError, match=r"'dude' is not among the episodes.*frontier"):
        paired_comparison(FRONTIER, "dude")


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(1.0, 900.0), min_size=2, max_size=10))
def test_the_difference_does_not_depend_on_the_order_of_the_rows(times):
    rows = ([record("frontier", f"s{i}", 0, 100.0) for i in range(len(times))]
            + [record("rasls", f"s{i}", 0, t, policy="seed0") for i, t in enumerate(times)])
    forward = paired_comparison(rows, "frontier")["rasls"]["time_s_difference"]
    backward = paired_comparison(rows[::-1], "frontier")["rasls"]["time_s_difference"]
    assert forward == pytest.approx(backward)
    assert forward["mean"] == pytest.approx(sum(times) / len(times) - 100.0)
    assert forward["low"] <= forward["mean"] + 1e-9 and forward["mean"] <= forward["high"] + 1e-9


def test_evaluations_are_joined_and_a_shared_episode_counted_once(tmp_path):
    first = write_csv(tmp_path / "first",
                      [*FRONTIER, record("rasls", "a", 0, 90.0, policy="seed0")])
    later = write_csv(tmp_path / "later",
                      [*FRONTIER[:1], record("rasls", "a", 0, 80.0, policy="seed1")])
    joined = join_episodes([first, later / "episodes.csv"])
    assert len(joined) == 6
    assert [r.policy for r in joined if r.method == "rasls"] == ["seed0", "seed1"]
    assert joined[0] == FRONTIER[0]  # every CSV field read back with its type


def test_a_probe_is_compared_under_its_own_name(tmp_path, capsys):
    seeds = write_csv(tmp_path / "seeds",
                      [*FRONTIER, record("rasls", "a", 0, 90.0, policy="seed0")])
    probe = write_csv(tmp_path / "probe", [record("rasls", "a", 0, 70.0)])
    assert main([f"runs=[{seeds},{probe}@rasls_probe]"]) == 0
    table = capsys.readouterr().out
    assert "| rasls | 1 | 1 |" in table and "| rasls_probe | 1 | 1 |" in table
    assert "| -30.0 (-30.0..-30.0) |" in table  # 70 s against frontier's 100 s
    # Against the method it varies: the seeds' rasls is the reference, the probe keeps its name.
    assert main([f"runs=[{seeds},{probe}@rasls_probe]", "reference=rasls"]) == 0
    assert "| rasls_probe | 1 | 1 |" in capsys.readouterr().out
    both = write_csv(tmp_path / "both", [record("ariadne", "a", 0, 1.0),
                                         record("rasls", "a", 0, 2.0)])
    with pytest.raises(ValueError, match=r"both: naming its method 'x' needs exactly one learned "
                                         r"method in it, found \['ariadne', 'rasls'\]"):
        join_episodes([both], ["x"])


def test_probes_evaluated_one_seed_at_a_time_join_as_the_seeds_of_one_method(tmp_path, capsys):
    first = write_csv(tmp_path / "first", [*FRONTIER[:2], record("rasls", "a", 0, 90.0),
                                           record("rasls", "a", 1, 100.0)])
    second = write_csv(tmp_path / "second", [record("rasls", "a", 0, 70.0),
                                             record("rasls", "a", 1, 80.0)])
    with pytest.raises(ValueError, match=r"disagree on exploration_time_s"):
        join_episodes([first, second], ["probe", "probe"])  # one label, two policies
    joined = join_episodes([first, second], ["probe/seed0", "probe/seed1"])
    row = paired_comparison(joined, "frontier")["probe"]
    # Against frontier's 100 and 120 s: -10 and -20 s for seed 0, -30 and -40 s for seed 1.
    assert row["policies"] == ["seed0", "seed1"] and row["paired_episodes"] == 4
    assert row["time_s_difference"]["mean"] == pytest.approx(-25.0)
    assert main([f"runs=[{first}@probe/seed0,{second}@probe/seed1]"]) == 0
    assert "| probe | 2 | 4 |" in capsys.readouterr().out
    for bad in ("probe/", "/seed0"):
        with pytest.raises(ValueError, match=f"first: a variant is named .*got '{bad}'"):
            join_episodes([first], [bad])


def test_disagreeing_evaluations_are_refused_naming_both_files(tmp_path):
    first = write_csv(tmp_path / "first", FRONTIER)
    other = write_csv(tmp_path / "other", [record("frontier", "a", 0, 101.0)])
    with pytest.raises(ValueError, match=r"first.*other.*\('frontier', '', 'a', 0\).*"
                                         r"exploration_time_s \(100.0 against 101.0\)"):
        join_episodes([first, other])


def test_malformed_files_are_refused_naming_the_file_line_and_column(tmp_path):
    folder = write_csv(tmp_path / "bad", FRONTIER)
    text = (folder / "episodes.csv").read_text().replace("True", "yes", 1)
    (folder / "episodes.csv").write_text(text)
    with pytest.raises(ValueError, match=r"episodes.csv, line 2: column 'success' must be of "
                                         r"type bool, got 'yes'"):
        join_episodes([folder])
    (folder / "episodes.csv").write_text("method,scene\nfrontier,a\n")
    with pytest.raises(ValueError, match="line 2: no 'policy' column"):
        join_episodes([folder])
    twice = write_csv(tmp_path / "twice", FRONTIER + FRONTIER[:1])
    with pytest.raises(ValueError, match="lines 2 and 6 both hold episode"):
        join_episodes([twice])
    with pytest.raises(ValueError, match="no such file"):
        join_episodes([tmp_path / "nowhere"])


def test_command_line_writes_the_table_and_refuses_bad_input(tmp_path, capsys):
    first = write_csv(tmp_path / "first", FRONTIER)
    later = write_csv(tmp_path / "later", [record("dude", "a", 0, 90.0)])
    out = tmp_path / "out"
    assert main([f"runs=[{first},{later}]", f"out={out}"]) == 0
    assert "| dude | 1 | 1 |" in capsys.readouterr().out
    saved = json.loads((out / "paired.json").read_text())
    assert saved["reference"] == "frontier"
    assert saved["methods"]["dude"]["time_s_difference"]["mean"] == -10.0
    assert (out / "paired.md").read_text().startswith("| method |")
    assert main([f"runs=[{first}]", "reference=dude"]) == 2
    assert "the reference method 'dude' is not among" in capsys.readouterr().err
    assert main(["runs=[]"]) == 2
    assert "runs" in capsys.readouterr().err
