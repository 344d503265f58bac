"""Scenes: the ``rasls-scene/1`` format, loading and validation, generation (layouts, the
procedural per-episode source, the test offices, the corridor maps), scene sources, rasters,
rendering, and occupancy images (ROS ``map_server`` maps, floor plans) as scenes."""

from rasls.scene.embedded import (
    embedded_map_paths,
    embedded_scene_paths,
    generate_embedded,
    load_embedded,
    load_embedded_maps,
)
from rasls.scene.formats import load_scene
from rasls.scene.generator import OfficeGeneratorConfig, generate_office
from rasls.scene.loader import save_scene, scene_from_dict, scene_to_dict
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
from rasls.scene.occupancy_image import (
    OccupancyImageOptions,
    load_map_yaml,
    load_occupancy_image,
    occupied_rectangles,
    scene_from_occupancy,
)
from rasls.scene.procedural import (
    LAYOUT_NAMES,
    ProceduralConfig,
    ProceduralScenes,
    generate_test_offices,
)
from rasls.scene.raster import GroundTruthRaster, rasterize_scene
from rasls.scene.resolve import resolve_scenes
from rasls.scene.source import SceneList, SceneSource
from rasls.scene.validation import SceneError, check_scene

__all__ = [
    "CATEGORIES",
    "LAYOUT_NAMES",
    "OBSTACLE",
    "SCENE_FORMAT",
    "SEMANTIC_CLASSES",
    "GroundTruthRaster",
    "OccupancyImageOptions",
    "OfficeGeneratorConfig",
    "ProceduralConfig",
    "ProceduralScenes",
    "RobotStart",
    "Scene",
    "SceneError",
    "SceneList",
    "SceneObject",
    "SceneSource",
    "Wall",
    "check_scene",
    "embedded_map_paths",
    "embedded_scene_paths",
    "generate_embedded",
    "generate_office",
    "generate_test_offices",
    "load_embedded",
    "load_embedded_maps",
    "load_map_yaml",
    "load_occupancy_image",
    "load_scene",
    "occupied_rectangles",
    "rasterize_scene",
    "resolve_scenes",
    "save_scene",
    "scene_from_dict",
    "scene_from_occupancy",
    "scene_to_dict",
]
