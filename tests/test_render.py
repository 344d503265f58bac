"""``python -m rasls.render`` and :mod:`rasls.evaluation.animation`: episodes as animations."""

from __future__ import annotations

import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageSequence

from rasls.evaluate import EvaluateArgs
from rasls.evaluation import animation
from rasls.render import EXIT_OK, EXIT_USAGE, RenderArgs, main
from tests.conftest import box_room, tiny_policy

DECISIONS = 3


def gif_frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as gif:
        return [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(gif)]


@pytest.fixture(scope="module")
def room_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from rasls.scene.loader import save_scene

    path = tmp_path_factory.mktemp("scene") / "room.yaml"
    # A 6 x 4 m room the lidar cannot see whole from the start: the belief grows as it drives.
    save_scene(box_room(6.0, 4.0, start=(1.0, 1.0, 0.0), name="room"), path)
    return path


def test_a_frontier_episode_becomes_a_gif_with_a_frame_per_decision(tmp_path, room_scene,
                                                                    capsys):
    out = tmp_path / "deep" / "episode.gif"
    code = main(["method=frontier", f"scenes={room_scene}", "seed=1",
                 f"world.episode.max_decision_steps={DECISIONS}", "world.slam.backend=oracle",
                 f"out={out}"])
    assert code == EXIT_OK, capsys.readouterr().err
    decisions = int(capsys.readouterr().out.split(": ")[1].split()[0])
    assert 1 <= decisions <= DECISIONS
    frames = gif_frames(out)
    assert len(frames) == decisions + 1  # one per decision and the end
    assert frames[0].shape[:2] == (animation.FIGURE_SIZE_IN[1] * animation.DPI,
                                   animation.FIGURE_SIZE_IN[0] * animation.DPI)
    # The picture changes from frame to frame (the robot moves, the belief grows), and the
    # frames are pictures, not blanks.
    assert all(np.abs(a.astype(int) - b).sum() > 0 for a, b in itertools.pairwise(frames))
    assert all(len(np.unique(f.reshape(-1, 3), axis=0)) > 8 for f in frames)


def test_the_recorder_keeps_graph_choice_and_growing_belief(room_scene):
    from rasls.config import WorldConfig
    from rasls.evaluation.methods import Method
    from rasls.mapping.cells import UNKNOWN
    from rasls.scene.formats import load_scene

    record, episode = animation.record_episode(Method("random"), load_scene(room_scene),
                                               WorldConfig(), seed=0)
    assert len(episode.frames) == record.decision_steps + 1
    known = [int((f.belief.unpack() != UNKNOWN).sum()) for f in episode.frames]
    assert known[-1] > known[0]  # the belief grew (a SLAM correction may shrink it a little)
    for frame in episode.frames[:-1]:
        assert frame.target_xy is not None and len(frame.driven_xy) > 0
        assert len(frame.nodes) > 0 and len(frame.edges) > 0
        assert set(frame.edges.ravel()) <= set(frame.nodes)  # edges join active nodes
    assert episode.frames[-1].target_xy is None
    assert [f.decision for f in episode.frames] == list(range(len(episode.frames)))


@pytest.mark.parametrize(("argv", "message"), [
    (["method=nope"], "method=nope: unknown"),
    (["method=rasls"], "need checkpoint"),
    (["out={tmp}/x.avi"], "out={tmp}/x.avi"),
    (["out={tmp}/file.txt/x.gif"], "cannot create its folder"),
    (["scene=no_such_scene"], "scene='no_such_scene'"),
    (["scenes={tmp}/missing.yaml"], "scenes={tmp}/missing.yaml"),
    (["seed=-1"], "seed = -1"),
    (["fps=0"], "fps = 0.0: must be positive"),
    (["colour=red"], "colour: unknown key"),
])
def test_bad_input_exits_2_naming_the_key(tmp_path, capsys, argv, message):
    (tmp_path / "file.txt").write_text("a file, not a folder")
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert main([*argv] if any(a.startswith("out=") for a in argv)
                else [*argv, f"out={tmp_path / 'x.gif'}"]) == EXIT_USAGE
    assert message.format(tmp=tmp_path) in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists()


def test_a_folder_of_several_seeds_policies_is_refused(tmp_path, capsys):
    for seed in (0, 1):
        tiny_policy(tmp_path, "rasls", semantics=True).rename(tmp_path / f"rasls_seed{seed}.pt")
    assert main(["method=rasls", f"checkpoint={tmp_path}", f"out={tmp_path / 'x.gif'}"]) \
        == EXIT_USAGE
    assert "holds 2 seeds' policies of rasls; an animation shows one" in capsys.readouterr().err


def test_mp4_without_ffmpeg_is_refused_with_the_remedy(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(animation, "ffmpeg_executable", lambda: None)
    assert main([f"out={tmp_path / 'x.mp4'}"]) == EXIT_USAGE
    assert "needs ffmpeg" in capsys.readouterr().err


def test_help_lists_every_key_with_its_default_without_loading_torch():
    done = subprocess.run([sys.executable, "-c", "import sys; from rasls.render import main; "
                           "main(['--help']); print('torch' in sys.modules)"],
                          capture_output=True, text=True, timeout=60)
    lines = done.stdout.splitlines()
    assert lines[-1] == "False"
    keys = {line.split()[0] for line in lines if line.startswith("  ")}
    assert {"method", "scene", "seed", "fps", "world.slam.backend"} <= keys


def test_the_world_defaults_as_the_evaluation_does():
    """An episode row of the evaluation replays in the same world: the paper's budget, SLAM."""
    from rasls.evaluate import PAPER_DECISION_BUDGET

    world = RenderArgs().world
    assert world == EvaluateArgs().world
    assert world.episode.max_decision_steps == PAPER_DECISION_BUDGET
    assert world.slam.backend == "pose_graph"
