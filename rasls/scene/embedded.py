"""The default scene sets shipped inside the package: 16 training and 4 validation offices.

The files live in ``rasls/scene/data/<split>/`` and are found through :mod:`importlib.resources`, so
they load from a normal (non-editable) install as well as from a source checkout. They were written
by the generator with the counts and seeds of :data:`EMBEDDED_SETS`; :func:`generate_embedded`
builds them again in memory, and these commands write them again::

    python -m rasls.scenes generate out=rasls/scene/data/train n=16 seed=0 style=train
    python -m rasls.scenes generate out=rasls/scene/data/val n=4 seed=1000 style=val

The validation offices share the training offices' layout habits and differ in their walls (an
L-shaped corridor instead of a grid of partitions) and outer sizes.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

from rasls.scene.formats import load_scene, scene_from_yaml
from rasls.scene.generator import generate_set
from rasls.scene.model import Scene

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

EMBEDDED_SETS: dict[str, tuple[int, int]] = {"train": (16, 0), "val": (4, 1000)}
"""Per split (also the generator style it was written with): the number of scenes and the first
generator seed."""
SPLITS: tuple[str, ...] = tuple(EMBEDDED_SETS)
SCENE_SUFFIX = ".yaml"


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"unknown scene split {split!r}; known splits: {', '.join(SPLITS)}")


def _entries(split: str) -> list[Traversable]:
    _check_split(split)
    folder = files("rasls.scene").joinpath("data", split)
    return sorted((e for e in folder.iterdir() if e.name.endswith(SCENE_SUFFIX)),
                  key=lambda e: e.name)


def embedded_scene_paths(split: str) -> list[Path]:
    """The scene files of ``split`` (``"train"`` or ``"val"``), sorted by name.

    Raises:
        ValueError: ``split`` is not one of :data:`SPLITS`.
        RuntimeError: the package is installed without a file system (e.g. zipped); use
            :func:`load_embedded` then.
    """
    entries = _entries(split)
    paths = [Path(str(e)) for e in entries if isinstance(e, Path)]
    if len(paths) != len(entries):
        raise RuntimeError("the embedded scenes are not plain files in this installation; "
                           "use load_embedded() to read them")
    return paths


def load_embedded(split: str) -> list[Scene]:
    """The scenes of ``split`` (``"train"`` or ``"val"``), sorted by file name."""
    scenes = []
    for entry in _entries(split):
        if isinstance(entry, Path):
            scenes.append(load_scene(entry))
        else:
            source = f"rasls.scene/data/{split}/{entry.name}"
            scenes.append(scene_from_yaml(entry.read_text(encoding="utf-8"), source=source))
    return scenes


def generate_embedded(split: str) -> list[Scene]:
    """The scenes of ``split`` as the generator builds them from :data:`EMBEDDED_SETS`.

    Equal to :func:`load_embedded` ``(split)`` as long as the shipped files are up to date with
    the generator (a test checks this).
    """
    _check_split(split)
    count, seed = EMBEDDED_SETS[split]
    return generate_set(split, count, seed)
