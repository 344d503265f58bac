"""Training: Hydra configs, compact replay, checkpoints, the collector, a tiny end-to-end run that
is killed and resumed, and the report."""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import rasls
from rasls.config import ConfigError
from rasls.models import make_actor, model_config
from rasls.training.checkpoint import CheckpointError, latest_checkpoint, load_checkpoint
from rasls.training.config import TrainSettings
from rasls.training.replay import (
    bytes_per_transition,
    load_replay,
    make_replay_buffer,
    save_replay,
    transition_keys,
)
from rasls.transforms import GraphAugmentation

EXPERIMENTS = ("default", "rasls", "no_semantics", "ariadne", "paper")
TINY = ["env.world.episode.max_decision_steps=4", "collector.workers=2",
        "collector.frames_per_batch=8", "collector.total_frames=16",
        "collector.init_random_frames=8", "collector.start_method=fork", "optim.batch_size=4",
        "optim.updates_per_batch=1", "optim.eval_every_batches=2", "optim.eval_episodes=1",
        "optim.eval_max_decision_steps=2", "optim.checkpoint_every_batches=1",
        "optim.replay_capacity=64", "logger.progress_bar=false", "logger.tensorboard=false"]


def composed(overrides: list[str]) -> dict:
    with initialize_config_module("rasls.configs", version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    config = OmegaConf.to_container(cfg, resolve=True)
    config.pop("hydra", None)
    return config


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_and_validates(experiment):
    config = composed([f"experiment={experiment}"])
    settings = TrainSettings.from_dict(config)
    assert settings.experiment_name == experiment
    chain = settings.env.chain_config()
    if experiment in ("no_semantics", "ariadne"):
        assert not chain.semantics
    if experiment == "ariadne":
        assert chain.frontier_reward_scale > 0 and chain.map_reward_scale == 0
    if experiment == "paper":
        assert settings.model.preset == "paper"
        assert settings.optim.value_lr == pytest.approx(1e-5)
        assert settings.optim.alpha_lr == pytest.approx(1e-4)
        assert settings.optim.eval_max_decision_steps == 32
        assert chain.lattice_rows * chain.lattice_cols == 900


@pytest.mark.parametrize(("override", "needle"), [
    ("optim.batch_size=0", "OptimSection.batch_size"),
    ("+optim.bogus=1", "unknown key(s) ['bogus']"),
    ("+env.chain.bogus=1", "env.chain: unknown key(s) ['bogus']"),
    ("collector.frames_per_batch=7", "multiple of collector.workers"),
    ("model.preset=huge", "model.preset"),
])
def test_bad_config_values_are_named(override, needle):
    with pytest.raises(ConfigError) as err:
        TrainSettings.from_dict(composed([override]))
    assert needle in str(err.value)


# ---------------------------------------------------------------------------- replay
@pytest.fixture(scope="module")
def rollout():
    env = rasls.make_env("val", episode={"max_decision_steps": 6})
    env.set_seed(3)
    data = env.rollout(6, break_when_any_done=False)
    graph = next(t for t in env.transform if isinstance(t, GraphAugmentation))
    env.close()
    return data, graph


def test_replay_restores_the_graph_exactly_and_stays_small(rollout, tmp_path):
    data, graph = rollout
    stored = data.select(*transition_keys()).clone()
    buffer = make_replay_buffer(graph, capacity=16, batch_size=4)
    buffer.extend(stored.clone())
    assert len(buffer) == 6
    restored = buffer[torch.arange(6)]
    for key in (*[k for k in transition_keys() if isinstance(k, str)], ("next", "neighbors"),
                ("next", "neighbor_mask"), ("next", "reward")):
        assert torch.equal(restored[key], stored[key]), key
    assert bytes_per_transition(buffer) <= 64 * 1024
    assert "belief" not in restored and ("next", "semantic") not in restored
    # saved and loaded: same contents, same writer cursor
    save_replay(buffer, tmp_path / "replay.pt")
    again = make_replay_buffer(graph, capacity=16, batch_size=4)
    load_replay(again, tmp_path / "replay.pt")
    assert len(again) == 6 and again.writer.state_dict() == buffer.writer.state_dict()
    assert torch.equal(again[torch.arange(6)]["neighbors"], stored["neighbors"])


def test_collector_with_two_workers_yields_only_valid_masked_actions():
    from torchrl.collectors import MultiSyncCollector

    torch.multiprocessing.set_start_method("fork", force=True)
    env_fn = functools.partial(rasls.make_env, "val", episode={"max_decision_steps": 4})
    actor = make_actor(model_config("cpu"), 5, 20)
    collector = MultiSyncCollector([env_fn, env_fn], policy=actor, frames_per_batch=8,
                                   total_frames=16, init_random_frames=8, cat_results="stack")
    collector.set_seed(0)
    try:
        batches = list(collector)
    finally:
        collector.shutdown()
    assert len(batches) == 2
    for batch in batches:
        assert batch.shape == (2, 4)
        chosen = batch["action_mask"].gather(-1, batch["action"].unsqueeze(-1))
        assert chosen.all()


# ---------------------------------------------------------------------------- end to end
def _train_command(out_root: Path, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "rasls.train", *TINY, f"out_root={out_root}", *extra]


def test_tiny_training_is_killed_resumes_and_continues_with_equal_counters(tmp_path):
    """The run is killed (SIGKILL) after its first checkpoint; ``resume=`` continues from that
    checkpoint's counters to the configured frame count, and the report builds from it and a
    second run."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    killed = subprocess.Popen(_train_command(tmp_path, ["collector.total_frames=64"]), env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              start_new_session=True)
    deadline = time.monotonic() + 240
    run_dir = None
    while time.monotonic() < deadline and killed.poll() is None:
        found = list(tmp_path.glob("default/*/checkpoints/latest"))
        if found:
            run_dir = found[0].parent.parent
            break
        time.sleep(0.2)
    assert run_dir is not None, killed.stderr.read().decode()[-2000:] if killed.poll() else ""
    os.killpg(killed.pid, signal.SIGKILL)  # the trainer and its collector workers
    killed.wait()
    saved = load_checkpoint(latest_checkpoint(run_dir))
    frames_at_kill = saved["counters"]["frames"]
    assert 0 < frames_at_kill < 64

    resumed = subprocess.run(_train_command(tmp_path, [f"resume={run_dir}"]), env=env,
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["frames"] == 64
    history = json.loads((run_dir / "history.json").read_text())
    frames = [row["frames"] for row in history["history"]]
    assert frames == sorted(set(frames)) and frames[-1] == 64
    assert saved["counters"]["batches"] + (64 - frames_at_kill) // 8 == summary["batches"]
    assert (run_dir / "learning_curve.png").stat().st_size > 0
    assert (run_dir / "logs").is_dir()

    # A checkpoint that does not match the run's config is refused, and nothing is written.
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    (run_dir / "config.yaml").write_text(yaml.safe_dump({**config, "model": {"preset": "paper"}}))
    before = {p: p.stat().st_mtime_ns for p in run_dir.rglob("*")}
    from rasls.train import run

    with pytest.raises(CheckpointError, match="trained with model"):
        run({"resume": str(run_dir)}, tmp_path / "unused")
    assert {p: p.stat().st_mtime_ns for p in run_dir.rglob("*")} == before

    # A second tiny run (another seed), then the report over both.
    second = subprocess.run(_train_command(tmp_path, ["seed=1"]), env=env, capture_output=True,
                            text=True, timeout=300)
    assert second.returncode == 0, second.stderr[-3000:]
    report = subprocess.run([sys.executable, "-m", "rasls.report", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert report.returncode == 0, report.stderr
    table = json.loads((tmp_path / "report.json").read_text())
    assert table["default"]["seeds"] == [0, 1]
    assert (tmp_path / "fig7_explored_area.png").stat().st_size > 0


def test_resume_refuses_a_corrupt_checkpoint_and_writes_nothing(tmp_path):
    run_dir = tmp_path / "run"
    (run_dir / "checkpoints" / "0000000008").mkdir(parents=True)
    (run_dir / "checkpoints" / "0000000008" / "state.pt").write_bytes(b"not a checkpoint")
    (run_dir / "checkpoints" / "latest").write_text("0000000008\n")
    config = composed(TINY)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(config))
    before = {p: p.stat().st_mtime_ns for p in run_dir.rglob("*")}
    from rasls.train import run

    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        run({**config, "resume": str(run_dir)}, tmp_path / "unused")
    assert {p: p.stat().st_mtime_ns for p in run_dir.rglob("*")} == before
    assert not (tmp_path / "unused").exists()


def test_resume_refuses_a_folder_without_a_run(tmp_path):
    from rasls.train import run

    with pytest.raises(CheckpointError, match=r"no config\.yaml"):
        run({**composed(TINY), "resume": str(tmp_path)}, tmp_path / "unused")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(composed(TINY)))
    with pytest.raises(CheckpointError, match="no checkpoint yet"):
        run({**composed(TINY), "resume": str(tmp_path)}, tmp_path / "unused")


def test_greedy_evaluation_visits_every_evaluation_scene():
    from rasls.env.gym import resolve_scenes
    from rasls.training.loop import greedy_evaluation

    envs = [rasls.make_env(scene) for scene in resolve_scenes("val")[:2]]
    try:
        out = greedy_evaluation(envs, None, episodes=2, max_steps=1, seed=0)
        assert all(env.base_env.sim is not None for env in envs)  # both were reset and run
        assert out["eval_length"] == 1.0 and 0.0 < out["eval_coverage"] < 1.0
    finally:
        for env in envs:
            env.close()
