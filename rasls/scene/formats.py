"""Reading a scene file of either format: ``rasls-scene/1`` (:mod:`rasls.scene.loader`) or a
ROS ``map_server`` map's YAML (:mod:`rasls.scene.occupancy_image`), told apart by their content.

A mapping with an ``image`` key and no ``format`` key is a ``map_server`` map; anything else is
read as ``rasls-scene/1``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from rasls.scene.loader import parse_yaml, scene_from_dict
from rasls.scene.model import Scene
from rasls.scene.occupancy_image import scene_from_map_yaml
from rasls.scene.validation import SceneError


def load_scene(path: str | Path) -> Scene:
    """Read and check a ``rasls-scene/1`` YAML file, or a ROS ``map_server`` map's YAML file
    (read by :func:`rasls.scene.occupancy_image.scene_from_map_yaml`).

    Raises:
        SceneError: the file cannot be read, is not valid YAML, or breaks a rule of the format.
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(source, "file", f"cannot be read ({err})") from err
    return scene_from_yaml(text, source=source, path=path)


def scene_from_yaml(text: str, source: str = "<scene>", path: Path | None = None) -> Scene:
    """Parse and check the YAML text of a scene file; ``source`` names it in error messages.

    A mapping with an ``image`` key and no ``format`` key is a ROS ``map_server`` map, whose
    image is read relative to ``path``'s folder (:mod:`rasls.scene.occupancy_image`).

    Raises:
        SceneError: the text is not valid YAML or breaks a rule of the format.
    """
    data = parse_yaml(text, source)
    if isinstance(data, Mapping) and "image" in data and "format" not in data:
        return scene_from_map_yaml(data, source=source, path=path)
    return scene_from_dict(data, source=source, path=path)
