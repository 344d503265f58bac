"""Region-by-region exploration on a dual-space decomposition (DUDE) of the known free space.

The paper's second baseline cuts the known free space into nearly convex regions and explores them
one after another, Tremaux-style, going to the closest frontier of the region it chose. The
decomposition, pure mask geometry, is :func:`rasls.baselines.decomposition.decompose_free_space`
(re-exported here with :class:`~rasls.baselines.decomposition.Decomposition`); this module is the
planner.

**Exploration** (:class:`DudePlanner`), each decision:

1. Decompose the belief's free space (after the navigator's unknown-gap filling) and give its
   regions persistent identities (below). The robot's region is the current one; the planner keeps
   the set of visited regions and a stack of the regions on its path (Tremaux's thread).
2. Frontier cells (clusters of at least ``min_frontier_cells``) belong to the region they lie in;
   a region *has a frontier* when one of its frontier cells is reachable on the navigator's
   inflated costmap and not blacklisted (the rule of :mod:`rasls.baselines.frontier`).
3. Goal, in order of preference: the current region's closest frontier (geodesic distance); the
   closest frontier of an unvisited neighbouring region; backtracking, the most recent region on
   the stack that has a frontier itself or an unvisited neighbour with one (the stack is cut back
   to it); the nearest reachable frontier anywhere; with no frontier at all, ``None`` (the robot's
   own position as the action).

Region identities: the regions of the new map inherit the identities of the previous map's by
overlap, greedily by the number of shared cells: the pair of (new region, old identity) sharing
the most cells is matched first, each identity and each new region at most once; a new region left
unmatched (newly seen space, or the smaller part of a region that was split) gets a fresh identity
and counts as unvisited. Identities that disappear (merged regions) leave the stack and the visited
set.

References:
    G. Liu, Z. Xi and J.-M. Lien, "Dual-space decomposition of 2D complex shapes", CVPR 2014.
    Tremaux's maze algorithm: E. Lucas, "Récréations mathématiques", 1882.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from rasls.baselines.decomposition import Decomposition, DecompositionConfig, decompose_free_space
from rasls.baselines.goals import GoalBlacklist, GoalPlanner
from rasls.config import NavigationConfig, RobotConfig, require_int, require_non_negative
from rasls.mapping.cells import FREE
from rasls.mapping.frontiers import frontier_clusters
from rasls.mapping.grid import GridGeometry
from rasls.navigation.costmap import fill_unknown_gaps

__all__ = ["Decomposition", "DecompositionConfig", "DudeConfig", "DudePlanner",
           "decompose_free_space"]


@dataclass(frozen=True)
class DudeConfig(DecompositionConfig):
    """The decomposition's thresholds (:class:`DecompositionConfig`) and the exploration's
    frontier rules."""

    min_frontier_cells: int = 8
    """Frontier clusters with fewer cells are ignored."""
    blacklist_radius_m: float = 0.5
    """Later goals within this distance of a blacklisted goal are skipped."""
    min_progress_m2: float = 0.05
    """A goal that revealed less known-free area than this (or whose navigation failed) is
    blacklisted."""

    def __post_init__(self) -> None:
        super().__post_init__()
        require_non_negative(self, "blacklist_radius_m", "min_progress_m2")
        require_int(self, 1, "min_frontier_cells")


class DudePlanner(GoalPlanner):
    """Chooses waypoints for :class:`rasls.env.RASLSEnv` by region-by-region (DUDE) exploration.

    Same interface as :class:`rasls.baselines.frontier.NearestFrontierPlanner`: call it on an
    observation to get the tensordict with ``action`` written; it resets itself when it sees
    decision step 0. With no reachable frontier left it sends the robot to where it stands.

    After each decision, :attr:`decomposition` holds the regions, :attr:`stack` and
    :attr:`visited` the Tremaux state in persistent region identities, and :attr:`last_rule`
    which rule chose the goal (``"current"``, ``"neighbour"``, ``"backtrack"``, ``"nearest"`` or
    ``"none"``).

    Example:
        >>> from rasls.env import RASLSEnv
        >>> from rasls.scene.embedded import load_embedded
        >>> env = RASLSEnv(load_embedded("val")[0])
        >>> planner = DudePlanner(env.grid)
        >>> td = env.rollout(3, planner, auto_reset=True)
        >>> planner.decomposition.num_regions >= 1
        True
    """

    def __init__(self, grid: GridGeometry, config: DudeConfig | None = None,
                 robot: RobotConfig | None = None,
                 navigation: NavigationConfig | None = None) -> None:
        self.grid = grid
        self.config = config or DudeConfig()
        self.robot = robot or RobotConfig()
        self.navigation = navigation or NavigationConfig()
        self.reset()

    def reset(self) -> None:
        cfg = self.config
        self._blacklist = GoalBlacklist(self.grid, cfg.blacklist_radius_m, cfg.min_progress_m2)
        self.decomposition: Decomposition | None = None
        # Persistent region identity of each cell after the last decision (0: none).
        self.region_ids = np.zeros(self.grid.shape, dtype=np.int64)
        self.stack: list[int] = []
        self.visited: set[int] = set()
        self.current_region: int | None = None
        self.last_rule = "none"
        self._next_id = 1

    @property
    def blacklist(self) -> list[np.ndarray]:
        return self._blacklist.goals

    def region_of(self, xy: np.ndarray) -> int | None:
        """The persistent identity of the region at ``(x, y)`` after the last decision."""
        rc = self.grid.world_to_cell(np.asarray(xy, dtype=np.float64))
        if not self.grid.contains_cell(rc):
            return None
        rid = int(self.region_ids[rc[0], rc[1]])
        return rid or None

    def choose_goal(self, belief: np.ndarray, semantic: np.ndarray, pose: np.ndarray,
                    nav_failed: bool = False) -> np.ndarray | None:
        """The next waypoint ``(x, y)`` in metres, or ``None`` when no frontier is reachable.

        Reachability is judged on the navigator's costmap with the detected furniture footprints
        and, when that leaves no frontier, on the costmaps the navigator falls back to
        (:meth:`costmaps`).
        """
        self._blacklist.update(belief, nav_failed)
        planning_belief = fill_unknown_gaps(belief, self.navigation.unknown_gap_cells)
        decomposition = decompose_free_space(planning_belief == FREE, self.grid.resolution_m,
                                             self.config)
        self.decomposition = decomposition
        ids = self._match_regions(decomposition)
        neighbours: dict[int, set[int]] = {}
        for i, j in decomposition.adjacency:
            neighbours.setdefault(int(ids[i]), set()).add(int(ids[j]))
            neighbours.setdefault(int(ids[j]), set()).add(int(ids[i]))
        nearest_id = _NearestLabel(self.region_ids)
        here = int(nearest_id.at(self.grid.world_to_cell(pose[:2])[None, :])[0])
        self.current_region = here or None
        if self.current_region is not None:
            self.visited.add(self.current_region)
            if self.current_region in self.stack:
                del self.stack[self.stack.index(self.current_region) + 1:]
            else:
                self.stack.append(self.current_region)

        clusters = frontier_clusters(planning_belief, self.grid,
                                     min_size_cells=self.config.min_frontier_cells)
        cells_rc = (np.concatenate([c.cells_rc for c in clusters]) if clusters
                    else np.zeros((0, 2), dtype=np.int64))
        cell_region = nearest_id.at(cells_rc)
        best: dict[int, tuple[float, np.ndarray]] = {}
        for footprints, tight in self.costmaps(semantic):
            best = self._closest_per_region(cells_rc, cell_region, belief, footprints, pose,
                                            tight)
            if best:
                break
        goal = self._tremaux(best, neighbours)
        self._blacklist.last_goal = goal
        return goal

    def _match_regions(self, decomposition: Decomposition) -> np.ndarray:
        """Persistent identities (``[num_regions + 1]``, index 0 unused) by greatest overlap."""
        labels, n = decomposition.labels, decomposition.num_regions
        ids = np.zeros(n + 1, dtype=np.int64)
        old = self.region_ids
        both = (labels > 0) & (old > 0)
        if both.any():
            base = int(old.max()) + 1
            keys, counts = np.unique(labels[both].astype(np.int64) * base + old[both],
                                     return_counts=True)
            taken: set[int] = set()
            for k in np.argsort(-counts, kind="stable"):
                new, prev = divmod(int(keys[k]), base)
                if ids[new] == 0 and prev not in taken:
                    ids[new] = prev
                    taken.add(prev)
        for new in range(1, n + 1):
            if ids[new] == 0:
                ids[new] = self._next_id
                self._next_id += 1
        self.region_ids = ids[labels]
        alive = set(ids[1:].tolist())
        stack: list[int] = []
        for rid in self.stack:
            if rid in alive and (not stack or stack[-1] != rid):
                stack.append(rid)
        self.stack = stack
        self.visited &= alive
        return ids

    def _closest_per_region(self, cells_rc: np.ndarray, cell_region: np.ndarray,
                            belief: np.ndarray, footprints: np.ndarray | None,
                            pose: np.ndarray, tight: bool = False
                            ) -> dict[int, tuple[float, np.ndarray]]:
        """Per region: geodesic distance and cell centre of its closest allowed frontier cell
        (on the costmap with ``footprints``; with ``tight``, the recovery's smaller inflation)."""
        if len(cells_rc) == 0:
            return {}
        distance = self.distance_from_robot_m(belief, footprints, pose, tight)
        d = distance[cells_rc[:, 0], cells_rc[:, 1]]
        xy = self.grid.cell_to_world(cells_rc)
        ok = np.isfinite(d) & (cell_region > 0)
        ok[ok] = ~self._blacklist.banned(xy[ok])
        # Allowed cells nearest first; the first cell of each region is its closest.
        order = np.flatnonzero(ok)[np.argsort(d[ok], kind="stable")]
        _, first = np.unique(cell_region[order], return_index=True)
        closest = order[np.sort(first)]  # keeps the regions in order of distance
        return {int(cell_region[k]): (float(d[k]), xy[k]) for k in closest}

    def _tremaux(self, best: dict[int, tuple[float, np.ndarray]],
                 neighbours: dict[int, set[int]]) -> np.ndarray | None:
        def closest_unvisited_neighbour(region: int) -> int | None:
            options = [r for r in neighbours.get(region, ()) if r in best and r not in self.visited]
            return min(options, key=lambda r: (best[r][0], r)) if options else None

        current = self.current_region
        if current is not None:
            if current in best:
                return self._chose("current", best[current][1])
            target = closest_unvisited_neighbour(current)
            if target is not None:
                return self._chose("neighbour", best[target][1])
            for depth in range(len(self.stack) - 2, -1, -1):
                region = self.stack[depth]
                target = region if region in best else closest_unvisited_neighbour(region)
                if target is not None:
                    del self.stack[depth + 1:]
                    return self._chose("backtrack", best[target][1])
        if best:
            return self._chose("nearest", min(best.values(), key=lambda v: v[0])[1])
        self.last_rule = "none"
        return None

    def _chose(self, rule: str, goal: np.ndarray) -> np.ndarray:
        self.last_rule = rule
        return goal


class _NearestLabel:
    """The label of each cell, or of the nearest labelled cell (straight-line) where it has none."""

    def __init__(self, labels: np.ndarray) -> None:
        self.labels = labels
        self._nearest: np.ndarray | None = None

    def at(self, cells_rc: np.ndarray) -> np.ndarray:
        cells_rc = np.asarray(cells_rc, dtype=np.int64).reshape(-1, 2)
        h, w = self.labels.shape
        rows = np.clip(cells_rc[:, 0], 0, h - 1)
        cols = np.clip(cells_rc[:, 1], 0, w - 1)
        out = self.labels[rows, cols].astype(np.int64)
        if (out == 0).any() and self.labels.any():
            if self._nearest is None:
                unlabelled = (self.labels == 0).view(np.uint8)
                _, index = cv2.distanceTransformWithLabels(unlabelled, cv2.DIST_L2, 5,
                                                           labelType=cv2.DIST_LABEL_PIXEL)
                flat = self.labels.ravel()
                labelled = np.flatnonzero(flat)
                self._nearest = flat[labelled[index.ravel() - 1]].reshape(h, w)
            out[out == 0] = self._nearest[rows[out == 0], cols[out == 0]]
        return out
