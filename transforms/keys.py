"""TensorDict keys shared by the RASLS transforms.

The environment (or any occupancy-grid environment) emits ``BELIEF`` and, for the semantic
transforms, ``SEMANTIC``; :class:`GraphAugmentation` writes the graph keys; the reward transforms
write their term under ``("reward_terms", <name>)`` and add it into ``REWARD``.
"""

BELIEF = "belief"
"""``uint8 [H, W]`` trinary belief map (``rasls.mapping.UNKNOWN / FREE / OCCUPIED``)."""
SEMANTIC = "semantic"
"""``uint8 [H, W]`` per-cell class bits (bit i = class i)."""
POSE = "pose"
"""``float32 [3]`` robot pose ``(x_m, y_m, yaw_rad)`` in the map's world frame."""
REWARD = "reward"
REWARD_TERMS = "reward_terms"
"""Nested entry holding one ``float32 [1]`` value per reward term."""

NODE_XY = "node_xy"
"""``float32 [N, 2]`` lattice positions in metres (fixed for the episode)."""
NODE_MASK = "node_mask"
"""``bool [N]`` active nodes (known-free, clear of inflated obstacles)."""
NEIGHBORS = "neighbors"
"""``int64 [N, k]`` lattice indices of each node's neighbours (padding: the node itself)."""
NEIGHBOR_MASK = "neighbor_mask"
"""``bool [N, k]`` valid neighbour slots."""
NODE_UTILITY = "node_utility"
"""``float32 [N]`` frontier cells seen from each node."""
NODE_VISITED = "node_visited"
"""``bool [N]`` nodes passed by the executed trajectory."""
NODE_CODES = "node_codes"
"""``int64 [N]`` prime product of the classes present at each node (0: none)."""
NODE_GRAPH_FEATURES = "node_graph_features"
"""``float32 [N, 4]`` the graph's normalised node features ``(x, y, utility, visited)``."""
NODE_SEMANTIC_FEATURE = "node_semantic_feature"
"""``float32 [N, 1]`` the normalised semantic code of each node."""
NODE_BUDGET_FEATURE = "node_budget_feature"
"""``float32 [N, 1]`` the share of the episode's decision budget left, on every active node."""
DECISION_STEP = "decision_step"
"""``int64 [1]`` decisions taken so far in the episode (the waypoint environment's entry)."""
NODE_FEATURES = "node_features"
"""``float32 [N, F]`` normalised node features for the policy: the graph's four columns, then
the semantic column and the budget column where the chain has them (assembled by one
``CatTensors`` step)."""
PATH_XY = "path_xy"
"""``float32 [P, 2]`` the path driven during the step, metres."""
ACTION = "action"
CURRENT_NODE = "current_node"
"""``int64 [1]`` the active node nearest the robot."""
ACTION_NODES = "action_nodes"
"""``int64 [k]`` the nodes of the decision slots: the current node's nearest neighbours, then
any far targets (the chain's slot design)."""
ACTION_MASK = "action_mask"
"""``bool [k]`` valid decision slots (the policy's action mask)."""
