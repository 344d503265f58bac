"""The scene sets shipped inside the package: 16 training and 4 validation offices, and six
corridor maps.

The files live in ``rasls/scene/data/<split>/`` and are found through :mod:`importlib.resources`, so
they load from a normal (non-editable) install as well as from a source checkout. The offices were
written by the generator with the counts and seeds of :data:`EMBEDDED_SETS`;
:func:`generate_embedded` builds them again in memory, and these commands write them again::

    python -m rasls.scenes generate out=rasls/scene/data/train n=16 seed=0 style=train
    python -m rasls.scenes generate out=rasls/scene/data/val n=4 seed=1000 style=val

The validation offices share the training offices' layout habits and differ in their walls (an
L-shaped corridor instead of a grid of partitions) and outer sizes.

The corridor maps (``rasls/scene/data/maps/``, :data:`MAPS`) are ROS ``map_server`` maps, a YAML
file and a PNG image each, drawn by :mod:`rasls.scene.corridor_maps`; this writes them again::

    python -m rasls.scenes maps out=rasls/scene/data/maps
"""

from __future__ import annotations

from dataclasses import replace
from importlib.resources import as_file, files
from pathlib import Path
from typing import TYPE_CHECKING

from rasls.scene.formats import load_scene, scene_from_yaml
from rasls.scene.generator import generate_set
from rasls.scene.loader import parse_yaml
from rasls.scene.model import Scene
from rasls.scene.occupancy_image import scene_from_map_yaml
from rasls.scene.validation import SceneError

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

EMBEDDED_SETS: dict[str, tuple[int, int]] = {"train": (16, 0), "val": (4, 1000)}
"""Per split (also the generator style it was written with): the number of scenes and the first
generator seed."""
SPLITS: tuple[str, ...] = tuple(EMBEDDED_SETS)
MAPS = "maps"
"""The name of the shipped corridor maps (``scenes=maps``), also their folder under ``data``."""
SCENE_SUFFIX = ".yaml"


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"unknown scene split {split!r}; known splits: {', '.join(SPLITS)}")


def _data_folder(folder: str) -> Traversable:
    """The package's ``data/<folder>``."""
    return files("rasls.scene").joinpath("data", folder)


def _folder_entries(folder: str) -> list[Traversable]:
    """The ``.yaml`` files of ``data/<folder>``, sorted by name."""
    return sorted((e for e in _data_folder(folder).iterdir() if e.name.endswith(SCENE_SUFFIX)),
                  key=lambda e: e.name)


def _entries(split: str) -> list[Traversable]:
    _check_split(split)
    return _folder_entries(split)


def _plain_paths(entries: list[Traversable], load: str) -> list[Path]:
    paths = [Path(str(e)) for e in entries if isinstance(e, Path)]
    if len(paths) != len(entries):
        raise RuntimeError("the embedded scenes are not plain files in this installation; "
                           f"use {load}() to read them")
    return paths


def embedded_scene_paths(split: str) -> list[Path]:
    """The scene files of ``split`` (``"train"`` or ``"val"``), sorted by name.

    Raises:
        ValueError: ``split`` is not one of :data:`SPLITS`.
        RuntimeError: the package is installed without a file system (e.g. zipped); use
            :func:`load_embedded` then.
    """
    return _plain_paths(_entries(split), "load_embedded")


def embedded_map_paths() -> list[Path]:
    """The YAML files of the shipped corridor maps, sorted by name (each names its PNG image
    beside it).

    Raises:
        RuntimeError: the package is installed without a file system (e.g. zipped); use
            :func:`load_embedded_maps` then.
    """
    return _plain_paths(_folder_entries(MAPS), "load_embedded_maps")


def load_embedded_maps() -> list[Scene]:
    """The shipped corridor maps (:mod:`rasls.scene.corridor_maps`) as scenes, sorted by file
    name: walls only, no objects.

    Raises:
        SceneError: a shipped file is broken.
    """
    scenes = []
    for entry in _folder_entries(MAPS):
        if isinstance(entry, Path):
            scenes.append(load_scene(entry))
            continue
        source = f"rasls.scene/data/{MAPS}/{entry.name}"
        data = parse_yaml(entry.read_text(encoding="utf-8"), source)
        image = data.get("image") if isinstance(data, dict) else None
        if not isinstance(image, str):
            raise SceneError(source, "image", "a shipped map must name its image")
        with as_file(_data_folder(MAPS).joinpath(image)) as image_path:  # a file for OpenCV
            scene = scene_from_map_yaml({**data, "image": str(image_path)}, source=source)
        scenes.append(replace(scene, name=Path(entry.name).stem, source=None))
    return scenes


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
