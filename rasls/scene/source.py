"""Scene sources: where an environment takes the office of each episode from.

A source answers one question, :meth:`SceneSource.scene_for_episode`: which scene episode ``e``
(counted from 0 since the environment was last seeded) of an environment seeded ``seed`` runs in.
A fixed list of scenes (:class:`SceneList`) cycles through its scenes; the procedural source
(:class:`rasls.scene.procedural.ProceduralScenes`) generates a new office for every episode.

Every scene of a source shares the minimum corner :attr:`SceneSource.origin_m`, which anchors the
belief map, the pose and the waypoints.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from rasls.scene.model import Point2, Scene


@runtime_checkable
class SceneSource(Protocol):
    """What an environment draws its scenes from."""

    @property
    def origin_m(self) -> Point2:
        """The minimum corner (metres) that every scene of the source shares."""
        ...

    def scene_for_episode(self, episode: int, seed: int) -> Scene:
        """The scene of episode ``episode`` (0-based since seeding) of an environment seeded
        ``seed`` (a non-negative integer); the same arguments always give the same scene."""
        ...


class SceneList:
    """A fixed list of scenes, each kept for ``episodes_per_scene`` episodes in turn.

    The order does not depend on the seed: episode ``e`` runs in scene
    ``(e // episodes_per_scene) % len(scenes)``, and the very objects of ``scenes`` are returned
    (so an environment can keep its world while the scene stays the same).

    Raises:
        ValueError: no scenes, ``episodes_per_scene`` below 1, or scenes whose minimum corners
            differ.
    """

    def __init__(self, scenes: Scene | Sequence[Scene], episodes_per_scene: int = 1) -> None:
        self.scenes: tuple[Scene, ...] = (scenes,) if isinstance(scenes, Scene) else tuple(scenes)
        if not self.scenes:
            raise ValueError("a scene list needs at least one scene")
        if episodes_per_scene < 1:
            raise ValueError(f"episodes_per_scene = {episodes_per_scene}: must be at least 1")
        self.episodes_per_scene = episodes_per_scene
        corners = {s.bounds[0] for s in self.scenes}
        if len(corners) > 1:
            raise ValueError(
                "all scenes must share their minimum corner, which anchors the map, the pose "
                f"and the waypoints; got {sorted(corners)}")

    @property
    def origin_m(self) -> Point2:
        return self.scenes[0].bounds[0]

    def scene_for_episode(self, episode: int, seed: int) -> Scene:
        return self.scenes[(episode // self.episodes_per_scene) % len(self.scenes)]

    def __len__(self) -> int:
        return len(self.scenes)
