"""Scene sources by name: what ``scenes=...`` and ``rasls.make_env(scene)`` accept.

The names are the embedded splits (``train``, ``val``), ``test`` (generated test offices on seeds
training never draws), ``maps`` (the six shipped corridor maps with loops, ROS ``map_server``
maps drawn by :mod:`rasls.scene.corridor_maps`) and ``procedural`` (a new generated office per
episode); anything else is a path: a scene file, a ``map_server`` YAML, an image with a
resolution, or a folder.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rasls.scene.embedded import MAPS, SPLITS, load_embedded, load_embedded_maps
from rasls.scene.formats import load_scene
from rasls.scene.model import Scene
from rasls.scene.occupancy_image import IMAGE_SUFFIXES, load_occupancy_image
from rasls.scene.procedural import ProceduralConfig, ProceduralScenes, generate_test_offices

PROCEDURAL = "procedural"
"""The name of the source that generates a new office for every episode."""
TEST = "test"
"""The name of the generated test offices."""
SCENE_SET_NAMES: tuple[str, ...] = (*SPLITS, TEST, MAPS, PROCEDURAL)
"""Every scene source that is a name rather than a path."""


def resolve_scenes(scenes: str | Path | Scene | ProceduralScenes | Sequence[Scene | str | Path],
                   *, image_resolution_m: float | None = None,
                   image_start: tuple[float, float, float] | None = None,
                   procedural: ProceduralConfig | Mapping[str, Any] | None = None,
                   ) -> list[Scene] | ProceduralScenes:
    """Scenes from a split name of the embedded set (``"train"``, ``"val"``), ``"test"`` (the
    generated test offices, :func:`~rasls.scene.procedural.generate_test_offices`), ``"maps"``
    (the shipped corridor maps, :func:`~rasls.scene.embedded.load_embedded_maps`), a file, a
    folder of ``.yaml`` scene files, a :class:`Scene`, or a list of any of these; or, for
    ``"procedural"``, the endless source of a new generated office per episode
    (:class:`~rasls.scene.procedural.ProceduralScenes` configured by ``procedural``, a
    :class:`~rasls.scene.procedural.ProceduralConfig` or its mapping).

    A ``.yaml`` file is a ``rasls-scene/1`` scene or a ROS ``map_server`` map
    (:func:`~rasls.scene.formats.load_scene`). A ``.png`` or ``.pgm`` file is a floor plan
    (:func:`~rasls.scene.occupancy_image.load_occupancy_image`) of ``image_resolution_m`` metres
    per pixel, starting the robot at ``image_start`` (x, y, yaw), or where the loader chooses
    when ``None``; both apply to every image in a list. A folder's images are not loaded, only
    its ``.yaml`` files.

    Raises:
        ValueError: a folder without ``.yaml`` files, an image without ``image_resolution_m``, or
            ``"procedural"`` inside a list.
        SceneError: a scene file or image that breaks its format's rules.
        ConfigError: a bad ``procedural`` configuration.
    """
    if isinstance(scenes, Scene):
        return [scenes]
    if isinstance(scenes, ProceduralScenes):
        return scenes
    if isinstance(scenes, str) and scenes == PROCEDURAL:
        config = (procedural if isinstance(procedural, ProceduralConfig)
                  else ProceduralConfig.from_mapping(procedural))
        return ProceduralScenes(config)
    if isinstance(scenes, str) and scenes in SPLITS:
        return load_embedded(scenes)
    if isinstance(scenes, str) and scenes == TEST:
        return generate_test_offices()
    if isinstance(scenes, str) and scenes == MAPS:
        return load_embedded_maps()
    if isinstance(scenes, (str, Path)):
        path = Path(scenes)
        if path.is_dir():
            files = sorted(path.glob("*.yaml"))
            if not files:
                raise ValueError(f"{path}: the folder holds no .yaml scene files")
            return [load_scene(f) for f in files]
        if path.suffix.lower() in IMAGE_SUFFIXES:
            if image_resolution_m is None:
                raise ValueError(
                    f"{path}: an occupancy image needs its resolution: give image_resolution_m "
                    "(metres per pixel), or load it through a map_server YAML file that sets "
                    "`resolution`")
            return [load_occupancy_image(path, image_resolution_m, start=image_start)]
        return [load_scene(path)]
    found: list[Scene] = []
    for item in scenes:
        resolved = resolve_scenes(item, image_resolution_m=image_resolution_m,
                                  image_start=image_start)
        if isinstance(resolved, ProceduralScenes):
            raise ValueError(f"{PROCEDURAL!r} draws a new office every episode and cannot be part "
                             "of a list of scenes; give it alone")
        found += resolved
    return found
