"""Training: Hydra configs, compact replay, checkpoints, the collector, a tiny end-to-end run that
is killed and resumed, and the report."""

from __future__ import annotations

import contextlib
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
from conftest import composed

import rasls
from rasls.config import ConfigError
from rasls.models import make_actor, model_config
from rasls.training.checkpoint import CheckpointError, latest_checkpoint, load_checkpoint
from rasls.training.config import settings_from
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


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_and_validates(experiment):
    config = composed([f"experiment={experiment}"])
    settings = settings_from(config)
    assert settings.experiment_name == experiment
    chain = settings.env.chain
    if experiment in ("no_semantics", "ariadne"):
        assert not chain.semantics
    if experiment == "ariadne":  # ARiADNE's +20 finish against 1/50 per frontier cell
        assert chain.frontier_reward_scale > 0 and chain.map_reward_scale == 0
        assert chain.finish_bonus == pytest.approx(1000 * chain.frontier_reward_scale)
    else:
        assert chain.finish_bonus == 0.0
    if experiment == "paper":
        assert settings.model.preset == "paper"
        assert settings.optim.value_lr == pytest.approx(1e-5)
        assert settings.optim.alpha_lr == pytest.approx(1e-4)
        assert settings.optim.eval_max_decision_steps == 32
        assert chain.lattice_rows * chain.lattice_cols == 900
        assert (chain.travel_reading, chain.travel_scale) == ("episode", pytest.approx(0.03))
    else:  # every metre driven is paid once
        assert (chain.travel_reading, chain.travel_scale) == ("step", pytest.approx(0.3))


@pytest.mark.parametrize(("override", "needle"), [
    ("optim.batch_size=0", "optim.batch_size = 0: must be an integer >= 1"),
    ("collector.frames_per_batch=7", "multiple of collector.workers"),
    ("model.preset=huge", "model.preset = 'huge'"),
    ("env.world.lidar.num_beams=2", "env.world.lidar.num_beams = 2: must be an integer >= 4"),
    ("env.chain.lattice_rows=1", "env.chain.lattice_rows = 1: must be an integer >= 2"),
    ("+optim.bogus=1", "optim.bogus: unknown key; known keys here: actor_lr"),
    ("loss.gamma_per_second=1.5", "loss.gamma_per_second = 1.5: must be null or lie in (0, 1)"),
])
def test_bad_config_values_are_named(override, needle):
    """A range check names the key as the command line spells it."""
    with pytest.raises(ConfigError) as err:
        settings_from(composed([override]))
    assert needle in str(err.value)


@pytest.mark.parametrize(("override", "needle"), [
    ("optim.bogus=1", "optim.bogus"),
    ("env.chain.bogus=1", "env.chain.bogus"),
    ("optim.batch_size=abc", "optim.batch_size"),
    ("env.world.slam.loop_closure=maybe", "env.world.slam.loop_closure"),
])
def test_unknown_keys_and_wrong_types_are_refused_while_composing(override, needle):
    """The structured schema refuses them before any of the project's code runs."""
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException) as err:
        composed([override])
    assert needle in str(err.value) + str(err.value.__cause__)


def test_a_saved_partial_config_takes_the_defaults_of_the_keys_it_lacks():
    """Run folders written before the schema hold only the overridden world keys."""
    settings = settings_from({"env": {"world": {"slam": {"backend": "pose_graph"}}},
                              "optim": {"batch_size": 32}})
    assert settings.env.world.slam.backend == "pose_graph"
    assert settings.env.world.lidar == rasls.config.LidarConfig()
    assert settings.optim.batch_size == 32 and settings.optim.updates_per_batch == 8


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
                ("next", "neighbor_mask"), ("next", "reward"), ("next", "elapsed_s")):
        assert torch.equal(restored[key], stored[key]), key
    assert bool((restored["next", "elapsed_s"] > 0).any())  # the drives' seconds, for the loss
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
    from torchrl.weight_update import SharedMemWeightSyncScheme

    from rasls.training.start_method import using_start_method

    env_fn = functools.partial(rasls.make_env, "val", episode={"max_decision_steps": 4})
    actor = make_actor(model_config("cpu"), 5, 20)
    weight_sync = SharedMemWeightSyncScheme(atomic=True)  # what training uses
    with using_start_method("fork"):
        collector = MultiSyncCollector([env_fn, env_fn], policy=actor, frames_per_batch=8,
                                       total_frames=16, init_random_frames=8,
                                       cat_results="stack",
                                       weight_sync_schemes={"policy": weight_sync})
    collector.set_seed(0)
    try:
        batches = list(collector)
    finally:
        collector.shutdown()
        weight_sync.shutdown()
    assert len(batches) == 2
    for batch in batches:
        assert batch.shape == (2, 4)
        chosen = batch["action_mask"].gather(-1, batch["action"].unsqueeze(-1))
        assert chosen.all()


# ---------------------------------------------------------------------------- end to end
def _train_command(out_root: Path, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "rasls.train", *TINY, f"out_root={out_root}", *extra]


@pytest.mark.slow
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

    # The same command line resumes it: overrides equal to the saved config change nothing.
    resumed = subprocess.run(_train_command(tmp_path, ["collector.total_frames=64",
                                                       f"resume={run_dir}"]), env=env,
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert f"resumed {run_dir}" in resumed.stderr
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
    report = subprocess.run([sys.executable, "-m", "rasls.report", f"runs={tmp_path}"],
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


# ---------------------------------------------------------------------------- replay file size
def test_replay_file_grows_with_the_fill(tmp_path):
    """``save_replay`` writes the filled part only, not the whole preallocated storage."""
    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    capacity, row = 256, 1024  # transitions; float32 values per transition

    def saved_size(fill: int) -> int:
        buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity), batch_size=2)
        buffer.extend(TensorDict({"x": torch.randn(fill, row)}, [fill]))
        path = tmp_path / f"replay{fill}.pt"
        save_replay(buffer, path)
        again = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity), batch_size=2)
        load_replay(again, path)
        assert len(again) == fill and torch.equal(again[torch.arange(fill)]["x"],
                                                  buffer[torch.arange(fill)]["x"])
        return path.stat().st_size

    small, large = saved_size(4), saved_size(128)
    assert small < 4 * 4 * row * 4  # a few times the 4 rows, far from the 256-row capacity
    assert large > 16 * small


# ---------------------------------------------------------------------------- crash safety
def _tiny_buffer():
    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(8), batch_size=2)
    buffer.extend(TensorDict({"x": torch.arange(3.0)}, [3]))
    return buffer


@pytest.mark.parametrize("fail", ["replace:1", "replace:2", "rmtree:1", "rmtree:2", "save:2"])
def test_a_kill_between_checkpoint_steps_leaves_a_loadable_latest(tmp_path, monkeypatch, fail):
    """A checkpoint rewritten at the same frame count (or the next one) is killed between any
    two of its steps (simulated by raising there): ``latest`` still names a loadable one."""
    import shutil

    from rasls.training import checkpoint as ckpt

    module = torch.nn.Linear(2, 2)
    common = {"modules": {"net": module}, "config": {}, "replay_buffer": _tiny_buffer(),
              "keep": 2}
    ckpt.save_checkpoint(tmp_path, counters=ckpt.Counters(frames=8), **common)
    ckpt.save_checkpoint(tmp_path, counters=ckpt.Counters(frames=16), **common)
    name, nth = fail.split(":")
    real = {"replace": os.replace, "rmtree": shutil.rmtree, "save": torch.save}[name]
    calls = []

    def failing(*args, **kwargs):
        calls.append(args)
        if len(calls) == int(nth):
            raise KeyboardInterrupt("killed")
        return real(*args, **kwargs)

    target = {"replace": (ckpt.os, "replace"), "rmtree": (ckpt.shutil, "rmtree"),
              "save": (ckpt.torch, "save")}[name]
    monkeypatch.setattr(*target, failing)
    for frames in (16, 24):  # a rewrite of the newest, then a new one
        calls.clear()
        with contextlib.suppress(KeyboardInterrupt):
            ckpt.save_checkpoint(tmp_path, counters=ckpt.Counters(frames=frames), **common)
        folder = latest_checkpoint(tmp_path)
        state = load_checkpoint(folder)
        assert state["counters"]["frames"] in (16, 24)
        load_replay(_tiny_buffer(), folder / "replay.pt")
    monkeypatch.undo()
    ckpt.save_checkpoint(tmp_path, counters=ckpt.Counters(frames=32), **common)
    kept = sorted(p.name for p in (tmp_path / "checkpoints").iterdir() if p.is_dir()
                  and not p.name.startswith("."))
    assert len(kept) == 2 and kept[-1] == f"{32:010d}"


# ---------------------------------------------------------------------------- gradient clipping
def _sac_loss():
    from rasls.losses import SharedTrunkSACLoss
    from rasls.models import SharedActorCritic

    return SharedTrunkSACLoss(SharedActorCritic(model_config("cpu"), 5), gamma=0.99,
                              target_entropy="auto", target_entropy_weight=0.5, alpha_init=0.2)


def _grad_norm(optimiser):
    return float(torch.linalg.vector_norm(torch.stack(
        [torch.linalg.vector_norm(p.grad) for g in optimiser.param_groups for p in g["params"]])))


def test_each_network_is_clipped_by_its_own_norm():
    """A huge critic gradient does not shrink the actor's; 0 or null disables a clip."""
    from rasls.training.loop import clip_gradients, make_optimisers

    settings = settings_from(composed(
        ["optim.grad_clip_norm.actor=10", "optim.grad_clip_norm.value=1",
         "optim.grad_clip_norm.alpha=0"]))
    loss = _sac_loss()
    optimisers = make_optimisers(loss, settings.optim)
    assert set(optimisers) == {"actor", "value", "alpha"}
    scale = {"actor": 1e-3, "value": 1e3, "alpha": 1e3}
    for name, optimiser in optimisers.items():
        for group in optimiser.param_groups:
            for p in group["params"]:
                p.grad = torch.full_like(p, scale[name])
    before = {name: _grad_norm(o) for name, o in optimisers.items()}
    norms = clip_gradients(optimisers, settings.optim.clip_norms())
    assert norms == pytest.approx(before)
    assert _grad_norm(optimisers["actor"]) == pytest.approx(before["actor"])  # under its 10
    assert _grad_norm(optimisers["value"]) == pytest.approx(1.0, rel=1e-4)
    assert _grad_norm(optimisers["alpha"]) == pytest.approx(before["alpha"])  # not clipped


def test_gradient_clip_settings():
    one = settings_from(composed(["optim.grad_clip_norm=5"])).optim
    assert one.clip_norms() == {"actor": 5.0, "value": 5.0, "alpha": 5.0}
    off = settings_from(composed(["optim.grad_clip_norm=null"])).optim
    assert off.clip_norms() == {"actor": None, "value": None, "alpha": None}
    for bad, needle in (("optim.grad_clip_norm.actor=-1", "grad_clip_norm"),
                        ("+optim.grad_clip_norm.trunk=1", "trunk")):
        with pytest.raises(ConfigError, match=needle):
            settings_from(composed([bad]))


# ---------------------------------------------------------------------------- devices
@pytest.mark.parametrize(("name", "available", "expected"), [
    ("auto", True, "cuda"), ("auto", False, "cpu"), ("cpu", True, "cpu"),
    ("cuda:1", False, "cuda:1")])
def test_device_resolution(monkeypatch, name, available, expected):
    from rasls.training.config import resolve_device

    monkeypatch.setattr(torch.cuda, "is_available", lambda: available)
    assert resolve_device(name) == torch.device(expected)


@pytest.mark.parametrize("device", ["gpu", "cuda:x", "cuda:-1", "auto:0"])
def test_bad_devices_are_refused(device):
    with pytest.raises(ConfigError, match="device"):
        settings_from(composed([f"device={device}"]))


def test_the_cpu_policy_gets_the_learners_actor_weights():
    from tensordict import TensorDict

    from rasls.models import probabilistic_actor
    from rasls.training.loop import copy_actor_weights

    actor = probabilistic_actor(_sac_loss().network.actor, 20)
    policy = make_actor(model_config("cpu"), 5, 20)
    copy_actor_weights(actor, policy)
    with torch.no_grad():
        for value in actor.parameters():
            value.add_(0.5)
    copy_actor_weights(actor, policy)
    mine = TensorDict.from_module(policy)
    for key, value in TensorDict.from_module(actor).items(True, True):
        assert torch.equal(mine[key], value.detach().cpu()), key


# ---------------------------------------------------------------------------- reward terms
def test_reward_term_episode_sums_span_batches():
    """Per-worker running sums across batches; one row per ended episode."""
    from tensordict import TensorDict

    from rasls.training.loop import EpisodeTermSums

    def batch(terms, done):  # [workers=2, frames=3]
        terms = torch.tensor(terms, dtype=torch.float32)
        done = torch.tensor(done, dtype=torch.bool).unsqueeze(-1)
        return TensorDict({"next": {"done": done, "reward_terms": {"map": terms,
                                                                   "step": -terms}}}, [2, 3])

    sums = EpisodeTermSums()
    assert sums.update(batch([[1, 2, 3], [1, 1, 1]], [[0, 1, 0], [0, 0, 0]])) == [
        {"map": 3.0, "step": -3.0}]
    ended = sums.update(batch([[4, 5, 6], [1, 1, 1]], [[0, 0, 1], [1, 0, 0]]))
    assert ended == [{"map": 4.0, "step": -4.0}, {"map": 18.0, "step": -18.0}]
    row = sums.summary(ended)
    assert row["episode_reward_map_mean"] == pytest.approx(11.0)
    assert row["episode_reward_map_std"] == pytest.approx(7.0)
    assert sums.summary([]) == {}


# ---------------------------------------------------------------------------- logs after a resume
def test_scalar_logs_are_cut_back_to_the_checkpoint(tmp_path):
    from rasls.training.loop import truncate_scalar_logs

    scalars = tmp_path / "logs" / "scalars"
    scalars.mkdir(parents=True)
    (scalars / "loss.csv").write_text("8,1.0\n16,2.0\n24,3.0\n")
    (scalars / "late.csv").write_text("24,1.0\n")
    truncate_scalar_logs(tmp_path / "logs", 16)
    assert (scalars / "loss.csv").read_text() == "8,1.0\n16,2.0\n"
    assert (scalars / "late.csv").read_text() == ""


# ---------------------------------------------------------------------------- a run in process
def _csv_steps(path: Path) -> list[int]:
    return [int(line.split(",")[0]) for line in path.read_text().splitlines() if line]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A 16-frame run in this process (fork workers), recording every checkpoint write."""
    from rasls.train import run
    from rasls.training import loop

    run_dir = tmp_path_factory.mktemp("tiny") / "run"
    written: list[int] = []
    real = loop.save_checkpoint

    def recording(*args, **kwargs):
        written.append(kwargs["counters"].frames)
        return real(*args, **kwargs)

    loop.save_checkpoint = recording
    try:
        summary = run(composed(TINY), run_dir)
    finally:
        loop.save_checkpoint = real
    return run_dir, summary, written


def test_the_final_checkpoint_is_written_once(tiny_run):
    _, summary, written = tiny_run
    assert summary["frames"] == 16
    assert written == sorted(set(written)) and written[-1] == 16


def test_episode_reward_terms_are_logged(tiny_run):
    run_dir, _, _ = tiny_run
    scalars = run_dir / "logs" / "scalars"
    assert list(scalars.glob("episode_reward_*_mean.csv"))
    assert list(scalars.glob("episode_reward_*_std.csv"))


def test_the_saved_policy_is_the_learners_actor(tiny_run):
    from tensordict import TensorDict

    from rasls.models import load_policy

    run_dir, _, _ = tiny_run
    actor, _ = load_policy(run_dir / "policy.pt")
    state = load_checkpoint(latest_checkpoint(run_dir))["modules"]["loss"]
    mine = TensorDict.from_module(actor)
    for key, value in mine.items(True, True):
        assert key[:3] == ("module", "0", "module"), key  # ProbabilisticActor's own prefix
        assert torch.equal(value, state["network.actor." + ".".join(key[3:])]), key


def test_a_policy_trained_with_the_budget_feature_records_it(tmp_path):
    from rasls.models import load_policy
    from rasls.train import run

    run(composed([*TINY, "env.chain.budget_feature=true"]), tmp_path / "run")
    _, meta = load_policy(tmp_path / "run" / "policy.pt")
    assert meta["chain"]["budget_feature"] is True
    assert meta["num_features"] == 6  # four graph columns, the semantic code, the budget
    assert meta["world"]["episode"]["max_decision_steps"] == 4  # the budget it counts down


@pytest.fixture(scope="module")
def resumed_run(tiny_run, tmp_path_factory):
    """The tiny run as if killed after its first checkpoint (``latest`` names the 8-frame one,
    the logs go on to 16), resumed with ``collector.total_frames=24``."""
    import shutil

    from rasls.train import run

    run_dir = tmp_path_factory.mktemp("resumed") / "run"
    shutil.copytree(tiny_run[0], run_dir)
    (run_dir / "checkpoints" / "latest").write_text(f"{8:010d}\n")
    overrides = [*TINY, "collector.total_frames=24", f"resume={run_dir}"]
    summary = run(composed(overrides), tmp_path_factory.mktemp("unused") / "x", overrides)
    return run_dir, summary


def test_a_resumed_run_logs_each_step_once(resumed_run):
    run_dir, summary = resumed_run
    assert summary["frames"] == 24
    files = list((run_dir / "logs" / "scalars").glob("*.csv"))
    assert files
    for path in files:
        steps = _csv_steps(path)
        assert steps == sorted(set(steps)), path.name
    assert _csv_steps(run_dir / "logs" / "scalars" / "episodes.csv")[-1] == 24


def test_resume_overrides_are_applied_and_recorded(resumed_run):
    run_dir, _ = resumed_run
    resumes = yaml.safe_load((run_dir / "resumes.yaml").read_text())
    assert resumes[-1]["overrides"] == {"collector.total_frames": 24}
    assert resumes[-1]["frames"] == 8
    assert yaml.safe_load((run_dir / "config.yaml").read_text())["collector"]["total_frames"] \
        == 24


@pytest.mark.parametrize("override", ["optim.batch_size=8", "model.preset=paper",
                                      "experiment=rasls"])
def test_resume_refuses_overrides_that_change_the_run(resumed_run, override, capsys):
    from rasls.train import run

    run_dir, _ = resumed_run
    overrides = [override, f"resume={run_dir}"]
    before = {p: p.stat().st_mtime_ns for p in run_dir.rglob("*")}
    with pytest.raises(ConfigError, match=override.split("=")[0].replace(".", r"\.")):
        run(composed(overrides), run_dir.parent / "unused", overrides)
    assert {p: p.stat().st_mtime_ns for p in run_dir.rglob("*")} == before


def test_a_run_saved_before_a_slot_key_existed_resumes_with_the_design_it_trained_on():
    from rasls.train import resume_config

    saved = composed([])
    assert saved["env"]["chain"]["mask_visited_slots"]  # today's default
    for key in ("mask_visited_slots", "budget_feature", "far_order"):
        del saved["env"]["chain"][key]
    config, applied = resume_config(saved, composed([]), [])
    chain = settings_from(config).env.chain
    assert applied == {} and not chain.mask_visited_slots and not chain.budget_feature
    assert chain.far_order == "utility" and chain.far_slots == 8  # kept where it was saved
    assert "mask_visited_slots" not in saved["env"]["chain"]  # the saved config is not changed
    same, _ = resume_config(saved, composed(["env.chain.mask_visited_slots=false"]),
                            ["env.chain.mask_visited_slots=false"])
    assert same == config  # asking for the value it trained with is no change


def test_resume_says_what_it_resumed(tiny_run, tmp_path, capsys):
    import shutil

    from rasls.train import run

    run_dir = tmp_path / "run"
    shutil.copytree(tiny_run[0], run_dir)
    run({**composed(TINY), "resume": str(run_dir)}, tmp_path / "unused")
    err = capsys.readouterr().err
    assert f"resumed {run_dir}" in err and "16 frames" in err and "episodes" in err


def test_a_refused_config_creates_no_run_folder(tmp_path):
    out = subprocess.run([sys.executable, "-m", "rasls.train", "optim.batch_size=-3",
                          f"out_root={tmp_path / 'runs'}"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2 and "batch_size" in out.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_config_groups_docstring_example():
    """``configs/`` lies outside the doctest paths (it installs as ``rasls.configs``)."""
    import doctest

    import rasls.configs

    result = doctest.testmod(rasls.configs)
    assert result.attempted > 0 and result.failed == 0


def test_every_shipped_experiment_is_tested_and_listed_by_help():
    from rasls.train import experiments

    assert experiments() == sorted(EXPERIMENTS)


@pytest.mark.parametrize(("overrides", "far_slots", "path_feature"), [
    ([], 8, False), (["chain=paper"], 0, False), (["experiment=paper"], 0, False),
    (["chain=paper", "env.chain.far_slots=4"], 4, False), (["chain=reach_path"], 8, True),
    (["chain=reach_unvisited"], 8, False), (["chain=reach"], 8, False)])
def test_the_chain_group_picks_the_decision_slots(overrides, far_slots, path_feature):
    chain = settings_from(composed(overrides)).env.chain
    assert (chain.neighbours, chain.far_slots, chain.path_feature) == (20, far_slots,
                                                                       path_feature)
    # The default is the visited-slot design; the paper's graph and the reach ablations lack it.
    assert chain.mask_visited_slots == (overrides in ([], ["chain=reach_unvisited"]))


def test_help_lists_the_decision_slot_designs(capsys):
    from rasls.train import main

    main(["--help"])
    assert "(the config group chain, applied before env.chain.* keys): paper, reach, " \
        "reach_path, reach_unvisited." \
        in capsys.readouterr().out
