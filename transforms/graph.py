"""The TorchRL transform that puts the viewpoint graph on a belief-map environment, and the
action that picks a neighbour on it.

:class:`GraphAugmentation` is a thin adapter: the graph itself is a
:class:`~rasls.transforms.viewpoint_graph.ViewpointGraph` (plain numpy state), whose geometry runs
in the numba kernels of :mod:`rasls.transforms.graph_kernels`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Binary, Bounded, Categorical, Composite, TensorSpec
from torchrl.envs import EnvBase
from torchrl.envs.transforms import Transform

from rasls.mapping.grid import GridGeometry

from . import keys as K
from .viewpoint_graph import (
    NODE_FEATURE_NAMES,
    PATH_FEATURE_CAP,
    GraphObservation,
    ViewpointGraph,
    distance_to_polyline,
    lattice_positions,
)

GRAPH_IN_KEYS: tuple[NestedKey, ...] = (K.BELIEF, K.POSE, K.PATH_XY)
"""Default ``in_keys``: the belief map, the pose and the step's driven path (optional)."""
GRAPH_OUT_KEYS: tuple[NestedKey, ...] = (
    K.NODE_XY, K.NODE_MASK, K.NEIGHBORS, K.NEIGHBOR_MASK, K.NODE_UTILITY, K.NODE_VISITED,
    K.CURRENT_NODE, K.ACTION_NODES, K.ACTION_MASK, K.NODE_GRAPH_FEATURES)
"""Default ``out_keys``, in the order of :class:`GraphAugmentation`'s outputs."""

__all__ = ["GRAPH_IN_KEYS", "GRAPH_OUT_KEYS", "NODE_FEATURE_NAMES", "GraphAugmentation",
           "distance_to_polyline", "lattice_positions"]


def _as_numpy(value: torch.Tensor | np.ndarray) -> np.ndarray:
    return value.detach().cpu().numpy() if isinstance(value, torch.Tensor) else np.asarray(value)


class GraphAugmentation(Transform):
    """Viewpoint graph observations and a neighbour-slot action for a belief-map environment.

    Reads, from every reset and step, ``in_keys`` = ``[belief, pose, path]``: the belief map
    (``uint8 [H, W]``, ``rasls.mapping.UNKNOWN / FREE / OCCUPIED`` on ``grid``), the pose
    (``float32 [3]``, metres and radians in the map frame) and, when the environment reports it,
    the path driven during the step (``float32 [P, 2]`` metres; otherwise the straight segment
    between consecutive poses stands for it). Writes ``out_keys``, with ``N = rows * cols``
    lattice candidates (the defaults :data:`GRAPH_OUT_KEYS`, in this order):

    - ``node_xy`` ``float32 [N, 2]``: candidate positions, metres (fixed);
    - ``node_mask`` ``bool [N]``: active nodes (cell known FREE, not blocked after inflation);
    - ``neighbors`` ``int64 [N, k]``: for an active node, its ``k`` nearest active nodes by
      Euclidean distance, nearest first (equal distances: lower lattice index first); slots beyond
      the number of other active nodes, and every slot of an inactive node, hold the node's own
      index (padding);
    - ``neighbor_mask`` ``bool [N, k]``: the slots that are edges: a real neighbour whose straight
      segment crosses no blocked cell of the inflated belief. A ``False`` slot holds either the
      padding or a k-nearest candidate rejected by that check, so slot ``s`` always means the
      ``s``-th nearest node and consumers must read the mask;
    - ``node_utility`` ``float32 [N]``: frontier cells within ``sensor_range_m`` of the node that it
      sees along a straight line crossing no OCCUPIED cell (unknown cells do not block sight); 0
      for inactive and visited nodes and below ``min_utility``. Frontiers are those of
      :func:`rasls.mapping.frontiers.frontier_mask` on the belief with unknown slivers of up to
      ``unknown_gap_cells`` filled (as the navigator and the frontier planner see it);
    - ``node_visited`` ``bool [N]``: candidates within ``visited_radius_m`` of the path driven since
      the reset (exact point-to-segment distances);
    - ``current_node`` ``int64 [1]``: the active node nearest the robot (the nearest candidate when
      no node is active);
    - ``action_nodes`` ``int64 [k]``: the nodes of the decision slots. With ``far_slots=0`` (the
      paper's design) the current node's neighbours, ``neighbors[current]``; otherwise its first
      ``k - far_slots`` neighbours, then up to ``far_slots`` far targets (useful nodes beyond
      the nearest ring that a path of edges reaches, ranked by ``far_order`` and spread at
      least ``far_separation_m`` apart; see
      :class:`~rasls.transforms.viewpoint_graph.ViewpointGraph`), an empty far slot holding
      the current node;
    - ``action_mask`` ``bool [k]``: the valid decision slots: the nearest slots that are edges
      (``neighbor_mask[current]``) and the filled far slots. When none is valid it falls back to
      the current node's real k-nearest slots without the segment check (the navigator plans
      around what lies between), and when the current node has no other active node, to slot 0
      alone, which holds the node itself (the robot drives to the current node); with
      ``mask_visited_slots``, the slots of visited nodes are then invalid unless all valid ones
      hold visited nodes; never empty, as TorchRL's ``ActionMask`` needs;
    - ``node_graph_features`` ``float32 [N, 4]`` (:data:`NODE_FEATURE_NAMES`): ``(x, y)``
      normalised to ``[0, 1]`` over the map from the grid origin, ``utility / utility_scale``,
      visited flag; with ``path_feature`` a fifth column (``[N, 5]``), the shortest path along
      the edges from the current node over ``path_scale_m`` (at most
      :data:`~rasls.transforms.viewpoint_graph.PATH_FEATURE_CAP`, which nodes no path reaches
      get); all zeros for inactive nodes. The policy's ``node_features`` are assembled
      from this key (and the semantic column) by one ``CatTensors`` step
      (:func:`rasls.env.chain.standard_transforms`).

    The inverse maps the policy's action (``in_keys_inv``/``out_keys_inv``, ``"action"``), a
    :class:`~torchrl.data.Categorical` slot ``int64`` of shape ``[]`` (what ``ActionMask`` needs
    with an ``action_mask`` of shape ``[k]``; ``[1]`` is accepted as well), to the environment's
    waypoint ``node_xy[action_nodes[slot]]`` (``float32 [2]``). It reads the slots' nodes and
    the positions from the input tensordict when they are there (as in rollouts and
    collectors), otherwise from the last observation this transform produced.

    *One environment, unbatched.* The transform holds one episode's graph (the visited set, the
    previous pose and belief for the incremental update), so it refuses a batched parent such as
    ``TransformedEnv(SerialEnv(...), GraphAugmentation(...))``: one shared state cannot follow
    several episodes, and per-element states would make ``reset`` of one sub-environment (a
    ``"_reset"`` mask) and the inverse's fallback ambiguous. Put the transform inside each
    sub-environment instead,
    ``SerialEnv(n, lambda: TransformedEnv(base(), GraphAugmentation(...)))`` (:meth:`clone` gives
    each copy a fresh state), as the training collectors do.

    Outside an environment (a replay buffer), the stored graph keys are already there and the
    transform cannot rebuild them without the episode's history, so ``forward`` refuses; use
    :meth:`graph_observation` for a single belief. The inverse refuses batched data too (a replay
    buffer's ``extend`` calls it): it maps one environment's slot, and would overwrite the stored
    slots with waypoints.

    Args:
        grid: the belief map's geometry.
        lattice_shape, k, robot_radius_m, inflation_margin_m, unknown_gap_cells, sensor_range_m,
            min_utility, utility_scale, visited_radius_m, far_slots, far_separation_m,
            far_order, path_feature, path_scale_m, mask_visited_slots, incremental: the
            graph's parameters (see :class:`~rasls.transforms.viewpoint_graph.ViewpointGraph`;
            metres, cells).
        in_keys: ``[belief, pose, path]`` (default :data:`GRAPH_IN_KEYS`).
        out_keys: ten keys in the order above (default :data:`GRAPH_OUT_KEYS`).
        action_key: the action the policy writes and the environment reads.

    Example:
        >>> from rasls.mapping import FREE, OCCUPIED
        >>> grid = GridGeometry(0.0, 0.0, 0.05, 60, 60)  # a 3 m x 3 m free room, walls around
        >>> belief = np.full((60, 60), FREE, np.uint8)
        >>> belief[[0, -1], :] = OCCUPIED; belief[:, [0, -1]] = OCCUPIED
        >>> t = GraphAugmentation(grid, lattice_shape=(6, 6), k=4)  # candidates 0.5 m apart
        >>> td = t.graph_observation(belief, np.array([0.8, 0.8, 0.0]))
        >>> td["node_mask"].sum().item(), td["current_node"].tolist()  # the outer ring is inflated
        (16, [7])
        >>> td["neighbors"][7].tolist(), td["action_mask"].tolist()
        ([8, 13, 14, 9], [True, True, True, True])

        In an environment (``RASLSEnv`` or any with ``belief``, ``pose`` and a waypoint action)::

            from torchrl.envs import ActionMask, Compose, TransformedEnv
            env = TransformedEnv(base, Compose(GraphAugmentation(base.grid), ActionMask()))
            data = env.rollout(5)  # random valid decision slots; data["action"] is the slot
    """

    def __init__(
        self,
        grid: GridGeometry,
        lattice_shape: Sequence[int] = (30, 30),
        k: int = 20,
        *,
        robot_radius_m: float = 0.22,
        inflation_margin_m: float = 0.05,
        unknown_gap_cells: int = 1,
        sensor_range_m: float = 3.5,
        min_utility: float = 0.0,
        utility_scale: float = 100.0,
        visited_radius_m: float = 0.5,
        far_slots: int = 0,
        far_separation_m: float = 1.5,
        far_order: str = "mixed",
        path_feature: bool = False,
        path_scale_m: float = 10.0,
        mask_visited_slots: bool = False,
        incremental: bool = True,
        in_keys: Sequence[NestedKey] | None = None,
        out_keys: Sequence[NestedKey] | None = None,
        action_key: NestedKey = K.ACTION,
    ) -> None:
        owner = type(self).__name__
        in_keys = list(GRAPH_IN_KEYS if in_keys is None else in_keys)
        out_keys = list(GRAPH_OUT_KEYS if out_keys is None else out_keys)
        if len(in_keys) != len(GRAPH_IN_KEYS):
            raise ValueError(f"{owner}: in_keys must be [belief, pose, path], got {in_keys}")
        if len(out_keys) != len(GRAPH_OUT_KEYS):
            raise ValueError(f"{owner}: out_keys must be {len(GRAPH_OUT_KEYS)} keys in the order "
                             f"{list(GRAPH_OUT_KEYS)}, got {out_keys}")
        if len(set(out_keys)) != len(out_keys):
            raise ValueError(f"{owner}: out_keys must be distinct, got {out_keys}")
        graph = ViewpointGraph(
            grid, lattice_shape, k, robot_radius_m=robot_radius_m,
            inflation_margin_m=inflation_margin_m, unknown_gap_cells=unknown_gap_cells,
            sensor_range_m=sensor_range_m, min_utility=min_utility, utility_scale=utility_scale,
            visited_radius_m=visited_radius_m, far_slots=far_slots,
            far_separation_m=far_separation_m, far_order=far_order, path_feature=path_feature,
            path_scale_m=path_scale_m, mask_visited_slots=mask_visited_slots,
            incremental=incremental, owner=owner)
        super().__init__(in_keys=in_keys, out_keys=out_keys, in_keys_inv=[action_key],
                         out_keys_inv=[action_key])
        self.graph = graph
        self.belief_key, self.pose_key, self.path_key = in_keys
        self.action_key = action_key
        self._out = dict(zip(GRAPH_OUT_KEYS, out_keys, strict=True))
        self._node_xy = torch.as_tensor(lattice_positions(grid, graph.lattice_shape),
                                        dtype=torch.float32)
        self._last: dict[NestedKey, torch.Tensor] | None = None

    # ------------------------------------------------------------------ the graph's parameters
    @property
    def grid(self) -> GridGeometry:
        return self.graph.grid

    @property
    def lattice_shape(self) -> tuple[int, int]:
        return self.graph.lattice_shape

    @property
    def num_nodes(self) -> int:
        return self.graph.num_nodes

    @property
    def k(self) -> int:
        return self.graph.k

    @property
    def utility_scale(self) -> float:
        return self.graph.utility_scale

    @property
    def last_recomputed(self) -> dict[str, np.ndarray]:
        """The nodes recomputed by the last observation (see ``ViewpointGraph``)."""
        return self.graph.last_recomputed

    # ------------------------------------------------------------------ observations
    def graph_observation(self, belief: torch.Tensor | np.ndarray,
                          pose: torch.Tensor | np.ndarray,
                          path_xy: torch.Tensor | np.ndarray | None = None,
                          ) -> dict[NestedKey, torch.Tensor]:
        """The ``out_keys`` for one belief and pose (also updates the visited set with the path
        driven since the last call, ``path_xy`` ``[P, 2]`` metres, or the pose alone).

        Usable without an environment; :meth:`reset_state` starts a new episode (and makes the
        next call rebuild the graph from scratch).
        """
        if belief.dtype not in (torch.uint8, np.uint8):  # named before the numpy conversion
            raise ValueError(f"{type(self).__name__}: {self.belief_key!r} must be uint8 of shape "
                             f"{tuple(self.grid.shape)}, got dtype {belief.dtype}")
        obs = self.graph.observe(*self.graph.check_inputs(
            _as_numpy(belief), _as_numpy(pose), str(self.belief_key), str(self.pose_key)),
            None if path_xy is None else _as_numpy(path_xy))
        self._last = self._tensors(obs)
        return self._last

    def _tensors(self, obs: GraphObservation) -> dict[NestedKey, torch.Tensor]:
        values = {
            K.NODE_XY: self._node_xy.clone(),
            K.NODE_MASK: torch.from_numpy(obs.node_mask),
            K.NEIGHBORS: torch.from_numpy(obs.neighbors),
            K.NEIGHBOR_MASK: torch.from_numpy(obs.neighbor_mask),
            K.NODE_UTILITY: torch.from_numpy(obs.node_utility),
            K.NODE_VISITED: torch.from_numpy(obs.node_visited),
            K.CURRENT_NODE: torch.tensor([obs.current_node], dtype=torch.int64),
            K.ACTION_NODES: torch.from_numpy(obs.action_nodes),
            K.ACTION_MASK: torch.from_numpy(obs.action_mask),
            K.NODE_GRAPH_FEATURES: torch.from_numpy(obs.node_features),
        }
        return {self._out[name]: value for name, value in values.items()}

    def neighbors_for(self, node_mask: np.ndarray) -> np.ndarray:
        """Int64 ``[..., N, k]``: the neighbour lists of the active nodes ``node_mask``
        (:meth:`ViewpointGraph.neighbors_for`)."""
        return self.graph.neighbors_for(node_mask)

    def reset_state(self) -> None:
        """Start a new episode: forget the visited set, the previous pose and belief."""
        self.graph.reset()
        self._last = None

    # ------------------------------------------------------------------ TorchRL hooks
    def set_container(self, container: Transform | EnvBase) -> None:
        super().set_container(container)
        parent = self.parent
        if parent is not None and parent.batch_size.numel() != 1:
            raise ValueError(
                f"{type(self).__name__} holds one episode's graph and cannot run on a batched "
                f"environment (batch size {tuple(parent.batch_size)}); put it inside each "
                "sub-environment: SerialEnv(n, lambda: TransformedEnv(base(), "
                "GraphAugmentation(...)))")

    def clone(self) -> GraphAugmentation:
        """A copy for another environment, starting from a fresh episode state (TorchRL's
        default clone is shallow and would share the visited set and the graph caches)."""
        copy = super().clone()
        copy.graph = self.graph.copy()
        copy._last = None
        return copy

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        belief = next_tensordict.get(self.belief_key, None)
        pose = next_tensordict.get(self.pose_key, None)
        if belief is None or pose is None:
            missing = self.belief_key if belief is None else self.pose_key
            raise KeyError(f"{type(self).__name__}: the tensordict has no {missing!r} entry")
        graph = self.graph_observation(belief, pose, next_tensordict.get(self.path_key, None))
        device = next_tensordict.device
        if device is not None:
            graph = {key: value.to(device) for key, value in graph.items()}
        next_tensordict.update(graph)
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
               ) -> TensorDictBase:
        self.reset_state()
        return self._call(tensordict_reset)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        raise RuntimeError(
            f"{type(self).__name__} is stateful (visited nodes) and runs only inside an "
            "environment; use graph_observation() for a single belief outside one")

    def waypoint_for(self, slot: torch.Tensor, tensordict: TensorDictBase | None = None
                     ) -> torch.Tensor:
        """Float32 ``[2]``: the waypoint (metres) of decision slot ``slot``."""
        if slot.dtype.is_floating_point or slot.dtype == torch.bool or slot.numel() != 1 \
                or slot.dim() > 1:
            raise ValueError(f"{type(self).__name__}: {self.action_key!r} must be an integer "
                             f"decision slot of shape [] or [1], got dtype {slot.dtype} and "
                             f"shape {tuple(slot.shape)}")
        s = int(slot.reshape(()))
        if not 0 <= s < self.k:
            raise ValueError(f"{type(self).__name__}: {self.action_key!r} slot must lie in "
                             f"[0, {self.k}), got {s}")
        nodes_key, xy_key = self._out[K.ACTION_NODES], self._out[K.NODE_XY]
        source: dict | TensorDictBase | None = None
        if tensordict is not None and all(
                key in tensordict.keys(True) for key in (nodes_key, xy_key)):
            source = tensordict
        elif self._last is not None:
            source = self._last
        if source is None:
            raise RuntimeError(f"{type(self).__name__}: no graph observation yet; reset the "
                               "environment before stepping")
        target = int(source[nodes_key][s])
        return source[xy_key][target].to(torch.float32).clone()

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if tensordict.batch_dims:
            raise RuntimeError(
                f"{type(self).__name__} maps the action of one environment and runs only inside "
                "an unbatched environment; it cannot invert batched data (batch size "
                f"{tuple(tensordict.batch_size)}), such as a replay buffer's")
        slot = tensordict.get(self.action_key, None)
        if slot is None:
            raise KeyError(f"{type(self).__name__}: the tensordict has no {self.action_key!r} "
                           "entry")
        waypoint = self.waypoint_for(slot, tensordict)
        tensordict.set(self.action_key, waypoint.to(slot.device))
        return tensordict

    def transform_action_spec(self, action_spec: TensorSpec) -> TensorSpec:
        spec = action_spec[self.action_key] if isinstance(action_spec, Composite) else action_spec
        if tuple(spec.shape) != (2,) or spec.dtype.is_floating_point is False:
            raise ValueError(f"{type(self).__name__}: the environment's {self.action_key!r} must "
                             f"be a float waypoint of shape (2,), got {spec}")
        slot_spec = Categorical(self.k, shape=(), dtype=torch.int64, device=spec.device)
        if isinstance(action_spec, Composite):
            action_spec[self.action_key] = slot_spec
            return action_spec
        return slot_spec

    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        shape = tuple(self.grid.shape)
        if self.belief_key in observation_spec.keys(True):
            got = tuple(observation_spec[self.belief_key].shape)
            if got != shape:
                raise ValueError(f"{type(self).__name__}: {self.belief_key!r} has shape {got}, "
                                 f"expected {shape} (the grid's [H, W])")
        device = observation_spec.device
        n, k, f = self.num_nodes, self.k, len(self.graph.feature_names)
        g = self.grid
        sx, sy = g.size_m
        low = torch.tensor([g.origin_x_m, g.origin_y_m], dtype=torch.float32).expand(n, 2)
        high = torch.tensor([g.origin_x_m + sx, g.origin_y_m + sy],
                            dtype=torch.float32).expand(n, 2)
        max_utility = float(g.height_cells * g.width_cells)
        high_per_feature = [1.0, 1.0, max_utility / self.utility_scale, 1.0]
        if self.graph.path_feature:
            high_per_feature.append(PATH_FEATURE_CAP)
        feat_high = torch.tensor(high_per_feature, dtype=torch.float32).expand(n, f)
        specs = {
            K.NODE_XY: Bounded(low.clone(), high.clone(), shape=(n, 2), dtype=torch.float32,
                               device=device),
            K.NODE_MASK: Binary(n, shape=(n,), dtype=torch.bool, device=device),
            K.NEIGHBORS: Bounded(0, n - 1, shape=(n, k), dtype=torch.int64, device=device),
            K.NEIGHBOR_MASK: Binary(k, shape=(n, k), dtype=torch.bool, device=device),
            K.NODE_UTILITY: Bounded(0.0, max_utility, shape=(n,), dtype=torch.float32,
                                    device=device),
            K.NODE_VISITED: Binary(n, shape=(n,), dtype=torch.bool, device=device),
            K.CURRENT_NODE: Bounded(0, n - 1, shape=(1,), dtype=torch.int64, device=device),
            K.ACTION_NODES: Bounded(0, n - 1, shape=(k,), dtype=torch.int64, device=device),
            K.ACTION_MASK: Binary(k, shape=(k,), dtype=torch.bool, device=device),
            K.NODE_GRAPH_FEATURES: Bounded(torch.zeros(n, f), feat_high.clone(), shape=(n, f),
                                           dtype=torch.float32, device=device),
        }
        for name, spec in specs.items():
            observation_spec[self._out[name]] = spec
        return observation_spec

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(lattice_shape={self.lattice_shape}, k={self.k}, "
                f"far_slots={self.graph.far_slots}, path_feature={self.graph.path_feature}, "
                f"grid={self.grid.shape})")
