"""The scenes command line: generate, render, validate, and its usage errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from rasls.scene import load_scene
from rasls.scene.embedded import embedded_scene_paths
from rasls.scene.generator import generate_office, generator_preset
from rasls.scenes import EXIT_OK, EXIT_REFUSED, EXIT_USAGE, main

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture()
def good_scene() -> Path:
    return embedded_scene_paths("val")[0]


@pytest.fixture()
def bad_scene(tmp_path: Path, good_scene: Path) -> Path:
    path = tmp_path / "lamp_office.yaml"
    path.write_text(good_scene.read_text().replace("category: sofa", "category: lamp", 1))
    return path


def test_validate_accepts_a_good_scene(good_scene: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["validate", f"scene={good_scene}"]) == EXIT_OK
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    assert out[0].startswith(f"OK {good_scene}: office_val_00, ")
    assert "walls" in out[0] and "objects" in out[0] and "explorable area" in out[0]


def test_validate_refuses_a_bad_scene(bad_scene: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["validate", f"scene={bad_scene}"]) == EXIT_REFUSED
    captured = capsys.readouterr()
    assert captured.out == ""
    assert str(bad_scene) in captured.err
    assert ".category: unknown category 'lamp'" in captured.err


def test_validate_as_a_process_prints_no_traceback(bad_scene: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "rasls.scenes", "validate", f"scene={bad_scene}"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == EXIT_REFUSED
    assert "unknown category 'lamp'" in done.stderr
    assert "Traceback" not in done.stderr


def test_validate_refuses_a_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["validate", f"scene={tmp_path / 'nowhere.yaml'}"]) == EXIT_REFUSED
    assert "nowhere.yaml: file: cannot be read" in capsys.readouterr().err


def test_validate_refuses_huge_bounds_without_rasterising(tmp_path: Path, good_scene: Path,
                                                          capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "huge.yaml"
    path.write_text(good_scene.read_text().replace("bounds: [[0.0, 0.0], [10.0, 10.0]]",
                                                   "bounds: [[0.0, 0.0], [100000.0, 10.0]]", 1))
    assert main(["validate", f"scene={path}"]) == EXIT_REFUSED
    assert f"{path}: bounds: extent 100000 x 10 m is larger than 100 m" in capsys.readouterr().err


def test_validate_refuses_a_huge_integer_without_a_traceback(tmp_path: Path,
                                                             good_scene: Path) -> None:
    path = tmp_path / "huge_number.yaml"
    path.write_text(good_scene.read_text().replace("thickness: 0.15", f"thickness: {'9' * 400}", 1))
    done = subprocess.run([sys.executable, "-m", "rasls.scenes", "validate", f"scene={path}"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == EXIT_REFUSED
    assert f"{path}: walls[0].thickness: must be a finite number" in done.stderr
    assert "Traceback" not in done.stderr


def test_generate_writes_named_reproducible_scenes(tmp_path: Path) -> None:
    out = tmp_path / "scenes"
    assert main(["generate", f"out={out}", "n=2", "seed=5", "style=val"]) == EXIT_OK
    files = sorted(out.iterdir())
    assert [f.name for f in files] == ["office_val_00.yaml", "office_val_01.yaml"]
    assert load_scene(files[1]) == generate_office(6, generator_preset("val"), "office_val_01")
    first = [f.read_bytes() for f in files]
    assert main(["generate", f"out={out}", "n=2", "seed=5", "style=val"]) == EXIT_OK
    assert [f.read_bytes() for f in files] == first


def test_generate_defaults_to_sixteen_training_scenes(tmp_path: Path) -> None:
    assert main(["generate", f"out={tmp_path}"]) == EXIT_OK
    assert sorted(f.name for f in tmp_path.iterdir()) == [
        f"office_train_{i:02d}.yaml" for i in range(16)]


def test_styles_prints_the_layout_names(capsys: pytest.CaptureFixture) -> None:
    from rasls.scene.procedural import LAYOUT_NAMES

    assert main(["styles"]) == EXIT_OK
    names = capsys.readouterr().out.split()
    assert names == list(LAYOUT_NAMES)
    assert {"grid", "l_corridor", "open_plan", "hallway", "ring", "l_u_floor",
            "crowded"} <= set(names)


def test_generate_writes_offices_of_one_layout(tmp_path: Path) -> None:
    assert main(["generate", f"out={tmp_path}", "n=2", "seed=3", "style=ring"]) == EXIT_OK
    files = sorted(tmp_path.iterdir())
    assert [f.name for f in files] == ["office_ring_00.yaml", "office_ring_01.yaml"]
    first = [f.read_bytes() for f in files]
    assert main(["generate", f"out={tmp_path}", "n=2", "seed=3", "style=ring"]) == EXIT_OK
    assert [f.read_bytes() for f in files] == first
    assert main(["validate", f"scene={files[0]}"]) == EXIT_OK


def test_generate_refuses_an_unknown_layout(tmp_path: Path,
                                            capsys: pytest.CaptureFixture) -> None:
    assert main(["generate", f"out={tmp_path}", "style=maze"]) == EXIT_USAGE
    assert "open_plan" in capsys.readouterr().err


def test_render_writes_a_png(good_scene: Path, tmp_path: Path) -> None:
    out = tmp_path / "pictures" / "val.png"
    assert main(["render", f"scene={good_scene}", f"out={out}"]) == EXIT_OK
    assert out.read_bytes()[:8] == PNG_SIGNATURE


def test_render_refuses_a_bad_scene(bad_scene: Path, tmp_path: Path,
                                    capsys: pytest.CaptureFixture) -> None:
    assert main(["render", f"scene={bad_scene}", f"out={tmp_path / 'x.png'}"]) == EXIT_REFUSED
    assert "unknown category 'lamp'" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(("argv", "words"), [
    ([], "usage:"),
    (["explode"], "unknown command 'explode'"),
    (["validate"], "validate: scene: missing (a value is required)"),
    (["validate", "file=a.yaml"],
     "validate: file: unknown key; known keys here: min_region_m2, scene"),
    (["validate", "a.yaml"], "validate: 'a.yaml' is not a key=value override"),
    (["validate", "scene="], "scene = '': must not be empty"),
    (["validate", "scene=a.yaml", "scene=b.yaml"], "validate: key 'scene' given twice"),
    (["generate", "out=x", "n=3", "n=3"], "generate: key 'n' given twice"),
    (["render", "scene=a.yaml"], "render: out: missing (a value is required)"),
    (["render", "scene=a.yaml", "out=b.png", "resolution_m=0"], "must be finite and at least"),
    (["render", "scene=a.yaml", "out=b.png", "resolution_m=inf"], "must be finite and at least"),
    (["render", "scene=a.yaml", "out=b.png", "resolution_m=fine"], "must be a number"),
    (["render", "scene=a.yaml", "size=3"], "known keys here: out, resolution_m, scene"),
    (["generate", "n=3"], "generate: out: missing (a value is required)"),
    (["generate", "out=x", "n=three"], "n = 'three': must be an integer"),
    (["generate", "out=x", "n=0"], "n = 0: must be an integer >= 1"),
    (["generate", "out=x", "seed=-1"], "seed = -1: must be an integer >= 0"),
    (["generate", "out=x", "style=test"], "known styles: train, val"),
    (["maps"], "maps: out: missing (a value is required)"),
    (["maps", "out=x", "seed=1"], "maps: seed: unknown key; known keys here: out"),
])
def test_usage_errors_exit_with_2(argv: list[str], words: str,
                                  capsys: pytest.CaptureFixture) -> None:
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert words in err
    assert "usage:" in err


def test_help_exits_with_0(capsys: pytest.CaptureFixture) -> None:
    assert main(["--help"]) == EXIT_OK
    assert "python -m rasls.scenes generate out=<dir>" in capsys.readouterr().out
