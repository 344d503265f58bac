"""Scenes: the ``rasls-scene/1`` format, loading and validation, generation, rasters, rendering."""

from rasls.scene.model import (
    CATEGORIES,
    OBSTACLE,
    SCENE_FORMAT,
    SEMANTIC_CLASSES,
    RobotStart,
    Scene,
    SceneObject,
    Wall,
)

__all__ = [
    "CATEGORIES",
    "OBSTACLE",
    "SCENE_FORMAT",
    "SEMANTIC_CLASSES",
    "RobotStart",
    "Scene",
    "SceneObject",
    "Wall",
]
